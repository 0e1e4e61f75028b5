//! The interface of a log format ([`LogFormat`]) and of a robot's fit of one ([`LogFit`]).

use super::topics::Topics;
use crate::identify::log::{Log, LogError};
use crate::identify::report::Report;
use crate::identify::settings::{IdentifyError, Settings};
use crate::signal::Signal;
use std::path::Path;

/// The signals a log of the robot's own is read as: the robot's name (for messages), its
/// states and the inputs its replay is driven by.
#[derive(Clone, Copy, Debug)]
pub struct Signals<'a> {
    /// The robot, for messages.
    pub robot: &'a str,
    /// Its states, in order.
    pub states: &'a [Signal],
    /// The inputs the replay is driven by, in order.
    pub inputs: &'a [Signal],
}

/// What a log file holds.
pub enum LogContents {
    /// The robot's own states and inputs on one clock: replayed against a plant.
    Signals(Log),
    /// A flight controller's topics, each on its own clock: fitted by equation error.
    Topics(Topics),
}

/// A file format of logs.
pub trait LogFormat: Send + Sync {
    /// Its name, for messages (`PX4 ULog`).
    fn name(&self) -> &'static str;
    /// Whether the file at `path`, whose first bytes are `head`, is of this format.
    fn claims(&self, path: &Path, head: &[u8]) -> bool;
    /// Whether its logs hold the robot's own signals ([`LogContents::Signals`]), replayed
    /// against a plant (the default), rather than topics for an equation-error fit.
    fn replays(&self) -> bool {
        true
    }
    /// Reads the file: the robot's signals or the log's topics.
    fn read(&self, path: &Path, signals: &Signals<'_>) -> Result<LogContents, LogError>;
}

/// An equation-error fit a robot offers on logs of one format: a model of some of the
/// robot's parts fitted to what the log measures, without a replay of the twin.
pub trait LogFit: Send + Sync {
    /// The format it reads.
    fn format(&self) -> &dyn LogFormat;
    /// The fit: its report and the scenario with what maps onto the twin set.
    fn fit(
        &self,
        topics: &Topics,
        scenario: &toml::Value,
        settings: &Settings,
    ) -> Result<(Report, toml::Value), IdentifyError>;
}
