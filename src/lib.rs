//! twinlab: physics-engine-backed digital twins of textbook robots.
//!
//! This facade re-exports the workspace crates under short names:
//! [`models`] (analytic models), [`control`] (LQR, PID), [`sim`] (Rapier from URDF),
//! [`record`] (Rerun recordings), [`lab`] (the `Robot` trait, its generic lab, the twin
//! loop, environments, sweeps) and [`robots`] (the built-in robots and their registry).

#![warn(missing_docs)]

pub use twinlab_control as control;
pub use twinlab_lab as lab;
pub use twinlab_models as models;
pub use twinlab_record as record;
pub use twinlab_robots as robots;
pub use twinlab_sim as sim;
