//! Controllers of twinlab.
//!
//! - [`riccati`]: continuous (CARE) and discrete (DARE) algebraic Riccati equations on
//!   nalgebra `f64` matrices (no maintained crate solves them).
//! - [`lqr`]: LQR designs built on them, and zero-order-hold discretisation.
//! - [`pid`]: a PID with filtered derivative, anti-windup and output limits.

#![warn(missing_docs)]

pub mod controller;
pub mod lqr;
pub mod pid;
pub mod riccati;
pub mod rpg;

pub use controller::{ConstantInput, Controller, StateFeedback};
pub use lqr::{LqrDesign, LqrKind};
pub use pid::{Pid, PidGains};
pub use riccati::RiccatiError;
