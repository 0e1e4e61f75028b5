//! A robot for the stages' unit tests: a mass on a line, pushed by a known force, whose one
//! fittable key is its mass, replayed by the analytic model itself (so that a log made by
//! the same replay is fitted exactly, and any error is the stage's).

use super::log::Log;
use super::problem::Problem;
use crate::capabilities::{Capabilities, Fitting, ReplayAt};
use crate::prelude::*;
use crate::twin::{Member, ModelPlant};
use nalgebra::{DMatrix, DVector};
use std::marker::PhantomData;
use twinlab_control::StateFeedback;
use twinlab_models::particle::Particle;

/// The control period (s) and the log's length.
pub const DT: f64 = 0.01;
/// Samples in a test log.
pub const SAMPLES: usize = 200;

/// Its scenario: the mass alone.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mass {
    /// The mass (kg).
    pub mass: f64,
}

impl Default for Mass {
    fn default() -> Self {
        Self { mass: 1.0 }
    }
}

/// The mass's fittable key.
const KEYS: [FitKey; 1] = [FitKey {
    key: "mass",
    lower: 0.1,
    upper: 10.0,
    unit: "kg",
    explains: &["position", "velocity"],
    in_models: false,
}];

impl Robot for Mass {
    type Scenario = Mass;
    const NAME: &'static str = "mass";
    const DESCRIPTION: &'static str = "a mass on a line";
    const STATES: &'static [Signal] =
        &[Signal::new("position", "m"), Signal::new("velocity", "m/s")];
    const INPUTS: &'static [Signal] = &[Signal::new("force", "N")];
    fn build(s: Mass) -> RobotResult<Self> {
        crate::scenario::check_positive("mass", s.mass, 100.0, "kg")?;
        Ok(s)
    }
    fn timing(&self) -> Timing {
        Timing::new(DT, 1, DT, DT, 2.0)
    }
    fn input_limits(&self) -> Vec<f64> {
        vec![f64::INFINITY]
    }
    fn twin(&self, _models: bool) -> RobotResult<Twin> {
        let plant = self.plant(&DVector::zeros(2))?;
        let k = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let controller = StateFeedback::regulator(k, "PD");
        let member = Member::new(Role::Physics, plant, Box::new(controller));
        Ok(Twin::new(vec![member], &["position", "velocity"], 1e6))
    }
    fn summary(&self, _run: &Run) -> RobotResult<Summary> {
        Ok(Summary {
            markdown: String::new(),
            json: serde_json::json!({}),
        })
    }
    fn metrics(&self, _run: &Run) -> Vec<(String, f64)> {
        Vec::new()
    }
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default().fitting(self)
    }
}

impl Mass {
    /// The mass's plant from state `x`.
    pub fn replay(&self, x: &DVector<f64>) -> BoxedPlant {
        self.plant(x).expect("a mass within its bounds")
    }

    fn plant(&self, x: &DVector<f64>) -> RobotResult<BoxedPlant> {
        let model = Particle::new(self.mass)?;
        Ok(Box::new(ModelPlant::new(
            model,
            x.clone(),
            DT,
            Box::new(|_| Vec::new()),
        )))
    }
}

impl Fitting for Mass {
    fn fit_keys(&self) -> &'static [FitKey] {
        &KEYS
    }
    fn replay_plant(&self, at: ReplayAt<'_>) -> RobotResult<Option<BoxedPlant>> {
        self.plant(at.x).map(Some)
    }
}

/// The force the test logs push with: two tones, so that the mass shows in both states.
pub fn force(t: f64) -> f64 {
    (3.0 * t).sin() + 0.5 * (11.0 * t).cos()
}

/// A log of the mass `mass` from rest under [`force`], with white noise of `sigma` on both
/// states drawn from `seed`.
pub fn log_of(mass: f64, sigma: f64, seed: u64) -> Log {
    log_switching(mass, (SAMPLES, mass), SAMPLES, sigma, seed)
}

/// A log of `samples` samples of the mass `before` from rest under [`force`], which becomes
/// the mass `after.1` (its state kept) from sample `after.0` on; white noise of `sigma` on
/// both states drawn from `seed`.
pub fn log_switching(
    before: f64,
    after: (usize, f64),
    samples: usize,
    sigma: f64,
    seed: u64,
) -> Log {
    let mut plant = Mass { mass: before }.replay(&DVector::zeros(2));
    let mut log = Log {
        source: "mass.csv".into(),
        t: Vec::new(),
        x: Vec::new(),
        u: Vec::new(),
        measured: vec![true, true],
        own_layout: false,
    };
    for k in 0..samples {
        if k == after.0 {
            plant = Mass { mass: after.1 }.replay(&plant.state());
        }
        let t = k as f64 * DT;
        let u = DVector::from_element(1, force(t));
        log.t.push(t);
        log.x.push(plant.state());
        log.u.push(u.clone());
        plant.set_input(&u);
        plant.step();
    }
    if sigma > 0.0 {
        log.add_noise(sigma, seed);
    }
    log
}

/// The default scenario as a tree.
pub fn scenario() -> toml::Value {
    toml::Value::try_from(Mass::default()).unwrap()
}

/// The problem of fitting the mass to `log` from the default scenario, residuals at every
/// `stride`-th sample, with noise levels of 1e-3 (the log's own, for a noise-free one, would
/// be the integrator's). The log and the scenario are leaked, so that the problem outlives
/// the test's borrows: a few kilobytes per test.
pub fn problem(log: Log, stride: usize) -> Problem<'static, Mass> {
    Problem {
        base: Box::leak(Box::new(scenario())),
        log: Box::leak(Box::new(log)),
        measured: vec![true, true],
        keys: vec!["mass".into()],
        role: Role::Physics,
        sigma: vec![1e-3, 1e-3],
        steps: 1,
        stride,
        floor_steps: false,
        robot: PhantomData,
    }
}
