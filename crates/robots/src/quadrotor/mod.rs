//! The quadrotor twin (seed 002): a free rigid body in Rapier driven by four rotors with
//! first-order motor dynamics, thrust-dependent drag torque κ(f) and rotor drag, flown by the
//! RPG cascade (position → attitude → body-rate LQR → iterative mixer with prioritised
//! saturation).
//!
//! Status: the plant and the cascade are here and tested for hover recovery; trajectories,
//! the recording/example, battery, latency and the validation sweeps are still to come.

pub mod cascade;
pub mod config;
pub mod delay;
pub mod experiment;
pub mod lab;
pub mod model;
pub mod plant;
pub mod powertrain;
pub mod trajectory;

pub use cascade::{Cascade, CascadeGains};
pub use config::{composite_body, QuadrotorConfig};
pub use plant::PhysicsQuadrotor;
