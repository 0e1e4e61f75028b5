//! What an implementation of [`Robot`] names, in one line: `use twinlab_lab::prelude::*;`.

pub use crate::capabilities::{
    Capabilities, Drawing, Environment, Export, Fitting, Provenance, ReplayAt, Studies,
    UrdfGenerator,
};
pub use crate::env::{ActionLevel, Bound, EpisodeRules, InnerLoop, LevelPlant, ResetRange};
pub use crate::error::{RobotError, RobotResult};
pub use crate::fit_key::{FitKey, ReplayStart};
pub use crate::outputs::{LinearizationOutput, LinearizationSource, ReportSection};
pub use crate::recording::{PlotSpec, View};
pub use crate::robot::{linearization, Robot, Summary};
pub use crate::run::Run;
pub use crate::runner::Runs;
pub use crate::signal::{signals, Signal};
pub use crate::timing::Timing;
pub use crate::twin::{BoxedPlant, Plant, Role, Twin};
