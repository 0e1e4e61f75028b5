//! The cart-pole as a [`Robot`]: what the lab needs to run, sweep, linearise, validate and
//! bench it.

use super::experiment::{summary_markdown, CartPoleError, Experiment, RunResult};
use super::sweep::{evaluate, SweepSettings};
use super::validation::{physics_linearization, report, seed_linearization};
use crate::env::ResetRange;
use crate::lab::{LinearizationOutput, LinearizationSource, ReportSection};
use crate::robot::{Robot, Signal, Summary, Timing};
use twinlab_models::Linearization;

/// The cart-pole robot.
pub struct CartPole;

impl Robot for CartPole {
    type Experiment = Experiment;

    const NAME: &'static str = "cartpole";
    const DESCRIPTION: &'static str = "cart-pole (course notes «Dynamical systems in robotics», §5.2): LQR or cascaded PID on a Rapier multibody vs the nonlinear and linear models";
    const STATES: &'static [Signal] = &[
        Signal::new("cart_position", "m"),
        Signal::new("pole_angle", "rad"),
        Signal::new("cart_velocity", "m/s"),
        Signal::new("pole_rate", "rad/s"),
    ];
    const INPUTS: &'static [Signal] = &[Signal::new("force", "N")];
    fn timing(&self, exp: &Experiment) -> Timing {
        crate::robot::scenario_timing!(exp.scenario)
    }
    fn input_limits(&self, exp: &Experiment) -> Vec<f64> {
        vec![exp.scenario.force_limit]
    }
    fn assets(&self, exp: &Experiment) -> Vec<std::path::PathBuf> {
        vec![exp.scenario.urdf.clone()]
    }
    const RESET_RANGES: &'static [ResetRange] = &super::scenario::RESET_RANGES;
    fn summary(&self, _exp: &Experiment, run: &RunResult) -> Result<Summary, CartPoleError> {
        Ok(Summary {
            markdown: summary_markdown(&run.summary),
            json: serde_json::to_value(&run.summary)?,
        })
    }
    fn metrics(&self, _exp: &Experiment, _run: &RunResult) -> Vec<(String, f64)> {
        Vec::new()
    }
    /// The sweep's metrics: each plant run on its own (a model diverging does not stop
    /// the physics), the models' errors over the first 3 s and the recovery verdicts.
    fn evaluate(&self, exp: &Experiment) -> Result<Vec<(String, f64)>, CartPoleError> {
        let sc = &exp.scenario;
        let s = SweepSettings {
            recovery_time: sc.duration,
            horizon: sc.duration.min(3.0),
            ..Default::default()
        };
        Ok(evaluate(sc, &s)?.metrics())
    }
    fn linearize(
        &self,
        exp: &Experiment,
        source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, CartPoleError> {
        let lin = match source {
            LinearizationSource::Analytic => Linearization {
                a: exp.linear.a.clone(),
                b: exp.linear.b.clone(),
            },
            LinearizationSource::Seed => seed_linearization(exp),
            LinearizationSource::Physics => physics_linearization(exp)?,
        };
        let d = exp.design_on(&lin)?;
        let states: Vec<&str> = Self::STATES.iter().map(|s| s.name).collect();
        Ok(Some(LinearizationOutput::new(
            source,
            &states,
            &["force"],
            &lin,
            Some(&d),
        )))
    }
    fn validate(&self) -> Result<ReportSection, CartPoleError> {
        report()
    }
    fn bench_description(&self, exp: &Experiment) -> String {
        let sc = &exp.scenario;
        format!(
            "cart-pole, physics + {:?} controller, dt = {} s, {} substeps, control every {} s, recording off",
            sc.controller, sc.dt, sc.substeps, sc.control_period
        )
    }
}
