//! The ballbot for MuJoCo: what `twinlab export mjcf ballbot` adds to the URDF's tree.
//!
//! The tree is the URDF's: the body (a free root), three wheels on hinges, every roller on
//! its own hinge, and the ball as a second free body that only contacts hold. The contacts
//! are the physics plant's:
//! - rollers touch the ball and the floor, never each other (the plant's exclusive
//!   contacts); the ball touches the rollers, and the floor through one explicit pair with
//!   the plant's torsional friction, `⅔ μ a` for its patch radius `a`;
//! - every contact has the parameter file's Coulomb friction, on MuJoCo's elliptic cone (the
//!   friction circle Rapier's solver caps the tangential impulse with; every export has it);
//! - the contact softness is the scenario's natural frequency as MuJoCo's time constant
//!   `1/(2π f)`, at least the two steps MuJoCo needs to keep it stable, critically damped;
//! - MuJoCo's no-slip post-solve stays off (`noslip_iterations = 0`): it brings a passive
//!   fall closer to Rapier's (time to a 0.6 rad lean 0.614 s against Rapier's 0.619, 0.608
//!   without), but with it the balancing robot falls 8 s into the default path, where
//!   Rapier and MuJoCo without it drive the whole path (`python -m twinlab.crosscheck
//!   ballbot`);
//! - the rollers' joint armature is the scenario's `roller_armature`, which Rapier's
//!   multibody rollers get too.
//!
//! On MuJoCo the same controller, speed loops and motors recover the same tilt as Rapier
//! with the same sphere rollers (`python -m twinlab.crosscheck ballbot`; the robot's page).
//!
//! Two things MuJoCo cannot take as they are: the rollers' barrel surfaces (an engine-side
//! contact model) are exported as the URDF's collision spheres; the ideal omniwheel (an
//! engine-side constraint) and the ball clamp (`preload`, an engine-side force) have no
//! export at all.

use super::experiment::BallbotExperiment;
use super::generator::{wheel_joint, WheelKind, BALL};
use twinlab_lab::prelude::{Export, RobotError, RobotResult};
use twinlab_sim::mjcf::{MjcfActuator, MjcfContactClass, MjcfFloor, MjcfFloorPair, MjcfOptions};
use twinlab_sim::UrdfModel;

/// Contact bits: rollers (1) meet the ball and the floor; the ball (2) meets the rollers;
/// the floor (4) meets the rollers, and the ball through the torsional pair.
const ROLLER_BITS: (u32, u32) = (1, 2 | 4);
const FLOOR_BITS: (u32, u32) = (4, 1);

impl Export for BallbotExperiment {
    fn physics_urdf(&self) -> &UrdfModel {
        &self.physics_urdf
    }
    /// The MuJoCo export's options (module docs).
    fn mjcf_options(&self) -> RobotResult<MjcfOptions> {
        let s = &self.scenario;
        if s.wheels == WheelKind::Ideal {
            return Err(RobotError::Config(
                "wheels = ideal: the ideal omniwheel is an engine-side constraint with no MJCF export; export the jointed rollers (wheels = \"rollers\")".into(),
            ));
        }
        if s.preload > 0.0 {
            return Err(RobotError::Config(format!(
                "preload = {}: the ball clamp is an engine-side force with no MJCF export; export with preload = 0",
                s.preload
            )));
        }
        let p = &self.params;
        let mu = p.friction;
        let torsional = 2.0 / 3.0 * mu * s.floor_patch_radius;
        // With no patch the ball meets the floor through MuJoCo's own point contact.
        let ball_bits = if torsional > 0.0 { (2, 1) } else { (2, 1 | 4) };
        let class = |prefix: &str, (contype, conaffinity): (u32, u32)| MjcfContactClass {
            link_prefix: prefix.into(),
            contype,
            conaffinity,
        };
        // The physics' motors (their constants scaled as the scenario says).
        let m = &self.physics_params.motor;
        let stall_torque =
            m.motor_constant * m.supply_voltage / m.resistance * m.gear_ratio * m.gear_efficiency;
        let time_constant = (1.0 / (std::f64::consts::TAU * s.contact_frequency)).max(2.0 * s.dt);
        Ok(MjcfOptions {
            gravity: [0.0, 0.0, -s.gravity],
            floating_root: true,
            friction: [mu, 0.005, 0.0001],
            actuators: (0..3)
                .map(|i| MjcfActuator::JointMotor {
                    joint: wheel_joint(i),
                    limit: stall_torque,
                })
                .collect(),
            root_position: [0.0, 0.0, p.ball.radius],
            floor: Some(MjcfFloor {
                contype: FLOOR_BITS.0,
                conaffinity: FLOOR_BITS.1,
            }),
            contact_classes: vec![class("roller_", ROLLER_BITS), class(BALL, ball_bits)],
            floor_pairs: if torsional > 0.0 {
                vec![MjcfFloorPair {
                    link: BALL.into(),
                    torsional_friction: torsional,
                }]
            } else {
                Vec::new()
            },
            solref: Some([time_constant, 1.0]),
            armature: vec![("roller_".into(), s.roller_armature)],
            ..Default::default()
        })
    }
    /// The motor drivers (speed PIDs and DC motors) and the push ([`super::engine`]).
    fn engine_stage(&self) -> RobotResult<Box<dyn twinlab_lab::engine::EngineStage>> {
        Ok(Box::new(super::engine::BallbotStage::new(self)?))
    }
}
