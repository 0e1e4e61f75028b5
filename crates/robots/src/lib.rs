//! The twinlab robots: one module per robot, each the only place that knows that robot.
//!
//! [`twin`] is the shared loop: several plants (the Rapier physics, the analytic
//! nonlinear model, its linearisation) driven in lockstep from the same initial state, each
//! by its own instance of the same controller, with the same input saturation.

pub mod ballbot;
pub mod cartpole;
pub mod error;
pub mod joint_plant;
pub mod lab;
pub mod linearize;
pub mod metrics;
pub mod particle;
pub mod quadrotor;
pub mod recording;
pub mod scenario;
pub mod twin;
pub mod vehicle;

pub use twin::{Plant, Trajectory, Twin, TwinError, TwinTimings};

/// Path of a built-in asset (`assets/<name>` of this repository).
pub fn asset(name: &str) -> std::path::PathBuf {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets")
        .join(name);
    p.canonicalize().unwrap_or(p)
}
