//! The twinlab robots: one module per robot, each the only place that knows that robot.
//!
//! [`twin`] is the shared loop: several plants (the Rapier physics, the analytic
//! nonlinear model, its linearisation) driven in lockstep from the same initial state, each
//! by its own instance of the same controller, with the same input saturation.

#![warn(missing_docs)]

pub mod actuator;
pub mod ballbot;
pub mod cartpole;
pub mod env;
pub mod error;
pub mod joint_plant;
pub mod lab;
pub mod linearize;
pub mod metrics;
pub mod particle;
pub mod provenance;
pub mod quadrotor;
pub mod recording;
pub mod registry;
pub mod robot;
pub mod scenario;
pub mod study;
pub mod sweep;
pub mod twin;
pub mod vehicle;

pub use twin::{Plant, Trajectory, Twin, TwinError, TwinTimings};

/// The path naming built-in asset `name` (`builtin:<name>`, a file of the repository's
/// `assets/` folder built into the library): what every default scenario loads.
pub fn asset(name: &str) -> std::path::PathBuf {
    twinlab_sim::assets::builtin(name)
}
