//! The particle twin (the course notes §5.1): a mass on a frictionless prismatic joint in Rapier
//! against the double integrator and its closed forms, under a constant force (5.3–5.4)
//! or the PD move from 0 to 1 (5.5).

mod controller;
mod experiment;
mod export;
mod plants;
mod robot;
pub mod robustness;
mod scenario;
mod validation;

pub use experiment::{
    position_errors, ParticleExperiment, CLOSED_FORM, MASS_LINK, MODEL, SLIDER, STATES,
};
pub use plants::ClosedFormPlant;
pub use scenario::{ParticleMode, ParticlePhysics, ParticleScenario, RESET_RANGES};
pub use validation::{metrics, SIZE_FLOOR};
