//! The [`Robot`] trait: what a robot is, written once per robot, on its prepared experiment
//! (a scenario checked, its URDF loaded, its controller designed). [`crate::lab::Lab`] turns
//! any `Robot` into a [`crate::interface::LabRobot`] with every lab command; the run itself
//! is generic ([`crate::runner::run`]).
//!
//! The trait is the core every robot must say, eleven items with no default: the scenario
//! type, the name, description, states and inputs, and `build`, `timing`, `input_limits`,
//! `twin`, `summary` and `metrics`. Everything a robot may have beyond that — drawing,
//! studies (linearisations, the validation report), environments, fitting, the export to a
//! second engine, provenance — is a group of its own ([`crate::capabilities`]), which the
//! twelfth item, [`Robot::capabilities`], hands over; a robot without a group says nothing
//! about it.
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
//! assert!(lab.export_mjcf(&scenario).is_err(), "and one without an export");
//! ```

use crate::capabilities::Capabilities;
use crate::error::RobotResult;
use crate::outputs::{LinearizationOutput, LinearizationSource};
use crate::run::Run;
use crate::signal::Signal;
use crate::timing::Timing;
use crate::twin::Twin;
use serde::{de::DeserializeOwned, Serialize};

/// A run's summary: Markdown for people, JSON for programs.
pub struct Summary {
    /// Printed by `run` and stored in the recording.
    pub markdown: String,
    /// Written next to the recording as `<name>.summary.json`.
    pub json: serde_json::Value,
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

/// A robot, written once, on its prepared experiment: the core every lab command needs,
/// and the groups it has beyond it ([`Robot::capabilities`]).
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
    /// Checks the scenario (ranges, files) and prepares the experiment.
    fn build(scenario: Self::Scenario) -> RobotResult<Self>;
    /// The experiment's timing: the one source of the physics step and the periods.
    fn timing(&self) -> Timing;
    /// Symmetric input limits `|u_i| ≤ limit_i` (infinite where the robot saturates
    /// inside its own actuators).
    fn input_limits(&self) -> Vec<f64>;
    /// The physics plant under its controller, and with `models` every other plant of the
    /// experiment (its models and the linear model it has) under its own: physics first.
    /// `bench` times the physics alone; `run` runs them all; an environment picks its
    /// plant from the whole twin.
    fn twin(&self, models: bool) -> RobotResult<Twin>;
    /// The summary of a finished run (Markdown and JSON).
    fn summary(&self, run: &Run) -> RobotResult<Summary>;
    /// Named figures of merit of a run (the columns of a sweep).
    fn metrics(&self, run: &Run) -> Vec<(String, f64)>;
    /// The groups the robot has beyond this core ([`crate::capabilities`]): none by
    /// default.
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default()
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
