//! The ballbot's inertias read from its URDF and parameter file, and the planar models
//! with inertia built from them ([`InertialPlanar`], one per plane).

use super::generator::BALL;
use super::kinematics::OmniKinematics;
use super::params::BallbotParams;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use twinlab_lab::RobotError;
use twinlab_models::ballbot::{InertialPlanar, PlanarBallbot};
use twinlab_sim::UrdfModel;

/// A wheel's inertia about its axle: hub (with the gearmotor's rotor reflected through
/// the gear, `J_rotor N²`) and every roller (its own inertia plus m d² from the axle).
pub fn wheel_inertia(params: &BallbotParams) -> f64 {
    let w = &params.wheel;
    let axial = w.hub_inertia + params.motor.rotor_inertia * params.motor.gear_ratio.powi(2);
    let mut total = axial;
    for r in 0..w.rows {
        for k in 0..w.rollers_per_row {
            let (c, _, _) = super::generator::roller_geometry(params, r, k);
            total += w.roller_inertia + w.roller_mass * (c.y * c.y + c.z * c.z);
        }
    }
    total
}

/// The inertia of everything but the ball (body, wheels, rollers at zero joint angles)
/// about its centre of mass, in the body frame, from the URDF.
pub fn body_inertia(urdf: &UrdfModel) -> Result<Matrix3<f64>, RobotError> {
    let poses = twinlab_sim::kinematics::forward_kinematics(urdf, Isometry3::identity(), |_| None);
    let mut parts = Vec::new();
    for (name, pose) in &poses {
        if name == BALL {
            continue;
        }
        let link = urdf.link(name, "the ballbot's body inertia")?;
        let i = &link.inertial;
        let local = Matrix3::new(
            i.inertia.ixx,
            i.inertia.ixy,
            i.inertia.ixz,
            i.inertia.ixy,
            i.inertia.iyy,
            i.inertia.iyz,
            i.inertia.ixz,
            i.inertia.iyz,
            i.inertia.izz,
        );
        let frame = pose
            * Isometry3::from_parts(
                Translation3::from(Vector3::from(i.origin.xyz.0)),
                UnitQuaternion::from_euler_angles(
                    i.origin.rpy.0[0],
                    i.origin.rpy.0[1],
                    i.origin.rpy.0[2],
                ),
            );
        let r = frame.rotation.to_rotation_matrix();
        parts.push((
            i.mass.value,
            frame.translation.vector,
            r * local * r.transpose(),
        ));
    }
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    let com = parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass;
    Ok(parts
        .iter()
        .map(|(m, c, i)| {
            let d = c - com;
            i + *m * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        })
        .sum())
}

/// The axes the two planes' leans turn about: leaning towards +x turns the body about +y,
/// towards +y about −x.
pub const PLANE_AXES: [Vector3<f64>; 2] =
    [Vector3::new(0.0, 1.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];

/// The wheels' spin terms of plane axis `e`: `(I_w, C) = I_a (Σ β_i², Σ α_i β_i)` with
/// `β_i = M_i·e` (3.28) and `α_i = a_i·e` (see [`InertialPlanar`]).
pub fn wheel_spin_terms(kinematics: &OmniKinematics, axial: f64, e: &Vector3<f64>) -> (f64, f64) {
    let m = kinematics.matrix();
    (0..3).fold((0.0, 0.0), |(iw, c), i| {
        let beta = m.row(i).transpose().dot(e);
        let alpha = kinematics.axles[i].dot(e);
        (iw + axial * beta * beta, c + axial * alpha * beta)
    })
}

/// The planar models with the ball's, body's and wheels' inertia of the XZ and YZ planes,
/// all from the URDF and the parameter file: `planar` gives the body's mass and centre of
/// mass height (read from the same URDF).
pub fn inertial_planars(
    urdf: &UrdfModel,
    params: &BallbotParams,
    planar: &PlanarBallbot,
) -> Result<[InertialPlanar; 2], RobotError> {
    let body = body_inertia(urdf)?;
    let ball = &params.ball;
    let kinematics = OmniKinematics::new(params);
    let axial = wheel_inertia(params);
    Ok(PLANE_AXES.map(|e| {
        let (wheel_inertia, wheel_coupling) = wheel_spin_terms(&kinematics, axial, &e);
        InertialPlanar {
            ball_mass: ball.mass,
            ball_inertia: ball.inertia_factor * ball.mass * ball.radius * ball.radius,
            ball_radius: ball.radius,
            body_mass: planar.body_mass,
            body_inertia: (e.transpose() * body * e)[0],
            length: planar.length,
            gravity: planar.gravity,
            wheel_inertia,
            wheel_coupling,
        }
    }))
}
