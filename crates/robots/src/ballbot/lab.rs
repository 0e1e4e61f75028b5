//! The ballbot as a [`Robot`].

use super::controller::design;
use super::experiment::{summary, BallbotError, BallbotExperiment, BallbotRun};
use super::plant::STATES;
use super::validation;
use crate::env::{ActionLevel, InnerLoop, ResetRange};
use crate::lab::{LinearizationOutput, LinearizationSource, ReportSection};
use crate::robot::{signals, Robot, Signal, Summary, Timing};
use crate::twin::Role;
use nalgebra::DVector;
use twinlab_models::ballbot::PlanarBallbot;
use twinlab_models::linearize::jacobians;

/// The ballbot robot.
pub struct Ballbot;

const UNITS: [&str; 16] = [
    "rad", "rad/s", "m", "m/s", "rad", "rad/s", "m", "m/s", "rad", "rad/s", "rad/s", "rad/s",
    "rad/s", "rad/s", "rad/s", "rad/s",
];

impl Robot for Ballbot {
    type Experiment = BallbotExperiment;

    const NAME: &'static str = "ballbot";
    const DESCRIPTION: &'static str = "ballbot (A. Dach's thesis on a ball-balancing robot): body on a ball, three omniwheels with jointed rollers in Rapier; LQ balance over PID-driven DC motors";
    const STATES: &'static [Signal] = &signals(STATES, UNITS);
    const INPUTS: &'static [Signal] = &[
        Signal::new("wheel_1_ref", "rad/s"),
        Signal::new("wheel_2_ref", "rad/s"),
        Signal::new("wheel_3_ref", "rad/s"),
        Signal::new("a1_ref", "m/s²"),
        Signal::new("a2_ref", "m/s²"),
    ];
    fn timing(&self, exp: &BallbotExperiment) -> Timing {
        let s = &exp.scenario;
        // The controller runs every physics step (the speed loop) and decimates its
        // balance loop itself.
        Timing::new(s.dt, s.substeps, s.dt, s.record_period, exp.duration())
    }
    fn input_limits(&self, _exp: &BallbotExperiment) -> Vec<f64> {
        // The motors' supply limits the drive inside the plant.
        vec![f64::INFINITY; 5]
    }
    fn assets(&self, exp: &BallbotExperiment) -> Vec<std::path::PathBuf> {
        let s = &exp.scenario;
        vec![s.params.clone(), s.urdf.clone(), s.ideal_urdf.clone()]
    }
    const RESET_RANGES: &'static [ResetRange] = &super::experiment::RESET_RANGES;
    const ACTION_LEVELS: &'static [ActionLevel] = &[super::voltages::VOLTAGE_LEVEL];
    fn inner_loop(
        &self,
        exp: &BallbotExperiment,
        level: &str,
        role: Role,
        _plant: Box<dyn crate::twin::Plant>,
    ) -> Result<Option<InnerLoop>, BallbotError> {
        super::voltages::inner_loop(exp, level, role)
    }
    fn summary(&self, exp: &BallbotExperiment, run: &BallbotRun) -> Result<Summary, BallbotError> {
        summary(exp, run)
    }
    fn metrics(&self, _exp: &BallbotExperiment, run: &BallbotRun) -> Vec<(String, f64)> {
        crate::metrics::named_fields!(run.metrics =>
            max_tilt, final_tilt, path_rms_error, push_excursion)
    }
    fn linearize(
        &self,
        exp: &BallbotExperiment,
        source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, BallbotError> {
        let (lin, input) = match source {
            LinearizationSource::Analytic => (
                jacobians::<_, 5>(&exp.planar, &DVector::zeros(4), &DVector::zeros(1))?,
                "a_ref",
            ),
            LinearizationSource::Seed => (PlanarBallbot::thesis().upright_linearization(), "a_ref"),
            LinearizationSource::Physics => (
                validation::physics_linearization(exp, 1e-3)?.physics,
                "torque",
            ),
        };
        let d = (source != LinearizationSource::Physics)
            .then(|| design(&lin, exp.scenario.q, exp.scenario.r))
            .transpose()?;
        let states = ["theta", "theta_dot", "x", "x_dot"];
        Ok(Some(LinearizationOutput::new(
            source,
            &states,
            &[input],
            &lin,
            d.as_ref(),
        )))
    }
    fn validate(&self) -> Result<ReportSection, BallbotError> {
        validation::report()
    }
    fn bench_description(&self, exp: &BallbotExperiment) -> String {
        let (s, w) = (&exp.scenario, &exp.params.wheel);
        format!(
            "ballbot, {} rollers per wheel ({} x {}), physics {} Hz, balance {} Hz, speed loop every step, recording off",
            w.rows * w.rollers_per_row, w.rows, w.rollers_per_row,
            (1.0 / s.dt).round(), (1.0 / s.balance_period).round()
        )
    }
}
