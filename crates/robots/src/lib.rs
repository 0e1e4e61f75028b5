//! The twinlab robots: one module per robot, each the only place that knows that robot,
//! each a [`twinlab_lab::Robot`] implemented on its prepared experiment; and
//! [`registry`], the one file that lists them.
//!
//! Every robot folder has the same files for the same jobs: `scenario.rs` (the TOML keys
//! and their checks), `experiment.rs` (the prepared experiment: URDF loaded, controller
//! designed, plants built), `robot.rs` (the `Robot` implementation), `plants.rs`,
//! `controller.rs`, `validation.rs` (the report section) and `robustness.rs` (the study of a
//! wrong model); a robot with more has more files.

#![warn(missing_docs)]

pub mod ballbot;
pub mod cartpole;
pub mod particle;
pub mod quadrotor;
pub mod registry;
pub mod vehicle;

pub use twinlab_lab::asset;
