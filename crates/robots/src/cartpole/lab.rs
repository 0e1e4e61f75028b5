//! The cart-pole as a [`Robot`]: what the lab needs to run, sweep, linearise, validate and
//! bench it.

use super::experiment::{rows, summary_markdown, CartPoleError, Experiment, RunResult, MODEL};
use super::scenario::CartPoleScenario;
use super::sweep::{evaluate, SweepRow, SweepSettings};
use super::validation::{physics_linearization, report, seed_linearization};
use crate::lab::{LinearizationOutput, LinearizationSource, ReportSection};
use crate::robot::{Robot, Signal, Summary, Timing};
use crate::twin::{Role, Trajectory, Twin, TwinTimings};
use nalgebra::{DMatrix, DVector};
use twinlab_control::LqrDesign;
use twinlab_models::Linearization;

/// The cart-pole robot.
pub struct CartPole;

/// LQR with the scenario's weights on any `(A, B)`.
fn design(lin: &Linearization, sc: &CartPoleScenario) -> Result<LqrDesign, CartPoleError> {
    let q = DMatrix::from_diagonal(&DVector::from_row_slice(&sc.lqr.q));
    let r = DMatrix::from_element(1, 1, sc.lqr.r);
    Ok(if sc.lqr.discrete {
        LqrDesign::discrete(&lin.a, &lin.b, &q, &r, sc.control_period)?
    } else {
        LqrDesign::continuous(&lin.a, &lin.b, &q, &r)?
    })
}

fn row_metrics(r: &SweepRow) -> Vec<(String, f64)> {
    let b = |v: bool| if v { 1.0 } else { 0.0 };
    vec![
        ("physics_recovered".into(), b(r.physics_recovered)),
        ("model_recovered".into(), b(r.model_recovered)),
        ("linear_recovered".into(), b(r.linear_recovered)),
        ("linear_error".into(), r.linear_error),
        ("model_error".into(), r.model_error),
    ]
}

impl Robot for CartPole {
    type Scenario = CartPoleScenario;
    type Experiment = Experiment;
    type Run = RunResult;
    type Error = CartPoleError;

    fn name(&self) -> &'static str {
        "cartpole"
    }
    fn describe(&self) -> &'static str {
        "cart-pole (course notes «Dynamical systems in robotics», §5.2): LQR or cascaded PID on a Rapier multibody vs the nonlinear and linear models"
    }
    fn states(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::new("cart_position", "m"),
            Signal::new("pole_angle", "rad"),
            Signal::new("cart_velocity", "m/s"),
            Signal::new("pole_rate", "rad/s"),
        ];
        SIGNALS
    }
    fn inputs(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[Signal::new("force", "N")];
        SIGNALS
    }
    fn build(&self, scenario: CartPoleScenario) -> Result<Experiment, CartPoleError> {
        Experiment::new(scenario)
    }
    fn timing(&self, exp: &Experiment) -> Timing {
        let s = &exp.scenario;
        Timing {
            dt: s.dt,
            substeps: s.substeps,
            control_period: s.control_period,
            record_period: s.record_period,
            duration: s.duration,
        }
    }
    fn input_limits(&self, exp: &Experiment) -> Vec<f64> {
        vec![exp.scenario.force_limit]
    }
    fn assets(&self, exp: &Experiment) -> Vec<std::path::PathBuf> {
        vec![exp.scenario.urdf.clone()]
    }
    fn physics_twin(&self, exp: &Experiment) -> Result<Twin, CartPoleError> {
        exp.twin_of(&[Role::Physics])
    }
    fn run(
        &self,
        exp: &Experiment,
        recorder: Option<&twinlab_record::Recorder>,
    ) -> Result<RunResult, CartPoleError> {
        exp.run(recorder, true)
    }
    fn trajectories<'a>(&self, run: &'a RunResult) -> Vec<(Role, &'a Trajectory)> {
        let mut out = vec![(Role::Physics, &run.physics), (MODEL, &run.model)];
        out.extend(run.linear.iter().map(|l| (Role::Linear, l)));
        out
    }
    fn timings(&self, run: &RunResult) -> TwinTimings {
        run.timings
    }
    fn summary(&self, _exp: &Experiment, run: &RunResult) -> Result<Summary, CartPoleError> {
        Ok(Summary {
            markdown: summary_markdown(&run.summary),
            json: serde_json::to_value(&run.summary)
                .map_err(|e| CartPoleError::Config(e.to_string()))?,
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
        Ok(row_metrics(&evaluate(sc, &s)?))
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
        let d = design(&lin, &exp.scenario)?;
        Ok(Some(LinearizationOutput {
            source: source.name(),
            states: self.states().iter().map(|s| s.name.to_string()).collect(),
            inputs: vec!["force".into()],
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: Some(rows(&d.k)),
            closed_loop_poles: Some(d.continuous_poles().iter().map(|c| [c.re, c.im]).collect()),
        }))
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
