//! The RPG quadrotor control cascade of the RPG document ("Theory and Math Behind RPG Quadrotor
//! Control", Faessler & Fontana 2018), module by module:
//!
//! - [`rotor`]: single-rotor thrust and drag-torque polynomials of the motor command
//!   (eqs. 3–4) and the thrust-dependent drag-torque coefficient κ(f) (5);
//! - [`mixer`]: allocation (1)–(2), the iterative thrust mixer (64) and the saturation with
//!   input priorities of Algorithm 1, including the assured yaw torque;
//! - [`flatness`]: reference attitude, thrust, body rates and angular accelerations from the
//!   flat outputs with rotor drag (14–46) and the singular cases of Appendix A;
//! - [`attitude`]: the quaternion attitude controller (57–59);
//! - [`body_rate`]: the body-rate LQR (60–63) with its gain from the Riccati solver;
//! - [`position`]: the high-level position controller (47–56) and battery compensation (65);
//! - [`feasibility`]: what a desired state asks of the vehicle (66–84) against its limits.

pub mod attitude;
pub mod body_rate;
pub mod feasibility;
pub mod flatness;
pub mod mixer;
pub mod position;
pub mod rotor;

use nalgebra::{Matrix3, Vector3};

/// The skew-symmetric matrix `ω̂` with `ω̂ v = ω × v`.
pub fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}
