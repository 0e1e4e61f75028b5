//! The quadrotor flown at the level of collective thrust and body rates: the plant behind
//! the cascade's two lowest stages (the body-rate LQR and the mixer).

use super::cascade::Cascade;
use super::experiment::{QuadrotorError, QuadrotorExperiment};
use crate::env::{ActionLevel, InnerLoop};
use crate::twin::{LinkPoses, Plant};
use nalgebra::DVector;

/// The environments' `rates` action level.
pub const RATE_LEVEL: ActionLevel = ActionLevel {
    name: "rates",
    inputs: &RATE_INPUTS,
    describe: "collective thrust and body rates, through the cascade's body-rate LQR and mixer",
};

/// `plant` at action level `level` (`rates`; `None` for any other): flown through a fresh
/// cascade's lower loops, the collective thrust within what the four rotors give
/// (`4 f_max / m`), the rates within ±[`RATE_LIMIT`], the reward's input weights 0.01
/// about hover (`[g, 0, 0, 0]`).
pub fn inner_loop(
    exp: &QuadrotorExperiment,
    level: &str,
    plant: Box<dyn Plant>,
) -> Result<Option<InnerLoop>, QuadrotorError> {
    if level != RATE_LEVEL.name {
        return Ok(None);
    }
    let (f_max, rate) = (exp.config.rotor.thrust_limits[1], RATE_LIMIT);
    Ok(Some(InnerLoop {
        plant: Box::new(RateLoop::new(plant, exp.cascade()?)),
        limits: vec![4.0 * f_max / exp.body.mass, rate, rate, rate],
        r: vec![0.01; 4],
        u_ref: vec![exp.scenario.gravity, 0.0, 0.0, 0.0],
    }))
}

/// Inputs of the rate level: the mass-normalised collective thrust `c` (m/s², RPG's
/// convention: `g` at hover) and body rates (rad/s).
pub const RATE_INPUTS: [crate::robot::Signal; 4] = crate::robot::signals(
    ["collective", "rate_x", "rate_y", "rate_z"],
    ["m/s²", "rad/s", "rad/s", "rad/s"],
);

/// The body-rate commands an environment accepts (rad/s), about each body axis.
pub const RATE_LIMIT: f64 = 10.0;

/// A quadrotor plant (physics or model) whose input is `[c, ω_x, ω_y, ω_z]`: at
/// each new input the cascade's body-rate LQR and mixer turn it into rotor thrust commands
/// for the state then, as the full cascade does once per control period.
pub struct RateLoop {
    inner: Box<dyn Plant>,
    cascade: Cascade,
}

impl RateLoop {
    /// `inner` flown through `cascade`'s lower loops.
    pub fn new(inner: Box<dyn Plant>, cascade: Cascade) -> Self {
        Self { inner, cascade }
    }
}

impl Plant for RateLoop {
    fn state(&self) -> DVector<f64> {
        self.inner.state()
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        let x = self.inner.state();
        let thrusts = self.cascade.rate_command(&x, u[0], [u[1], u[2], u[3]]);
        self.inner.set_input(&thrusts);
    }
    fn step(&mut self) {
        self.inner.step();
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn link_poses(&self) -> LinkPoses {
        self.inner.link_poses()
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        self.inner.telemetry()
    }
    fn fault(&self) -> Option<String> {
        self.inner.fault()
    }
}
