//! The quadrotor twin (the RPG document): a free rigid body in Rapier driven by four rotors with
//! first-order motor dynamics, thrust-dependent drag torque κ(f) and rotor drag, flown by the
//! RPG cascade (position → attitude → body-rate LQR → iterative mixer with prioritised
//! saturation).
//!
//! Validation against the analytic models (quaternion model, 12-state hover linearisation,
//! the planar 2D drone of the course notes) lives in [`linear`] and `tests/quadrotor*.rs`.

pub mod cascade;
pub mod config;
pub mod delay;
pub mod experiment;
pub mod lab;
pub mod linear;
pub mod min_snap;
pub mod model;
pub mod plant;
pub mod powertrain;
pub mod rates;
pub mod robustness;
pub mod sensor;
pub mod trajectory;
pub mod validation;

pub use cascade::{Cascade, CascadeGains};
pub use config::{composite_body, QuadrotorConfig};
pub use plant::PhysicsQuadrotor;
