//! The [`Robot`] trait: what a robot is, written once per robot, on its prepared experiment
//! (a scenario checked, its URDF loaded, its controller designed). [`crate::lab::Lab`] turns
//! any `Robot` into a [`crate::interface::LabRobot`] with every lab command; the run itself
//! is generic ([`crate::run::run`]).
//!
//! Eight items are the robot's own and have no default: the scenario type, the name,
//! description, states and inputs, and `build`, `timing`, `input_limits`, `twin`, `summary`
//! and `metrics`. Everything else — plots, views, assets, seeds, environments' reset ranges,
//! action levels and rules, linearisations, validation, the MJCF export, what a recording
//! draws — has a default.
//!
//! ```
//! use twinlab_lab::prelude::*;
//! use twinlab_lab::Lab;
//! use twinlab_lab::twin::{Member, ModelPlant, Role, Twin};
//! use twinlab_control::StateFeedback;
//! use twinlab_models::particle::Particle;
//! use nalgebra::{DMatrix, DVector};
//!
//! /// A 1 kg double integrator under PD control, with no engine at all (the model plays
//! /// the physics' part): the smallest robot the lab can drive.
//! #[derive(Clone, Default, serde::Serialize, serde::Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct Slider { target: f64 }
//!
//! impl Robot for Slider {
//!     type Scenario = Slider;
//!     const NAME: &'static str = "slider";
//!     const DESCRIPTION: &'static str = "a double integrator";
//!     const STATES: &'static [Signal] = &[Signal::new("position", "m"), Signal::new("velocity", "m/s")];
//!     const INPUTS: &'static [Signal] = &[Signal::new("force", "N")];
//!     fn build(s: Slider) -> RobotResult<Self> {
//!         twinlab_lab::scenario::check_finite("target", s.target)?;
//!         Ok(s)
//!     }
//!     fn timing(&self) -> Timing { Timing::new(0.01, 1, 0.01, 0.01, 5.0) }
//!     fn input_limits(&self) -> Vec<f64> { vec![10.0] }
//!     fn twin(&self, _models: bool) -> RobotResult<Twin> {
//!         let plant = ModelPlant::new(Particle::new(1.0)?, DVector::zeros(2), 0.01,
//!             Box::new(|_| Vec::new()));
//!         let pd = StateFeedback { k: DMatrix::from_row_slice(1, 2, &[10.0, 5.0]),
//!             x_ref: DVector::from_vec(vec![self.target, 0.0]), u_ref: DVector::zeros(1),
//!             label: "PD".into() };
//!         Ok(Twin::new(vec![Member::new(Role::Physics, Box::new(plant), Box::new(pd))],
//!             &["position", "velocity"], 1e6))
//!     }
//!     fn summary(&self, run: &Run) -> RobotResult<Summary> {
//!         let end = run.physics().x.last().map(|x| x[0]).unwrap_or(f64::NAN);
//!         Ok(Summary { markdown: format!("final position {end:.4} m"), json: serde_json::json!({ "final": end }) })
//!     }
//!     fn metrics(&self, run: &Run) -> Vec<(String, f64)> {
//!         vec![("final_error".into(), (run.physics().x.last().map(|x| x[0]).unwrap_or(f64::NAN) - self.target).abs())]
//!     }
//! }
//!
//! let lab = Lab::<Slider>::new();
//! use twinlab_lab::LabRobot;
//! let scenario = lab.parse_scenario("target = 0.5", "inline").unwrap();
//! let metrics = lab.evaluate(&scenario).unwrap();
//! assert!(metrics[0].1 < 1e-3, "the PD loop settles on the target");
//! assert!(lab.parse_scenario("target = 'x'", "inline").is_err());
//! assert!(lab.validate().is_err(), "a robot without a report says so");
//! ```

use crate::env::{ActionLevel, Bound, EpisodeRules, InnerLoop, ResetRange};
use crate::error::RobotResult;
use crate::outputs::{LinearizationOutput, LinearizationSource, ReportSection};
use crate::recording::{PlotSpec, View};
use crate::run::Run;
use crate::signal::Signal;
use crate::timing::Timing;
use crate::twin::{BoxedPlant, Role, Twin};
use serde::{de::DeserializeOwned, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use twinlab_record::{RecordError, Recorder};
use twinlab_sim::mjcf::MjcfOptions;
use twinlab_sim::UrdfModel;

/// A run's summary: Markdown for people, JSON for programs.
pub struct Summary {
    /// Printed by `run` and stored in the recording.
    pub markdown: String,
    /// Written next to the recording as `<name>.summary.json`.
    pub json: serde_json::Value,
}

impl<'a> Description<'a> {
    /// A description: the URDF drawn, the physics' URDF, the export's options.
    pub fn new(
        drawn: &'a Arc<UrdfModel>,
        physics: &'a UrdfModel,
        mjcf: RobotResult<MjcfOptions>,
    ) -> Self {
        Self {
            drawn,
            physics,
            mjcf,
        }
    }
}

impl Summary {
    /// A summary of a heading, a Markdown paragraph, and the run's figures of merit as a
    /// table; the JSON is `json` (an object) with the figures added under `metrics`.
    pub fn of_metrics(
        heading: &str,
        paragraph: &str,
        metrics: &[(String, f64)],
        mut json: serde_json::Value,
    ) -> Self {
        let rows: String = metrics
            .iter()
            .map(|(n, v)| format!("| {n} | {v:.4e} |\n"))
            .collect();
        let markdown =
            format!("# {heading}\n\n{paragraph}\n\n| quantity | value |\n|---|---|\n{rows}");
        if let serde_json::Value::Object(map) = &mut json {
            let by_name = metrics
                .iter()
                .map(|(n, v)| (n.clone(), serde_json::json!(v)));
            map.insert("metrics".into(), by_name.collect());
        }
        Self { markdown, json }
    }
}

/// What a robot is made of, for drawing and for peer engines.
pub struct Description<'a> {
    /// The URDF its recordings draw (the nominal one, which the models read).
    pub drawn: &'a Arc<UrdfModel>,
    /// The URDF its physics plant loads (the nominal one with the scenario's `physics.*`
    /// scales applied).
    pub physics: &'a UrdfModel,
    /// What `export mjcf` adds to `physics` for running the robot in a peer engine
    /// (actuators, floor, contact classes; the solver step is the robot's timing), or why
    /// this experiment has no export.
    pub mjcf: RobotResult<MjcfOptions>,
}

/// A robot, written once, on its prepared experiment: what [`crate::lab::Lab`] needs for
/// every lab command.
pub trait Robot: Sized + Send + Sync + 'static {
    /// The scenario: serde with defaults for every key and `deny_unknown_fields`.
    type Scenario: Serialize + DeserializeOwned + Default + Clone;

    /// The name on the command line.
    const NAME: &'static str;
    /// One line about the robot, for help texts.
    const DESCRIPTION: &'static str;
    /// The controller's state vector, in order, with units.
    const STATES: &'static [Signal];
    /// The input vector, in order, with units.
    const INPUTS: &'static [Signal];
    /// The recording's plots (none: one per state and input, from [`Robot::STATES`] and
    /// [`Robot::INPUTS`]).
    const PLOTS: &'static [PlotSpec] = &[];
    /// Time-series views over telemetry signals (none by default; every signal is
    /// recorded all the same, under `telemetry/`).
    const VIEWS: &'static [View] = &[];
    /// An entity a second 3D view follows, for a robot that travels far.
    const FOLLOW: Option<&'static str> = None;
    /// The scenario keys a seeded random reset of an environment draws, each uniformly in
    /// its range (none: a random reset starts where the scenario does).
    const RESET_RANGES: &'static [ResetRange] = &[];
    /// Action levels an environment offers beyond the plant's own input (none by default).
    const ACTION_LEVELS: &'static [ActionLevel] = &[];
    /// The linearisation sources the robot has, in the order `linearize` lists them.
    const LINEARIZATION_SOURCES: &'static [LinearizationSource] = &[];
    /// Why a metric can be NaN at a point that did not fail, per metric name (a sweep's
    /// manifest quotes it for every such value).
    const METRIC_NOTES: &'static [(&'static str, &'static str)] = &[];
    /// The scenario keys `identify` can fit, each with its bounds (none by default).
    const FIT_KEYS: &'static [crate::fit_key::FitKey] = &[];

    /// Checks the scenario (ranges, files) and prepares the experiment.
    fn build(scenario: Self::Scenario) -> RobotResult<Self>;
    /// The experiment's timing: the one source of the physics step and the periods.
    fn timing(&self) -> Timing;
    /// Symmetric input limits `|u_i| ≤ limit_i` (infinite where the robot saturates
    /// inside its own actuators).
    fn input_limits(&self) -> Vec<f64>;
    /// The bounds of an environment's plant-level action space, `|u_i| ≤ limit_i`: the
    /// input limits by default. A robot whose inputs the twin does not saturate (infinite
    /// limits) gives finite physical ones here, as Gymnasium's checkers and most learning
    /// libraries need; actions beyond are refused, and the twin's runs are unaffected.
    fn action_limits(&self) -> Vec<f64> {
        self.input_limits()
    }
    /// The physics plant under its controller, and with `models` every other plant of the
    /// experiment (its models and the linear model it has) under its own: physics first.
    /// `bench` times the physics alone; `run` runs them all; an environment picks its
    /// plant from the whole twin.
    fn twin(&self, models: bool) -> RobotResult<Twin>;
    /// The summary of a finished run (Markdown and JSON).
    fn summary(&self, run: &Run) -> RobotResult<Summary>;
    /// Named figures of merit of a run (the columns of a sweep).
    fn metrics(&self, run: &Run) -> Vec<(String, f64)>;

    /// The files the experiment was built from (URDF, parameter files), named in the
    /// summary with their content hash.
    fn assets(&self) -> Vec<PathBuf> {
        Vec::new()
    }
    /// The seeds of the run's random numbers, by what they draw (none: the run is
    /// deterministic without any), written into summaries and sweep manifests.
    fn seeds(&self) -> Vec<(String, u64)> {
        Vec::new()
    }
    /// Figures of merit of the scenario for a sweep, where they need more than one run of
    /// the twin (each plant run on its own, say); `None`, the default, means
    /// [`Robot::metrics`] of one run without recording.
    fn evaluate(&self) -> RobotResult<Option<Vec<(String, f64)>>> {
        Ok(None)
    }
    /// `plant` (this experiment's plant of role `role`) driven through the inner loops of
    /// action level `level`, one of [`Robot::ACTION_LEVELS`]; `None` where the robot has no
    /// such level.
    fn inner_loop(
        &self,
        _level: &str,
        _role: Role,
        _plant: BoxedPlant,
    ) -> RobotResult<Option<InnerLoop>> {
        Ok(None)
    }
    /// An environment's reward and termination rules: by default `Q = I`, `R = 0` about the
    /// origin and no bounds beyond divergence.
    fn episode_rules(&self) -> EpisodeRules {
        let (n, m) = (Self::STATES.len(), Self::INPUTS.len());
        EpisodeRules {
            q: vec![1.0; n],
            r: vec![0.0; m],
            x_ref: vec![0.0; n],
            u_ref: vec![0.0; m],
            bounds: Vec::<Bound>::new(),
        }
    }
    /// The plant of role `role` (physics or a model) started from state `x`, its actuators
    /// primed with the inputs `history` held before (oldest first, one per control period;
    /// motors with lag or latency need them): what `identify` replays a log's segments on.
    /// `None` where the robot has no such replay.
    fn replay_plant(
        &self,
        _role: Role,
        _x: &nalgebra::DVector<f64>,
        _history: &[nalgebra::DVector<f64>],
    ) -> RobotResult<Option<BoxedPlant>> {
        Ok(None)
    }
    /// First guesses, by equation error, for those of `keys` that enter the logged signals
    /// linearly (a linear least-squares fit on the log itself, no replay): `(key, value)`
    /// for each it can guess. `identify` starts the fit from them instead of the scenario's
    /// values and reports them (none by default).
    fn first_guess(&self, _log: &crate::identify::log::Log, _keys: &[&str]) -> Vec<(String, f64)> {
        Vec::new()
    }
    /// The inputs the `role` plant's replay is driven by, where they are not
    /// [`Robot::INPUTS`] (`None`, the default): `identify` reads these columns from the log
    /// instead.
    fn replay_inputs(&self, _role: Role) -> Option<crate::identify::log::ReplayInputs> {
        None
    }
    /// Which of the robot's states the `role` plant's replay predicts (all by default):
    /// `identify` compares only those with the log. A simplified model that leaves a state
    /// out, or derives it from the others, says so here.
    fn replayed_states(&self, _role: Role) -> Vec<bool> {
        vec![true; Self::STATES.len()]
    }
    /// How much input history (s) a replay needs before its start (motors with lag or
    /// latency): `identify` starts no segment earlier in the log (none by default).
    fn replay_warm_up(&self) -> f64 {
        0.0
    }
    /// Where `identify` may start a replay of the `role` plant: from any logged state (the
    /// default, multiple shooting) or only from rest at the log's start.
    fn replay_start(&self, _role: Role) -> crate::fit_key::ReplayStart {
        crate::fit_key::ReplayStart::AnyLoggedState
    }
    /// The physics plant's own stage between its input and the rigid-body engine (motors,
    /// servos, rotor drag, pushes) and its reading of the engine's state, for running the
    /// robot's controller on a second engine (none: the robot has no such stage; see
    /// [`crate::engine`]).
    fn engine_stage(&self) -> RobotResult<Option<Box<dyn crate::engine::EngineStage>>> {
        Ok(None)
    }
    /// The robot's description: the URDF it is drawn with, the physics plant's URDF and
    /// what an MJCF export adds to it (none: recordings have its signals only, and there is
    /// no export).
    fn description(&self) -> Option<Description<'_>> {
        None
    }
    /// What a recording shows of the robot's own at the end of a run (a reference path, a
    /// flown trail), beside the shared layout; called after a failed run too.
    fn draw(&self, _rec: &Recorder, _run: &Run) -> Result<(), RecordError> {
        Ok(())
    }
    /// The linearisation from `source`, or `None` where the robot has no such source.
    fn linearize(&self, _source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        Ok(None)
    }
    /// The robot's section of the validation report (deterministic; none: the robot has no
    /// report).
    fn validate() -> RobotResult<Option<ReportSection>> {
        Ok(None)
    }
    /// The same with every seed of the report's random numbers replaced by `seed`
    /// (`twinlab validate --seed`); a robot without random numbers ignores it.
    fn validate_seeded(_seed: u64) -> RobotResult<Option<ReportSection>> {
        Self::validate()
    }
    /// What `bench` ran, in one line.
    fn bench_description(&self) -> String {
        let t = self.timing();
        format!(
            "{}, physics every {} s ({} substeps), control every {} s, recording off",
            Self::NAME,
            t.dt,
            t.substeps,
            t.control_period
        )
    }
}

/// A linearisation of robot `R` from `source` with its design, if any, named by the
/// robot's own states and inputs.
pub fn linearization<R: Robot>(
    source: LinearizationSource,
    lin: &twinlab_models::Linearization,
    design: Option<&twinlab_control::LqrDesign>,
) -> LinearizationOutput {
    let states = crate::signal::names(R::STATES);
    let inputs = crate::signal::names(R::INPUTS);
    LinearizationOutput::new(source, &states, &inputs, lin, design)
}
