//! The twinlab lab core: what a robot is ([`Robot`]), the one generic run of its twin and
//! the one implementation of every lab command over it ([`Lab`]), and what those share —
//! the twin loop, timing, recording, environments, scenarios, sweeps and studies, metrics
//! and provenance. No module here knows a robot: the robots (`twinlab-robots`, or a crate
//! of your own) depend on this crate, and never the other way round.
//!
//! [`twin`] is the shared loop: several plants (the Rapier physics, the analytic
//! nonlinear model, its linearisation) driven in lockstep from the same initial state, each
//! by its own instance of the same controller, with the same input saturation.

#![warn(missing_docs)]

pub mod actuator;
pub mod bench;
pub mod capabilities;
pub mod drawing;
pub mod engine;
pub mod env;
pub mod error;
pub mod fit_key;
pub mod history;
pub mod identify;
pub mod interface;
pub mod joint_plant;
pub mod lab;
pub mod linearize;
pub mod metrics;
pub mod outputs;
pub mod prelude;
pub mod provenance;
pub mod recording;
pub mod robot;
pub mod run;
pub mod runner;
pub mod scenario;
pub mod signal;
pub mod study;
pub mod sweep;
pub mod timing;
pub mod twin;

pub use capabilities::Capabilities;
pub use error::{RobotError, RobotResult};
pub use interface::{GeneratedUrdf, LabRobot, Registry, UnknownRobot};
pub use lab::Lab;
pub use outputs::{
    Column, Figure, LabError, LinearizationOutput, LinearizationSource, ReportSection,
};
pub use robot::{Robot, Summary};
pub use run::{PlantRun, Run};
pub use runner::Runs;
pub use signal::{signals, Signal};
pub use timing::Timing;
pub use twin::{Plant, Trajectory, Twin, TwinError, TwinTimings};

/// The path naming built-in asset `name` (`builtin:<name>`, a file of the repository's
/// `assets/` folder built into the library): what every default scenario loads.
pub fn asset(name: &str) -> std::path::PathBuf {
    twinlab_sim::assets::builtin(name)
}
