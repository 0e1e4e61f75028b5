//! The quadrotor: URDF composite body, and the RPG cascade recovering the Rapier plant.

use nalgebra::{DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use twinlab::control::rpg::mixer::MixerConfig;
use twinlab::lab::twin::{Member, Role, Saturation, Trajectory, Twin};
use twinlab::robots::quadrotor::controller::hover;
use twinlab::robots::quadrotor::{
    composite_body, Cascade, CascadeGains, PhysicsQuadrotor, QuadrotorConfig,
};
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
    // The rpg_quadrotor_control defaults are 0.73 kg and diag(0.007, 0.007, 0.012) kg·m²
    // for the whole vehicle. The URDF's base was sized for them without the rotors' 2 cm
    // height, which moves the COM 1.096 mm up and adds 1.5e-5 to Jx, Jy: the composite is
    // diag(7.01512e-3, 7.01512e-3, 1.20000e-2), the value the documentation states. Computed
    // here by hand (parallel axes) and checked against the composite to 1e-6.
    let (base, rotor, arm, height) = (6.3815942e-3, 1.010146e-5, 0.120208, 0.02);
    let com_z = 4.0 * 0.01 * height / 0.73;
    let jxx = base + 4.0 * (rotor + 0.01 * (arm * arm + height * height)) - 0.73 * com_z * com_z;
    assert!((m - 0.73).abs() < 1e-9);
    assert!((com.z - com_z).abs() < 1e-9 && com.x.abs() < 1e-12);
    assert!(
        (j[(0, 0)] - jxx).abs() < 1e-9 && (j[(1, 1)] - jxx).abs() < 1e-9,
        "{j}"
    );
    assert!(
        (j[(0, 0)] - 7.01512e-3).abs() < 1e-6,
        "the documented value: {j}"
    );
    assert!((j[(2, 2)] - 0.012).abs() < 1e-6, "{j}");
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
    let mut cascade = Cascade::new(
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
    // The sidecar's battery sags; compensate it (eq. 65) so this test is about recovery.
    cascade.battery = Some(cfg.battery.clone());
    let mut twin = Twin::new(
        vec![Member::new(
            Role::Physics,
            Box::new(plant),
            Box::new(cascade),
        )],
        &[
            "px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz",
        ],
        1e3,
    );
    twin.run(
        &twinlab::lab::Timing::new(1e-3, 1, 5e-3, 5e-3, 6.0),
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

use twinlab::lab::Plant;
use twinlab::lab::Robot as _;
use twinlab::lab::Runs as _;
use twinlab::robots::quadrotor::experiment::QuadrotorExperiment;
use twinlab::robots::quadrotor::model::QuadrotorModel as _;
use twinlab::robots::quadrotor::scenario::{MissionKind, QuadrotorScenario};
use twinlab::robots::quadrotor::validation::random_initial_states;

#[test]
fn rotor_drag_compensation_reduces_the_tracking_error_on_a_fast_figure_eight() {
    let with = QuadrotorExperiment::build(QuadrotorScenario::default())
        .unwrap()
        .run_metrics()
        .unwrap()
        .1;
    let without = QuadrotorExperiment::build(QuadrotorScenario {
        drag_compensation: false,
        ..Default::default()
    })
    .unwrap()
    .run_metrics()
    .unwrap()
    .1;
    println!(
        "figure-eight at up to {:.2} m/s: RMS position error {:.4} m with drag compensation, {:.4} m without",
        with.max_reference_speed, with.rms_position_error, without.rms_position_error
    );
    assert!(
        with.max_reference_speed >= 5.0,
        "fast enough for rotor drag to matter"
    );
    // Measured 0.0228 m with compensation and 0.1627 m without (7.1×). Without it, the
    // position loop alone fights the drag acceleration D·v (up to 2 m/s² here); with it,
    // what is left is the loops' response to everything else. The bounds leave 30% on the
    // compensated error and ask for at least a 5× reduction: a compensation with half the
    // drag coefficients leaves 0.092 m.
    assert!(
        with.rms_position_error < 0.03,
        "compensated RMS error {:.4} m (measured 0.0228 m)",
        with.rms_position_error
    );
    assert!(
        without.rms_position_error > 5.0 * with.rms_position_error,
        "compensation must cut the error at least 5×: {:.4} → {:.4} m",
        without.rms_position_error,
        with.rms_position_error
    );
    // The model flies the same mission under its own cascade: physics and model agree.
    assert!(
        with.rms_model_vs_physics < 0.05,
        "{}",
        with.rms_model_vs_physics
    );
}

#[test]
fn the_cascade_recovers_from_ten_random_initial_states() {
    use twinlab::robots::quadrotor::state::quat;
    for (k, init) in random_initial_states(10, 2026).into_iter().enumerate() {
        let sc = QuadrotorScenario {
            mission: MissionKind::Hover,
            duration: 8.0,
            initial: init.clone(),
            ..Default::default()
        };
        let exp = QuadrotorExperiment::build(sc.clone()).unwrap();
        let full = exp.run(None).unwrap();
        let run = full.physics();
        // The start was applied to the physics: attitude, velocity and body rates as asked
        // (Rapier holds them in f32: 1e-6 is ten times its rounding).
        let x0 = &run.x[0];
        let asked = UnitQuaternion::from_euler_angles(init.rpy[0], init.rpy[1], init.rpy[2]);
        let up = |q: UnitQuaternion<f64>| (q * Vector3::z()).z.clamp(-1.0, 1.0).acos();
        let (tilt, tilt_asked) = (up(quat(x0, 6)), up(asked));
        assert!(
            quat(x0, 6).angle_to(&asked) < 1e-6,
            "start {k}: initial attitude not applied"
        );
        let v0 = Vector3::new(x0[3], x0[4], x0[5]);
        let w0 = Vector3::new(x0[10], x0[11], x0[12]);
        assert!(
            (v0 - Vector3::from(init.velocity)).norm() < 1e-6
                && (w0 - Vector3::from(init.body_rates)).norm() < 1e-6,
            "start {k}: initial velocity or rates not applied: {x0}"
        );
        // Time to recover: after it, the position stays within 1 cm of the hover point.
        let errors: Vec<f64> = run
            .x
            .iter()
            .zip(&run.t)
            .map(|(x, &t)| (Vector3::new(x[0], x[1], x[2]) - exp.mission.sample(t).p).norm())
            .collect();
        let recovered_at = errors
            .iter()
            .rposition(|e| *e > 0.01)
            .map_or(0.0, |i| run.t[i + 1]);
        let x = run.x.last().unwrap();
        let speed = Vector3::new(x[3], x[4], x[5]).norm();
        let (_, _, yaw) = quat(x, 6).euler_angles();
        println!(
            "start {k}: tilt {:.3} rad (asked {:.3}), yaw {:+.3}, |v0| {:.2} m/s → within 1 cm \
             from {recovered_at:.2} s; after 8 s |Δp| = {:.2e} m, |v| = {speed:.2e} m/s, yaw {yaw:+.1e}",
            tilt,
            tilt_asked,
            init.rpy[2],
            v0.norm(),
            errors.last().unwrap()
        );
        // Within 1 cm and 1 cm/s of hover after 8 s, heading back at the reference's 0 to
        // 1 mrad (the yaw loop is first order with time constant 1/kyaw; its residual is the
        // attitude loop's steady error).
        assert!(
            *errors.last().unwrap() < 0.01 && speed < 0.01,
            "start {k} did not recover: {x}"
        );
        assert!(yaw.abs() < 1e-3, "start {k}: heading {yaw} rad, not 0");
        // The slowest closed-loop pole of the position loop (kp = 10, kd = 4) decays as
        // e^{−2t}; the ten starts measured 1.03–2.00 s (the 56° tumble at 1.55 m/s the
        // slowest). The bound is 1.5× the slowest: a position loop at half its gain misses it.
        assert!(
            recovered_at < 3.0,
            "start {k}: took {recovered_at:.2} s to come within 1 cm"
        );
        // Quaternions stay unit in both plants through the tumble (states 6..10): Rapier
        // renormalises its own, the model integrates exactly (204); 1e-6 is far above the
        // f32 engine's rounding (~1e-7) and far below any visible distortion.
        for (who, traj) in [("physics", full.physics()), ("model", full.model())] {
            let worst = traj
                .x
                .iter()
                .map(|x| (x.rows(6, 4).norm() - 1.0).abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-6,
                "start {k}: {who} quaternion norm off by {worst:e}"
            );
        }
    }
}

#[test]
fn the_quaternion_model_follows_the_rapier_body_under_the_same_thrust_history() {
    // Fly the physics along the figure-eight under the cascade, then replay its rotor-thrust
    // commands open-loop on the analytic model (eqs. 188–194 integrated with 204).
    let sc = QuadrotorScenario {
        duration: 9.0,
        ..Default::default()
    };
    let exp = QuadrotorExperiment::build(sc.clone()).unwrap();
    let run = exp.run(None).unwrap();
    let per_tick = (sc.control_period / sc.dt).round() as usize;
    let mut worst_p: f64 = 0.0;
    let mut worst_angle: f64 = 0.0;
    let horizon = (2.0 / sc.control_period) as usize; // open loop drifts: compare 2 s from the start of the loop
    let start = (4.5 / sc.control_period) as usize;
    // Bring the model to the physics state at the start of the window.
    let mut x0 = run.physics().x[start].clone();
    let n = x0.rows(6, 4).norm();
    for i in 6..10 {
        x0[i] /= n;
    }
    let model = twinlab::robots::quadrotor::model::hovering(
        exp.body,
        mixer_of(&exp),
        exp.config.motor.time_constant,
        x0,
        sc.dt,
        Box::new(|_| Vec::new()),
    );
    // The physics' motor state at the window start: the same first-order filter (eq. 6,
    // exact per physics step) run over the command history from hover.
    let hover = exp.body.mass * sc.gravity / 4.0;
    let mut motors = [hover; 4];
    let k = 1.0 - (-sc.dt / exp.config.motor.time_constant).exp();
    for u in &run.physics().u[..start] {
        for _ in 0..per_tick {
            for i in 0..4 {
                motors[i] += (u[i] - motors[i]) * k;
            }
        }
    }
    let mut model = model.with_battery(exp.config.battery.clone());
    model.set_thrusts(motors);
    for k in start..start + horizon {
        model.set_input(&run.physics().u[k]);
        for _ in 0..per_tick {
            model.step();
        }
        let (a, b) = (&model.state(), &run.physics().x[k + 1]);
        worst_p = worst_p.max(Vector3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2]).norm());
        let qa = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(a[6], a[7], a[8], a[9]));
        let qb = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(b[6], b[7], b[8], b[9]));
        worst_angle = worst_angle.max(qa.angle_to(&qb));
    }
    println!("open-loop replay over 2 s of the fast figure-eight: max |Δp| = {worst_p:.3e} m, max attitude difference {:.3e} rad", worst_angle);
    // Differences: first-order integration in the engine (dt = 1 ms) against RK4 + eq. 204
    // in the model, and the f32 state. Open loop, attitude errors integrate into position
    // quadratically (measured: 3.8 mm and 1.1 mrad); 2 cm and 0.01 rad over 2 s at 7 m/s
    // bound them, while a wrong sign, inertia, drag term or COM offset (the first version of
    // this plant applied the drag at the base link's COM, 1.1 mm off: 0.16 m, 0.12 rad)
    // fails it.
    assert!(
        worst_p < 0.02 && worst_angle < 0.01,
        "{worst_p} m, {worst_angle} rad"
    );
}

fn mixer_of(exp: &QuadrotorExperiment) -> MixerConfig {
    MixerConfig {
        mass: exp.body.mass,
        arm: 0.17,
        rotor: exp.config.rotor_model(),
        thrust_limits: exp.config.rotor.thrust_limits,
        assured_yaw_torque: 0.0,
        iterations: 5,
    }
}

#[test]
fn torque_free_spin_precesses_as_euler_s_equations_say() {
    // Hover thrust, no torque, initial body rates (1, 0.5, 2) rad/s: with Jx = Jy < Jz the
    // x–y rates precess at (Jz − Jx)/Jx · ωz ≈ 1.4 rad/s. A plant without gyroscopic terms
    // would keep ω constant and drift 0.1 rad apart within the first 0.2 s.
    let sc = QuadrotorScenario {
        mission: MissionKind::Hover,
        duration: 2.0,
        initial: twinlab::robots::quadrotor::scenario::QuadInitial {
            body_rates: [1.0, 0.5, 2.0],
            ..Default::default()
        },
        ..Default::default()
    };
    let exp = QuadrotorExperiment::build(sc).unwrap();
    let mut physics = exp.physics().unwrap();
    let mut model = exp.model();
    let hover = exp.body.mass * 9.81 / 4.0;
    let u = DVector::from_element(4, hover);
    physics.set_input(&u);
    model.set_input(&u);
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        physics.step();
        model.step();
        let (a, b) = (physics.state(), model.state());
        let wa = Vector3::new(a[10], a[11], a[12]);
        let wb = Vector3::new(b[10], b[11], b[12]);
        worst = worst.max((wa - wb).norm());
    }
    let w_end = physics.state();
    println!(
        "torque-free spin over 2 s: max |ω_physics − ω_model| = {worst:.2e} rad/s, final ω = {:?}",
        [w_end[10], w_end[11], w_end[12]]
    );
    // The rates really precessed (ωx changed sign or magnitude markedly).
    assert!((w_end[10] - 1.0).abs() > 0.3);
    // First-order integration of the engine against RK4: ~dt·|ω|·|ω̇| ≈ 1e-3·2·3 per step,
    // not accumulating for a conservative precession; 1e-2 rad/s bounds it.
    assert!(worst < 1e-2, "{worst}");
}

#[test]
fn battery_compensation_holds_altitude_as_the_voltage_sags() {
    let run = |comp: bool| {
        let sc = QuadrotorScenario {
            mission: MissionKind::Hover,
            duration: 60.0,
            battery_compensation: comp,
            ..Default::default()
        };
        let exp = QuadrotorExperiment::build(sc).unwrap();
        let run = exp.run(None).unwrap();
        (exp, run)
    };
    let (with, without) = (run(true), run(false));
    // Altitude error over the last 30 s, when the battery has sagged most.
    let tail_rms =
        |(exp, run): &(QuadrotorExperiment, twinlab::lab::Run)| exp.late_altitude_rms(run);
    let v_end = with.1.physics().x.last().unwrap()[13];
    println!(
        "60 s hover, battery 12.6 → {v_end:.2} V: altitude RMS error over the last 30 s {:.2e} m with eq. 65, {:.2e} m without",
        tail_rms(&with),
        tail_rms(&without)
    );
    assert!(v_end < 11.5, "the battery sagged: {v_end} V");
    // Without compensation the PD position loop (no integrator) settles with a thrust deficit
    // of (r − 1)·g, i.e. an altitude error (r − 1)·g / kp_z ≈ 0.1·9.81/15 ≈ 6 cm.
    assert!(
        tail_rms(&without) > 0.02,
        "the sag must show without compensation"
    );
    assert!(tail_rms(&with) < 0.2 * tail_rms(&without));
}

#[test]
fn the_state_predictor_compensates_command_latency() {
    let run = |latency: f64, comp: bool| {
        let sc = QuadrotorScenario {
            latency,
            latency_compensation: comp,
            ..Default::default()
        };
        QuadrotorExperiment::build(sc)
            .unwrap()
            .run_metrics()
            .unwrap()
            .1
            .rms_position_error
    };
    let (none, with, without) = (run(0.0, true), run(0.04, true), run(0.04, false));
    println!("fast figure-eight RMS position error: no latency {none:.4} m; 40 ms latency {with:.4} m with the predictor, {without:.4} m without");
    // The predictor runs the model over the latency with the commands in flight, so the
    // loop sees (nearly) the undelayed plant: within 2× of the latency-free error.
    assert!(with < 2.0 * none, "{with} vs {none}");
    // Without it 40 ms of delay (8 control ticks) destabilises the attitude loop.
    assert!(without > 10.0 * with, "{without} vs {with}");
}

#[test]
fn the_cascade_flies_on_a_noisy_measured_state_reproducibly() {
    use twinlab::robots::quadrotor::experiment::QuadrotorExperiment;
    use twinlab::robots::quadrotor::scenario::{MissionKind, QuadrotorScenario};
    let run = |noise: bool, seed: u64| {
        let exp = QuadrotorExperiment::build(QuadrotorScenario {
            mission: MissionKind::Hover,
            duration: 10.0,
            sensor_noise: noise,
            seed,
            ..Default::default()
        })
        .unwrap();
        exp.run_metrics().unwrap()
    };
    let (clean, noisy, again, other) = (run(false, 7), run(true, 7), run(true, 7), run(true, 8));
    let (c, n) = (clean.1.rms_position_error, noisy.1.rms_position_error);
    println!("10 s hover: RMS position error {c:.2e} m on the true state, {n:.2e} m with the sidecar's sensor noise");
    // The noise reaches the plant (the error grows) but the loop filters it: the RMS error
    // stays below the 2 mm position σ plus what 1 cm/s of velocity noise can push.
    assert!(n > 2.0 * c, "noise has no effect: {n} vs {c}");
    assert!(n < 0.01, "noisy hover RMS {n}");
    // Same seed, same run, bit for bit; another seed, another run.
    assert_eq!(noisy.0.physics().x, again.0.physics().x);
    assert_ne!(noisy.0.physics().x, other.0.physics().x);
}

#[test]
fn a_minimum_snap_waypoint_mission_is_checked_for_feasibility_and_tracked() {
    use twinlab::robots::quadrotor::experiment::QuadrotorExperiment;
    use twinlab::robots::quadrotor::scenario::{MissionKind, QuadrotorScenario};
    let exp = QuadrotorExperiment::build(QuadrotorScenario {
        mission: MissionKind::Waypoints,
        ..Default::default()
    })
    .unwrap();
    let report = exp.feasibility();
    assert!(report.feasible(), "{report:?}");
    let m = exp.run_metrics().unwrap().1;
    println!(
        "minimum-snap mission: largest speed {:.2} m/s, roll/pitch rate {:.2} rad/s, RMS position error {:.4} m",
        report.max_speed, report.max_roll_pitch_rate, m.rms_position_error
    );
    assert!(m.rms_position_error < 0.05, "{}", m.rms_position_error);
    // Four times the speed: the same path asks for more than the rotors can give, and the
    // report says what and when.
    let fast = QuadrotorExperiment::build(QuadrotorScenario {
        mission: MissionKind::Waypoints,
        waypoint_speed: 12.0,
        ..Default::default()
    })
    .unwrap()
    .feasibility();
    let (t, what) = fast.first_violation.expect("a 12 m/s mean is infeasible");
    println!("at 12 m/s mean: infeasible from t = {t:.2} s ({what})");
    assert!(
        t > 4.0,
        "the violation is in the waypoint part, after take-off: {t}"
    );
}

#[test]
fn an_empty_battery_stops_the_run_with_an_error_that_says_so() {
    use twinlab::robots::quadrotor::experiment::QuadrotorExperiment;
    use twinlab::robots::quadrotor::scenario::{MissionKind, QuadrotorScenario};
    // The sidecar's battery drains ~0.025 V/s at hover: from 12.6 V it reaches the 9 V
    // cutoff after ~2.4 minutes.
    let exp = QuadrotorExperiment::build(QuadrotorScenario {
        mission: MissionKind::Hover,
        duration: 400.0,
        ..Default::default()
    })
    .unwrap();
    let err = exp.run(None).expect_err("the battery runs out").to_string();
    println!("{err}");
    assert!(
        err.contains("battery empty") && err.contains("physics"),
        "{err}"
    );
}

#[test]
fn a_latency_below_half_a_control_period_is_flown_not_a_crash() {
    // It rounds to no tick in flight: the predictor has no pending command to apply (this
    // once indexed an empty queue). The flight must match the zero-latency one.
    use twinlab::robots::quadrotor::experiment::QuadrotorExperiment;
    use twinlab::robots::quadrotor::scenario::{MissionKind, QuadrotorScenario};
    let fly = |latency: f64| {
        QuadrotorExperiment::build(QuadrotorScenario {
            mission: MissionKind::Hover,
            duration: 1.0,
            latency,
            latency_compensation: true,
            ..Default::default()
        })
        .unwrap()
        .run_metrics()
        .unwrap()
        .1
        .rms_position_error
    };
    let (short, none) = (fly(0.001), fly(0.0));
    println!("RMS position error: latency 1 ms {short:.3e} m, none {none:.3e} m");
    assert!(
        short.is_finite() && (short - none).abs() <= 0.5 * none.max(1e-6),
        "{short} vs {none}"
    );
}

/// The rotors hold their commands within the thrust range the MJCF export declares as
/// `ctrlrange` (`rotor.thrust_limits`, [0.1, 6] N): on the physics and the model plant, a
/// command below the idle thrust flies exactly as the idle thrust. (The environment's
/// action space is the input's symmetric limit, ±6 N, and refuses more.)
#[test]
fn rotor_commands_outside_the_thrust_range_fly_as_its_ends() {
    use twinlab::robots::registry::builtin;
    let registry = builtin();
    let lab = registry.get("quadrotor").unwrap();
    let scenario = lab.default_scenario();
    let fly = |plant: &str, thrust: f64| -> Vec<f64> {
        let mut env = lab.make_env(&scenario, plant, "plant").unwrap();
        env.reset(Some(1), false).unwrap();
        for _ in 0..40 {
            env.step(&[thrust; 4]).unwrap();
        }
        env.observation().to_vec()
    };
    for plant in ["physics", "model"] {
        let idle = fly(plant, 0.1);
        assert_eq!(
            fly(plant, -6.0),
            idle,
            "{plant}: −6 N flies as the 0.1 N idle"
        );
        assert_eq!(
            fly(plant, 0.0),
            idle,
            "{plant}: 0 N flies as the 0.1 N idle"
        );
        assert_ne!(fly(plant, 0.2), idle, "{plant}: 0.2 N is inside the range");
    }
    let mjcf = lab.export_mjcf(&scenario).unwrap();
    assert_eq!(mjcf.matches(r#"ctrlrange="0.1 6.0""#).count(), 4, "{mjcf}");
}

/// Largest attitude error (rad) over `horizon` of the engine's torque-free spin of the
/// quadrotor's rigid body (no gravity, no rotors) at step `dt`, against Euler's equations
/// `I ω̇ = −ω × I ω`, `q̇ = ½ q ω` integrated in f64 by RK4 at dt/20 with the engine's own
/// inertia tensor.
fn spin_error(dt: f64, horizon: f64, w0: [f64; 3]) -> f64 {
    use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
    use std::sync::Arc;
    use twinlab::sim::{MultibodyWorld, UrdfModel, WorldOptions};
    let urdf = UrdfModel::load(twinlab::robots::asset("quadrotor.urdf"))
        .unwrap()
        .merged_fixed("base_link")
        .unwrap();
    let options = WorldOptions {
        dt,
        substeps: 1,
        gravity: [0.0; 3],
        fixed_root: false,
        ..Default::default()
    };
    let mut world = MultibodyWorld::new(Arc::new(urdf), options).unwrap();
    world.set_root_state(&nalgebra::Isometry3::identity(), [0.0; 3], w0);
    let handle = world.link_handle("base_link").unwrap();
    let mp = world.physics.bodies[handle].mass_properties().local_mprops;
    let m = mp.reconstruct_inertia_matrix();
    let inertia = Matrix3::from_fn(|i, j| m.col(j)[i] as f64);
    let inverse = inertia.try_inverse().unwrap();
    let derivative = |q: &Quaternion<f64>, w: &Vector3<f64>| {
        let dw = inverse * (-w.cross(&(inertia * w)));
        let dq = q * Quaternion::from_parts(0.0, *w) * 0.5;
        (dq, dw)
    };
    let (mut q, mut w) = (Quaternion::identity(), Vector3::from(w0));
    let h = dt / 20.0;
    let steps = (horizon / dt).round() as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        world.step();
        for _ in 0..20 {
            let (q1, w1) = derivative(&q, &w);
            let (q2, w2) = derivative(&(q + q1 * (h / 2.0)), &(w + w1 * (h / 2.0)));
            let (q3, w3) = derivative(&(q + q2 * (h / 2.0)), &(w + w2 * (h / 2.0)));
            let (q4, w4) = derivative(&(q + q3 * h), &(w + w3 * h));
            q += (q1 + q2 * 2.0 + q3 * 2.0 + q4) * (h / 6.0);
            w += (w1 + w2 * 2.0 + w3 * 2.0 + w4) * (h / 6.0);
            q = q.normalize();
        }
        let engine = world.link_pose("base_link").unwrap().rotation;
        worst = worst.max(engine.angle_to(&UnitQuaternion::from_quaternion(q)));
    }
    worst
}

/// The engine's free-body rotation against Euler's equations as the step halves from
/// 1 ms. Measured: the error grows as the step shrinks, about doubling per halving (6.7e-4
/// rad over 2 s at 1 ms, 1.6e-2 at 31 µs): a fixed error per step, not a truncation error
/// that falls with the step, so for the free body the floor is already reached at the
/// default 1 ms (docs/engine-notes.md). The test holds what the quadrotor relies on: at
/// 1 ms, under 1e-3 rad over 2 s of a 3 rad/s spin; and it checks that a smaller step does
/// not make it smaller, so that a change in the engine shows here.
#[test]
fn the_torque_free_spin_has_its_floor_at_the_default_step() {
    let w0 = [0.3, -0.2, 3.0];
    let errs: Vec<(f64, f64)> = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5]
        .iter()
        .map(|&dt| (dt, spin_error(dt, 2.0, w0)))
        .collect();
    for (dt, e) in &errs {
        println!("torque-free spin, 2 s, dt = {dt:.3e} s: max attitude error {e:.3e} rad");
    }
    assert!(errs[0].1 < 1e-3, "{errs:?}");
    assert!(errs.windows(2).all(|w| w[1].1 >= 0.9 * w[0].1), "{errs:?}");
}
