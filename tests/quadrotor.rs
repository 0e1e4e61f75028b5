//! The quadrotor: URDF composite body, and the RPG cascade recovering the Rapier plant.

use nalgebra::{DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use twinlab::control::rpg::mixer::MixerConfig;
use twinlab::robots::quadrotor::cascade::hover;
use twinlab::robots::quadrotor::{
    composite_body, Cascade, CascadeGains, PhysicsQuadrotor, QuadrotorConfig,
};
use twinlab::robots::twin::{Member, Saturation, Trajectory, Twin};
use twinlab::sim::UrdfModel;

fn load() -> (Arc<UrdfModel>, QuadrotorConfig) {
    let urdf = Arc::new(UrdfModel::load(twinlab::robots::asset("quadrotor.urdf")).unwrap());
    let cfg = QuadrotorConfig::load(&twinlab::robots::asset("quadrotor.toml")).unwrap();
    (urdf, cfg)
}

#[test]
fn the_urdf_body_has_the_reference_mass_and_inertia() {
    let (urdf, _) = load();
    let (m, com, j) = composite_body(&urdf, "base_link").unwrap();
    // NOTES.md reference values: 0.73 kg, diag(0.007, 0.007, 0.012) kg·m²; the rotors sit
    // 2 cm above the base, which moves the COM 1.1 mm up and adds ~1.6e-5 to Jx, Jy.
    assert!((m - 0.73).abs() < 1e-9);
    assert!(com.z > 0.0 && com.z < 2e-3 && com.x.abs() < 1e-12);
    assert!(
        (j[(0, 0)] - 0.007).abs() < 3e-5 && (j[(2, 2)] - 0.012).abs() < 1e-6,
        "{j}"
    );
    assert!(j[(0, 1)].abs() < 1e-12);
}

fn recover(roll: f64, pitch: f64, v0: [f64; 3], w0: [f64; 3]) -> Trajectory {
    let (urdf, cfg) = load();
    let (mass, _, inertia) = composite_body(&urdf, "base_link").unwrap();
    let g = 9.81;
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 2.0),
        UnitQuaternion::from_euler_angles(roll, pitch, 0.3),
    );
    let plant = PhysicsQuadrotor::new(urdf.clone(), &cfg, 1e-3, g, pose, v0, w0).unwrap();
    let mixer = MixerConfig {
        mass,
        arm: 0.17,
        rotor: cfg.rotor_model(),
        thrust_limits: cfg.rotor.thrust_limits,
        assured_yaw_torque: 0.0,
        iterations: 5,
    };
    let inertia = Matrix3::from_diagonal(&inertia.diagonal());
    let reference = hover(Vector3::new(0.0, 0.0, 2.0));
    let cascade = Cascade::new(
        reference,
        CascadeGains::default(),
        inertia,
        cfg.motor.time_constant,
        mixer,
        Some(cfg.drag()),
        g,
        5e-3,
    )
    .unwrap();
    let mut twin = Twin {
        members: vec![Member {
            label: "physics".into(),
            plant: Box::new(plant),
            controller: Box::new(cascade),
            trajectory: Trajectory::default(),
        }],
        state_names: [
            "px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        divergence_bound: 1e3,
    };
    twin.run(
        6.0,
        1e-3,
        5,
        &Saturation(DVector::from_element(4, cfg.rotor.thrust_limits[1])),
        |_| Ok(()),
    )
    .unwrap();
    twin.members.pop().unwrap().trajectory
}

#[test]
fn the_cascade_recovers_the_rapier_quadrotor_to_hover() {
    for (roll, pitch, v0, w0) in [
        (0.5, 0.0, [1.0, 0.0, 0.0], [0.0; 3]),
        (-0.3, 0.6, [0.0, -2.0, 1.0], [1.0, -1.0, 2.0]),
    ] {
        let t = recover(roll, pitch, v0, w0);
        let x = t.x.last().unwrap();
        let pos_err = Vector3::new(x[0], x[1], x[2] - 2.0).norm();
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(x[6], x[7], x[8], x[9]));
        let tilt = (q * Vector3::z()).angle(&Vector3::z());
        let rates = Vector3::new(x[10], x[11], x[12]).norm();
        println!("from roll {roll}, pitch {pitch}: after 6 s |Δp| = {pos_err:.2e} m, tilt {:.3}°, |ω| = {rates:.2e} rad/s", tilt.to_degrees());
        assert!(
            pos_err < 0.02 && tilt < 0.01 && rates < 0.01,
            "did not recover: {x}"
        );
        // The heading went from 0.3 rad to the reference 0 (yaw torque signs agree between
        // mixer and plant), and the run was not trivial: the start was tilted and moving.
        let yaw = q.euler_angles().2;
        assert!(yaw.abs() < 1e-3, "heading {yaw}");
        let x0 = &t.x[0];
        let q0 =
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(x0[6], x0[7], x0[8], x0[9]));
        assert!(
            ((q0 * Vector3::z()).angle(&Vector3::z()) - (roll.cos() * pitch.cos()).acos()).abs()
                < 1e-3,
            "initial tilt as set"
        );
        let excursion =
            t.x.iter()
                .map(|s| Vector3::new(s[0], s[1], s[2] - 2.0).norm())
                .fold(0.0, f64::max);
        assert!(excursion > 0.1, "excursion {excursion}");
    }
}
