//! The [`Robot`] trait: what a robot is, written once per robot, and [`Lab`], the one
//! generic implementation that turns any `Robot` into a [`LabRobot`] with `run`,
//! `evaluate` (sweeps), `linearize`, `validate` and `bench`, CSV columns, a summary JSON with
//! provenance, and a recording that is finished even when the run fails.
//!
//! A robot's module keeps only what is its own: its scenario, plants, models, controller
//! wiring, recording layout, metrics, linearisation sources and validation.
//!
//! ```
//! use twinlab_robots::robot::{Experiment, Lab, PlantRuns, Robot, RobotRun, Signal, Summary, Timing};
//! use twinlab_robots::error::RobotError;
//! use twinlab_robots::lab::{LabRobot, ReportSection};
//! use twinlab_robots::twin::{Member, ModelPlant, Role, Trajectory, Twin, Saturation};
//! use twinlab_control::StateFeedback;
//! use twinlab_models::particle::Particle;
//! use nalgebra::{DMatrix, DVector};
//!
//! /// A 1 kg double integrator under PD control, with no engine at all (the model plays
//! /// the physics' part): the smallest robot the lab can drive.
//! struct Slider;
//!
//! #[derive(Clone, Default, serde::Serialize, serde::Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct SliderScenario { target: f64 }
//!
//! struct SliderRun(Trajectory, twinlab_robots::TwinTimings);
//!
//! impl Robot for Slider {
//!     type Experiment = SliderScenario;
//!     const NAME: &'static str = "slider";
//!     const DESCRIPTION: &'static str = "a double integrator";
//!     const STATES: &'static [Signal] = &[Signal::new("position", "m"), Signal::new("velocity", "m/s")];
//!     const INPUTS: &'static [Signal] = &[Signal::new("force", "N")];
//!     fn timing(&self, _: &SliderScenario) -> Timing {
//!         Timing { dt: 0.01, substeps: 1, control_period: 0.01, record_period: 0.01, duration: 5.0 }
//!     }
//!     fn input_limits(&self, _: &SliderScenario) -> Vec<f64> { vec![10.0] }
//!     fn summary(&self, _: &SliderScenario, r: &SliderRun) -> Result<Summary, RobotError> {
//!         let end = r.0.x.last().map(|x| x[0]).unwrap_or(f64::NAN);
//!         Ok(Summary { markdown: format!("final position {end:.4} m"), json: serde_json::json!({ "final": end }) })
//!     }
//!     fn metrics(&self, s: &SliderScenario, r: &SliderRun) -> Vec<(String, f64)> {
//!         vec![("final_error".into(), (r.0.x.last().map(|x| x[0]).unwrap_or(f64::NAN) - s.target).abs())]
//!     }
//!     fn validate(&self) -> Result<ReportSection, RobotError> {
//!         Err(RobotError::Config("no report".into()))
//!     }
//! }
//!
//! impl Experiment for SliderScenario {
//!     type Scenario = SliderScenario;
//!     type Run = SliderRun;
//!     fn build(s: SliderScenario) -> Result<SliderScenario, RobotError> {
//!         twinlab_robots::scenario::check_finite("target", s.target)?;
//!         Ok(s)
//!     }
//!     fn twin(&self, _models: bool) -> Result<Twin, RobotError> {
//!         let plant = ModelPlant::new(Particle::new(1.0)?, DVector::zeros(2), 0.01,
//!             Box::new(|_| Vec::new()));
//!         let k = DMatrix::from_row_slice(1, 2, &[10.0, 5.0]);
//!         let pd = StateFeedback { k, x_ref: DVector::from_vec(vec![self.target, 0.0]),
//!             u_ref: DVector::zeros(1), label: "PD".into() };
//!         Ok(Twin::new(vec![Member::new(Role::Physics, Box::new(plant), Box::new(pd))],
//!             &["position", "velocity"], 1e6))
//!     }
//!     fn run(&self, _: Option<&twinlab_record::Recorder>) -> Result<SliderRun, RobotError> {
//!         let mut twin = self.twin(false)?;
//!         let t = Slider.timing(self);
//!         let timings = twin.run(t.duration, t.dt, t.physics_steps_per_control(),
//!             &Saturation(DVector::from_vec(Slider.input_limits(self))), |_| Ok(()))?;
//!         Ok(SliderRun(twin.members.remove(0).trajectory, timings))
//!     }
//! }
//!
//! impl RobotRun for SliderRun {
//!     fn plants(&self) -> PlantRuns<'_> {
//!         PlantRuns { trajectories: vec![(Role::Physics, &self.0)], timings: self.1 }
//!     }
//! }
//!
//! let lab = Lab(Slider);
//! let scenario = lab.parse_scenario("target = 0.5", "inline").unwrap();
//! let metrics = lab.evaluate(&scenario).unwrap();
//! assert!(metrics[0].1 < 1e-3, "the PD loop settles on the target");
//! assert!(lab.parse_scenario("target = 'x'", "inline").is_err());
//! ```

use crate::env::{EpisodeRules, ResetRange};
use crate::error::RobotError;
use crate::lab::{
    lab_err, trajectory_columns, typed, untyped, BenchOutput, Column, LabError, LabRobot,
    LinearizationOutput, LinearizationSource, ReportSection, RunOutput,
};
use crate::twin::{Role, Saturation, Trajectory, Twin, TwinTimings};
use serde::{de::DeserializeOwned, Serialize};
use std::path::Path;
use std::sync::Arc;
use twinlab_record::Recorder;

/// A named signal with its unit (a state component or an input).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Signal {
    /// Name, as in CSV columns (`<plant>.<name>`).
    pub name: &'static str,
    /// SI unit (`m`, `rad/s`, `N`, `1` for dimensionless).
    pub unit: &'static str,
}

impl Signal {
    /// A signal.
    pub const fn new(name: &'static str, unit: &'static str) -> Self {
        Self { name, unit }
    }
}

/// Signals from parallel arrays of names and units (for `const` tables).
pub const fn signals<const N: usize>(
    names: [&'static str; N],
    units: [&'static str; N],
) -> [Signal; N] {
    let mut out = [Signal::new("", ""); N];
    let mut i = 0;
    while i < N {
        out[i] = Signal::new(names[i], units[i]);
        i += 1;
    }
    out
}

/// A robot's fixed-step timing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Physics step (s).
    pub dt: f64,
    /// Solver substeps per physics step.
    pub substeps: usize,
    /// Controller period (s), a whole multiple of `dt`.
    pub control_period: f64,
    /// Recording period (s), a whole multiple of `control_period`.
    pub record_period: f64,
    /// Simulated duration (s).
    pub duration: f64,
}

impl Timing {
    /// A timing: physics step, substeps, control and record periods, duration.
    pub const fn new(
        dt: f64,
        substeps: usize,
        control_period: f64,
        record_period: f64,
        duration: f64,
    ) -> Self {
        Self {
            dt,
            substeps,
            control_period,
            record_period,
            duration,
        }
    }
    /// Physics steps per control tick.
    pub fn physics_steps_per_control(&self) -> usize {
        ((self.control_period / self.dt).round() as usize).max(1)
    }
    /// Control ticks per recorded sample.
    pub fn control_ticks_per_record(&self) -> usize {
        ((self.record_period / self.control_period).round() as usize).max(1)
    }
    /// The range checks of [`crate::scenario::check_timing`], naming the scenario key at fault.
    pub fn check(&self) -> Result<(), crate::scenario::ScenarioError> {
        crate::scenario::check_timing(
            self.duration,
            self.dt,
            self.substeps,
            self.control_period,
            self.record_period,
        )
    }
}

/// The [`Timing`] of a scenario that has the five fields `dt`, `substeps`, `control_period`,
/// `record_period` and `duration` under those names.
macro_rules! scenario_timing {
    ($s:expr) => {{
        let s = &$s;
        $crate::robot::Timing::new(
            s.dt,
            s.substeps,
            s.control_period,
            s.record_period,
            s.duration,
        )
    }};
}
pub(crate) use scenario_timing;

/// A run's summary: Markdown for people, JSON for programs.
pub struct Summary {
    /// Printed by `run` and stored in the recording.
    pub markdown: String,
    /// Written next to the recording as `<name>.summary.json`.
    pub json: serde_json::Value,
}

/// A robot's prepared experiment (a scenario checked, its URDF loaded, its controller
/// designed): what the lab builds, runs and draws. Each robot implements it once, on its own
/// experiment type.
pub trait Experiment: Sized {
    /// The scenario: serde with defaults for every key and `deny_unknown_fields`.
    type Scenario: Serialize + DeserializeOwned + Default + Clone;
    /// What one run produced.
    type Run: RobotRun;
    /// Checks the scenario (ranges, files) and prepares the experiment.
    fn build(scenario: Self::Scenario) -> Result<Self, RobotError>;
    /// The physics plant under its controller, and with `models` every other plant of the
    /// experiment (its models and the linear model it has) under its own: physics first.
    /// `bench` times the physics alone; an [`crate::env`] environment picks its plant from
    /// the whole twin.
    fn twin(&self, models: bool) -> Result<Twin, RobotError>;
    /// Runs every plant of the experiment, recording if a recorder is given (its layout
    /// and every recorded tick; the lab also stores the summary document, at `summary`).
    fn run(&self, recorder: Option<&Recorder>) -> Result<Self::Run, RobotError>;
    /// An environment's reward and termination rules for this experiment (none: `Q = I`,
    /// `R = 0` about the origin and no bounds beyond divergence).
    fn episode_rules(&self) -> Option<EpisodeRules> {
        None
    }
    /// The robot's URDF, for drawing an environment's plant in a recording (none: the
    /// recording has its signals only).
    fn drawing(&self) -> Option<Arc<twinlab_sim::UrdfModel>> {
        None
    }
    /// What `export mjcf` writes for running the robot in a peer engine (none: no export):
    /// the physics plant's URDF, and the options that add what a URDF does not say
    /// (actuators, floor, contact classes, solver step).
    fn mjcf_export(
        &self,
    ) -> Result<Option<(&twinlab_sim::UrdfModel, twinlab_sim::mjcf::MjcfOptions)>, RobotError> {
        Ok(None)
    }
}

/// A robot's scenario type.
pub type ScenarioOf<R> = <<R as Robot>::Experiment as Experiment>::Scenario;
/// What one run of a robot produces.
pub type RunOf<R> = <<R as Robot>::Experiment as Experiment>::Run;

/// What one run of a robot produced, as the lab reads it.
pub trait RobotRun {
    /// The plants' trajectories (physics first) and the run's wall-clock timings.
    fn plants(&self) -> PlantRuns<'_>;
    /// More time series for the CSV (references, motor signals), as long as the
    /// trajectories.
    fn extra_series(&self) -> Vec<Column> {
        Vec::new()
    }
}

/// A run's trajectories, physics first, and its wall-clock timings.
pub struct PlantRuns<'a> {
    /// Each plant's trajectory with its role.
    pub trajectories: Vec<(Role, &'a Trajectory)>,
    /// Wall-clock timings of the run.
    pub timings: TwinTimings,
}

impl<'a> PlantRuns<'a> {
    /// The physics and the robot's one model (`Role::Model("model")`).
    pub fn physics_and_model(
        physics: &'a Trajectory,
        model: &'a Trajectory,
        timings: TwinTimings,
    ) -> Self {
        Self {
            trajectories: vec![(Role::Physics, physics), (Role::Model("model"), model)],
            timings,
        }
    }
}

/// A robot, written once: its scenario, timing, signals, summary, metrics, linearisations
/// and validation, with its [`Experiment`] and its [`RobotRun`]. [`Lab`] derives every lab
/// command from it.
pub trait Robot: Sized + Send + Sync + 'static {
    /// A scenario checked and prepared: it names the scenario type and what a run produces.
    type Experiment: Experiment;

    /// The name on the command line.
    const NAME: &'static str;
    /// One line about the robot, for help texts.
    const DESCRIPTION: &'static str;
    /// The name on the command line ([`Robot::NAME`]).
    fn name(&self) -> &'static str {
        Self::NAME
    }
    /// The controller's state vector, in order, with units.
    const STATES: &'static [Signal];
    /// The input vector, in order, with units.
    const INPUTS: &'static [Signal];
    /// The experiment's timing.
    fn timing(&self, exp: &Self::Experiment) -> Timing;
    /// Symmetric input limits `|u_i| ≤ limit_i` (infinite where the robot saturates
    /// inside its own actuators).
    fn input_limits(&self, exp: &Self::Experiment) -> Vec<f64>;
    /// The files the experiment was built from (URDF, parameter files), named in the
    /// summary with their content hash.
    fn assets(&self, _exp: &Self::Experiment) -> Vec<std::path::PathBuf> {
        Vec::new()
    }
    /// The seeds of the run's random numbers, by what they draw (none: the run is
    /// deterministic without any), written into summaries and sweep manifests.
    fn seeds(&self, _exp: &Self::Experiment) -> Vec<(String, u64)> {
        Vec::new()
    }
    /// The scenario keys a seeded random reset of an environment draws, each uniformly in
    /// its range (none: a random reset starts where the scenario does).
    const RESET_RANGES: &'static [ResetRange] = &[];
    /// Action levels an environment offers beyond the plant's own input (none by default).
    const ACTION_LEVELS: &'static [crate::env::ActionLevel] = &[];
    /// `plant` (this experiment's plant of role `role`) driven through the inner loops of
    /// action level `level`, one of [`Robot::ACTION_LEVELS`]; `None` where the robot has no
    /// such level.
    fn inner_loop(
        &self,
        _exp: &Self::Experiment,
        _level: &str,
        _role: Role,
        _plant: Box<dyn crate::twin::Plant>,
    ) -> Result<Option<crate::env::InnerLoop>, RobotError> {
        Ok(None)
    }
    /// An environment's reward and termination rules for this experiment: the
    /// experiment's own, or by default `Q = I`, `R = 0` about the origin and no bounds
    /// beyond divergence.
    fn episode_rules(&self, exp: &Self::Experiment) -> EpisodeRules {
        exp.episode_rules().unwrap_or_else(|| {
            let n = Self::STATES.len();
            EpisodeRules {
                q: vec![1.0; n],
                r: vec![0.0; Self::INPUTS.len()],
                x_ref: vec![0.0; n],
                u_ref: vec![0.0; Self::INPUTS.len()],
                bounds: Vec::new(),
            }
        })
    }
    /// The run's summary.
    fn summary(&self, exp: &Self::Experiment, run: &RunOf<Self>) -> Result<Summary, RobotError>;
    /// Named figures of merit of a run (the columns of a sweep).
    fn metrics(&self, exp: &Self::Experiment, run: &RunOf<Self>) -> Vec<(String, f64)>;
    /// Figures of merit of a scenario, by default [`Robot::metrics`] of a run without
    /// recording; a robot whose sweep metric needs more plants or runs overrides it.
    fn evaluate(&self, exp: &Self::Experiment) -> Result<Vec<(String, f64)>, RobotError> {
        let run = exp.run(None)?;
        Ok(self.metrics(exp, &run))
    }
    /// The linearisation sources the robot has, in the order `linearize` lists them.
    fn linearization_sources(&self) -> Vec<LinearizationSource> {
        LinearizationSource::ALL.to_vec()
    }
    /// The linearisation from `source`, or `None` where the robot has no such source.
    fn linearize(
        &self,
        _exp: &Self::Experiment,
        _source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, RobotError> {
        Ok(None)
    }
    /// The robot's section of the validation report (deterministic).
    fn validate(&self) -> Result<ReportSection, RobotError>;
    /// The same with every seed of the report's random numbers replaced by `seed`
    /// (`twinlab validate --seed`); a robot without random numbers ignores it.
    fn validate_seeded(&self, _seed: u64) -> Result<ReportSection, RobotError> {
        self.validate()
    }
    /// What `bench` ran, in one line.
    fn bench_description(&self, exp: &Self::Experiment) -> String {
        let t = self.timing(exp);
        format!(
            "{}, physics every {} s ({} substeps), control every {} s, recording off",
            self.name(),
            t.dt,
            t.substeps,
            t.control_period
        )
    }
}

/// Any [`Robot`] as a [`LabRobot`]: the one implementation of the lab commands.
pub struct Lab<R>(pub R);

impl<R: Robot> Lab<R> {
    fn err(&self) -> impl Fn(&dyn std::fmt::Display) -> LabError {
        lab_err(self.0.name())
    }

    fn experiment(&self, v: &toml::Value) -> Result<R::Experiment, LabError> {
        let s: ScenarioOf<R> = typed(self.0.name(), v)?;
        R::Experiment::build(s).map_err(|e| self.err()(&e))
    }

    /// The summary JSON with the robot's signals and the run's provenance added.
    fn summary_json(&self, exp: &R::Experiment, mut json: serde_json::Value) -> serde_json::Value {
        if let serde_json::Value::Object(map) = &mut json {
            map.entry("robot").or_insert_with(|| self.0.name().into());
            map.insert(
                "signals".into(),
                serde_json::json!({ "states": R::STATES, "inputs": R::INPUTS }),
            );
            let assets: Vec<twinlab_sim::assets::AssetRef> = self
                .0
                .assets(exp)
                .iter()
                .map(|p| twinlab_sim::assets::AssetRef::of(p))
                .collect();
            let mut provenance = crate::provenance::json();
            provenance["assets"] = serde_json::json!(assets);
            provenance["seeds"] = self
                .0
                .seeds(exp)
                .into_iter()
                .map(|(what, seed)| (what, serde_json::json!(seed)))
                .collect::<serde_json::Map<_, _>>()
                .into();
            map.insert("provenance".into(), provenance);
        }
        json
    }
}

impl<R: Robot> LabRobot for Lab<R> {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn describe(&self) -> &'static str {
        R::DESCRIPTION
    }
    fn default_scenario(&self) -> toml::Value {
        untyped(self.0.name(), &ScenarioOf::<R>::default())
            .unwrap_or(toml::Value::Table(Default::default()))
    }
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError> {
        crate::scenario::parse_value::<ScenarioOf<R>>(text, source_name).map_err(|e| self.err()(&e))
    }
    fn check_scenario(&self, v: &toml::Value) -> Result<(), LabError> {
        self.experiment(v).map(|_| ())
    }
    fn seeds(&self, v: &toml::Value) -> Result<Vec<(String, u64)>, LabError> {
        Ok(self.0.seeds(&self.experiment(v)?))
    }
    fn assets(&self, v: &toml::Value) -> Result<Vec<twinlab_sim::assets::AssetRef>, LabError> {
        let exp = self.experiment(v)?;
        Ok(self
            .0
            .assets(&exp)
            .iter()
            .map(|p| twinlab_sim::assets::AssetRef::of(p))
            .collect())
    }
    fn run(&self, v: &toml::Value, rrd: Option<&Path>) -> Result<RunOutput, LabError> {
        let exp = self.experiment(v)?;
        let app_id = format!("twinlab_{}", self.0.name());
        let run = crate::lab::record_run(self.0.name(), &app_id, rrd, |rec| {
            let run = exp.run(rec).map_err(|e| e.to_string())?;
            let summary = self.0.summary(&exp, &run).map_err(|e| e.to_string())?;
            if let Some(rec) = rec {
                rec.markdown("summary", &summary.markdown)
                    .map_err(|e| e.to_string())?;
            }
            Ok::<_, String>((run, summary))
        })?;
        let (run, summary) = run;
        let states: Vec<&str> = R::STATES.iter().map(|s| s.name).collect();
        let inputs: Vec<&str> = R::INPUTS.iter().map(|s| s.name).collect();
        let mut series = Vec::new();
        for (i, (role, t)) in run.plants().trajectories.into_iter().enumerate() {
            series.extend(trajectory_columns(
                role.label(),
                t,
                &states,
                &inputs,
                i == 0,
            ));
        }
        series.extend(run.extra_series());
        Ok(RunOutput {
            markdown: summary.markdown,
            json: self.summary_json(&exp, summary.json),
            series,
        })
    }
    fn evaluate(&self, v: &toml::Value) -> Result<Vec<(String, f64)>, LabError> {
        let exp = self.experiment(v)?;
        self.0.evaluate(&exp).map_err(|e| self.err()(&e))
    }
    fn linearize(
        &self,
        v: &toml::Value,
        source: LinearizationSource,
    ) -> Result<LinearizationOutput, LabError> {
        let exp = self.experiment(v)?;
        self.0
            .linearize(&exp, source)
            .map_err(|e| self.err()(&e))?
            .ok_or_else(|| LabError {
                robot: self.0.name(),
                message: format!("no `{}` linearisation for this robot", source.name()),
            })
    }
    fn linearization_sources(&self) -> Vec<LinearizationSource> {
        self.0.linearization_sources()
    }
    fn validate(&self) -> Result<ReportSection, LabError> {
        self.0.validate().map_err(|e| self.err()(&e))
    }
    fn validate_seeded(&self, seed: u64) -> Result<ReportSection, LabError> {
        self.0.validate_seeded(seed).map_err(|e| self.err()(&e))
    }
    fn export_mjcf(&self, v: &toml::Value) -> Result<String, LabError> {
        let exp = self.experiment(v)?;
        let (urdf, options) = exp
            .mjcf_export()
            .map_err(|e| self.err()(&e))?
            .ok_or_else(|| LabError {
                robot: self.0.name(),
                message: "no MJCF export for this robot".into(),
            })?;
        twinlab_sim::mjcf::to_mjcf(urdf, &options).map_err(|e| self.err()(&e))
    }
    fn make_env(
        &self,
        scenario: &toml::Value,
        plant: &str,
        action: &str,
    ) -> Result<Box<dyn crate::env::Env + '_>, LabError> {
        Ok(Box::new(crate::env::RobotEnv::new(
            &self.0, scenario, plant, action,
        )?))
    }
    fn bench(&self, v: &toml::Value, recorded_run: bool) -> Result<BenchOutput, LabError> {
        let exp = self.experiment(v)?;
        let timing = self.0.timing(&exp);
        let twin = exp.twin(false).map_err(|e| self.err()(&e))?;
        let limits = Saturation(nalgebra::DVector::from_vec(self.0.input_limits(&exp)));
        crate::lab::bench_twin(
            self.0.name(),
            self.0.bench_description(&exp),
            twin,
            timing.duration,
            timing.dt,
            timing.physics_steps_per_control(),
            &limits,
            recorded_run,
            |rec| {
                exp.run(Some(rec))
                    .map(|r| r.plants().timings)
                    .map_err(|e| e.to_string())
            },
        )
    }
}
