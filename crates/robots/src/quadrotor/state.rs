//! The quadrotor's state layout, shared by the plants, the controller and the sensor:
//! `[p, v, q (w, x, y, z), ω, V_bat]`.

use nalgebra::{DVector, Quaternion, UnitQuaternion};
use twinlab_lab::{signals, Signal};

/// The state names.
pub const STATE_NAMES: [&str; 14] = [
    "px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz", "vbat",
];

const UNITS: [&str; 14] = [
    "m", "m", "m", "m/s", "m/s", "m/s", "1", "1", "1", "1", "rad/s", "rad/s", "rad/s", "V",
];

/// The state, with units.
pub const STATES: [Signal; 14] = signals(STATE_NAMES, UNITS);

/// A unit quaternion from state entries `(w, x, y, z)`.
pub fn quat(x: &DVector<f64>, at: usize) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(x[at], x[at + 1], x[at + 2], x[at + 3]))
}

/// Roll, pitch and yaw (rad, ZYX Euler angles) of the attitude in state `x`, as telemetry.
pub fn attitude(x: &DVector<f64>) -> Vec<(&'static str, f64)> {
    let (roll, pitch, yaw) = quat(x, 6).euler_angles();
    vec![("roll", roll), ("pitch", pitch), ("yaw", yaw)]
}
