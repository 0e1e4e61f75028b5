//! The robot-agnostic interface the `twinlab` command-line lab drives ([`LabRobot`]), and
//! the [`Registry`] of the robots a lab knows.
//!
//! Scenarios cross this boundary as TOML values, so the lab can load files, apply
//! `--set key=value` and sweep any key without knowing a robot's scenario type; each robot
//! converts to its own typed, validated scenario.

use crate::env::Env;
use crate::outputs::{
    BenchOutput, LabError, LinearizationOutput, LinearizationSource, ReportSection, RunOutput,
};
use std::path::Path;

/// A robot the lab can drive.
pub trait LabRobot: Send + Sync {
    /// Its name on the command line.
    fn name(&self) -> &'static str;
    /// One line about it.
    fn describe(&self) -> &'static str;
    /// The default scenario as a TOML value.
    fn default_scenario(&self) -> toml::Value;
    /// Parses scenario file text (missing keys take defaults; errors name line and column).
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError>;
    /// Checks a scenario value (types, unknown keys, ranges).
    fn check_scenario(&self, scenario: &toml::Value) -> Result<(), LabError>;
    /// The seeds of a scenario's random numbers, by what they draw (empty: none).
    fn seeds(&self, scenario: &toml::Value) -> Result<Vec<(String, u64)>, LabError>;
    /// The assets a scenario reads, named as given and hashed (for manifests).
    fn assets(
        &self,
        scenario: &toml::Value,
    ) -> Result<Vec<twinlab_sim::assets::AssetRef>, LabError>;
    /// Runs a scenario, recording to `rrd` if given; a run longer than
    /// [`crate::history::DEFAULT_KEPT_TICKS`] control ticks thins its tables.
    fn run(&self, scenario: &toml::Value, rrd: Option<&Path>) -> Result<RunOutput, LabError> {
        self.run_keeping(scenario, rrd, crate::history::History::default())
    }
    /// [`LabRobot::run`], its tables keeping the ticks `history` says.
    fn run_keeping(
        &self,
        scenario: &toml::Value,
        rrd: Option<&Path>,
        history: crate::history::History,
    ) -> Result<RunOutput, LabError>;
    /// Runs a scenario without recording and returns named figures of merit (for sweeps).
    fn evaluate(&self, scenario: &toml::Value) -> Result<Vec<(String, f64)>, LabError>;
    /// Why a metric can be NaN at a point that did not fail, per metric name.
    fn metric_notes(&self) -> Vec<(&'static str, &'static str)>;
    /// The linearisation sources this robot has (`linearize --source all` uses these).
    fn linearization_sources(&self) -> Vec<LinearizationSource>;
    /// The linearisations from `sources` at the scenario's operating point, in order, from
    /// one prepared experiment.
    fn linearizations(
        &self,
        scenario: &toml::Value,
        sources: &[LinearizationSource],
    ) -> Result<Vec<LinearizationOutput>, LabError>;
    /// The linearisation from `source` ([`LabRobot::linearizations`] of one source).
    fn linearize(
        &self,
        scenario: &toml::Value,
        source: LinearizationSource,
    ) -> Result<LinearizationOutput, LabError> {
        let mut out = self.linearizations(scenario, &[source])?;
        out.pop().ok_or_else(|| LabError {
            robot: self.name(),
            message: format!("no `{}` linearisation", source.name()),
        })
    }
    /// The validation report section (deterministic: the same every run).
    fn validate(&self) -> Result<ReportSection, LabError>;
    /// The same with the report's random numbers drawn from `seed`.
    fn validate_seeded(&self, seed: u64) -> Result<ReportSection, LabError>;
    /// The seeds the report draws from, by what they draw (`seed` in place of the fixed
    /// ones where given); empty for a report without random numbers.
    fn report_seeds(&self, seed: Option<u64>) -> Vec<(String, u64)>;
    /// The scenario's robot as a MuJoCo MJCF document.
    fn export_mjcf(&self, scenario: &toml::Value) -> Result<String, LabError>;
    /// The physics plant's controller (the one `run` drives it with) and its stage between
    /// input and engine, with the scenario's timing: the robot for a second engine.
    fn engine_drive(
        &self,
        scenario: &toml::Value,
    ) -> Result<(crate::engine::EngineDrive, crate::timing::Timing), LabError>;
    /// The robot's figures of merit ([`crate::Robot::metrics`]) of a physics trajectory
    /// run elsewhere (a second engine's), as if `run` had produced it without models.
    fn metrics_of(
        &self,
        scenario: &toml::Value,
        trajectory: crate::twin::Trajectory,
    ) -> Result<Vec<(String, f64)>, LabError>;
    /// Fits `settings.keys` of `scenario` to the log at `log` (white noise of `noise =
    /// (sigma, seed)` added to its measured states first, for synthetic logs): the report
    /// and the calibrated scenario (the identifiable keys set to their fitted values).
    fn identify(
        &self,
        scenario: &toml::Value,
        log: &Path,
        settings: &crate::identify::Settings,
        noise: Option<(f64, u64)>,
        progress: &mut dyn FnMut(&str),
    ) -> Result<(crate::identify::Report, toml::Value), LabError>;
    /// The name of the log format of the file at `log` where this robot has no fit of it
    /// (a flight controller's log the robot offers no equation-error fit for); `None`
    /// where `identify` reads it.
    fn unfitted_format(
        &self,
        scenario: &toml::Value,
        log: &Path,
    ) -> Result<Option<&'static str>, LabError>;
    /// The URDF written from the parameter file `params` (none: the robot's default one) in
    /// `variant` (none: the default), with the file it is written to by default; `None` for
    /// a robot whose URDF is not generated.
    fn generate_urdf(
        &self,
        params: Option<&Path>,
        variant: Option<&str>,
    ) -> Option<Result<GeneratedUrdf, LabError>>;
    /// A benchmark of the closed loop with recording off, then (with `recorded_run`) the
    /// same run recorded, for what the recording costs per step.
    fn bench(&self, scenario: &toml::Value, recorded_run: bool) -> Result<BenchOutput, LabError>;
    /// An environment on the scenario's plant labelled `plant` (`physics`, a model's name,
    /// `linear`) at action level `action` (`plant`: its own input), reset to the scenario's
    /// initial state.
    fn make_env(
        &self,
        scenario: &toml::Value,
        plant: &str,
        action: &str,
    ) -> Result<Box<dyn Env + '_>, LabError>;
}

/// A URDF written by a robot's generator ([`LabRobot::generate_urdf`]).
#[derive(Clone, Debug)]
pub struct GeneratedUrdf {
    /// The URDF text.
    pub text: String,
    /// The parameter file it was written from.
    pub params: std::path::PathBuf,
    /// Where it is written by default.
    pub default_out: std::path::PathBuf,
}

/// A robot name the registry does not know.
#[derive(Debug, thiserror::Error)]
#[error("unknown robot `{name}`; known robots: {known}")]
pub struct UnknownRobot {
    /// The name asked for.
    pub name: String,
    /// The registry's robots, comma separated.
    pub known: String,
}

/// The robots a lab knows, in the order help texts and `validate all` list them. The
/// built-in robots are `twinlab_robots::registry::builtin()`; a downstream crate adds its own with
/// [`Registry::with`] and hands the registry to the command line.
#[derive(Default)]
pub struct Registry {
    robots: Vec<Box<dyn LabRobot>>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }
    /// The registry with `robot` added at the end (a robot of the same name is replaced):
    /// `registry.with(Lab::<MyRobot>::boxed())`.
    pub fn with(mut self, robot: Box<dyn LabRobot>) -> Self {
        self.robots.retain(|r| r.name() != robot.name());
        self.robots.push(robot);
        self
    }
    /// Every robot, in order.
    pub fn robots(&self) -> &[Box<dyn LabRobot>] {
        &self.robots
    }
    /// Every robot's name, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.robots.iter().map(|r| r.name()).collect()
    }
    /// The registry's robot called `name`, taken out of it, or an error listing the known
    /// ones.
    pub fn take(mut self, name: &str) -> Result<Box<dyn LabRobot>, String> {
        let err = self.get(name).err();
        match self.robots.iter().position(|r| r.name() == name) {
            Some(i) => Ok(self.robots.swap_remove(i)),
            None => Err(err.unwrap_or_default()),
        }
    }
    /// The robot called `name`, or an error listing the known ones.
    pub fn get(&self, name: &str) -> Result<&dyn LabRobot, String> {
        self.robot(name).map_err(|e| e.to_string())
    }
    /// The robot called `name`, or the typed error listing the known ones.
    pub fn robot(&self, name: &str) -> Result<&dyn LabRobot, UnknownRobot> {
        self.robots
            .iter()
            .find(|r| r.name() == name)
            .map(|r| r.as_ref())
            .ok_or_else(|| UnknownRobot {
                name: name.to_string(),
                known: self.names().join(", "),
            })
    }
}
