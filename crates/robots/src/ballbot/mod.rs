//! The ballbot twin (the thesis): a body on a ball, driven by three omniwheels whose jointed
//! rollers touch the ball, in Rapier; the thesis's planar models beside it.

pub mod controller;
pub mod engine;
pub mod experiment;
pub mod export;
pub mod generator;
pub mod inertia;
pub mod kinematics;
pub mod loads;
pub mod model;
pub mod motor;
pub mod params;
pub mod path;
pub mod plants;
mod robot;
pub mod robustness;
pub mod scenario;
pub mod summary;
pub mod sweeps;
pub mod validation;
pub mod voltages;

pub use experiment::{BallbotExperiment, BallbotMetrics};
pub use scenario::BallbotScenario;
