//! The quadrotor twin (the RPG document): a free rigid body in Rapier driven by four rotors with
//! first-order motor dynamics, thrust-dependent drag torque κ(f) and rotor drag, flown by the
//! RPG cascade (position → attitude → body-rate LQR → iterative mixer with prioritised
//! saturation).
//!
//! Validation against the analytic models (quaternion model, 12-state hover linearisation,
//! the planar 2D drone of the course notes) lives in [`linear`] and `tests/quadrotor*.rs`.

pub mod controller;
pub mod delay;
pub mod engine;
pub mod experiment;
mod export;
pub mod first_guess;
pub mod flight_log;
pub mod flight_samples;
pub mod linear;
pub mod min_snap;
pub mod model;
pub mod params;
pub mod plants;
pub mod powertrain;
pub mod rates;
mod robot;
pub mod robustness;
pub mod scenario;
pub mod sensor;
pub mod state;
pub mod trajectory;
pub mod validation;

pub use controller::{Cascade, CascadeGains};
pub use experiment::{QuadMetrics, QuadrotorExperiment};
pub use params::{composite_body, QuadrotorConfig};
pub use plants::PhysicsQuadrotor;
pub use scenario::QuadrotorScenario;
