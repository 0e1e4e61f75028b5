//! The quadrotor flown at the level of collective thrust and body rates: the plant behind
//! the cascade's two lowest stages (the body-rate LQR and the mixer).

use super::controller::Cascade;
use super::experiment::QuadrotorExperiment;
use nalgebra::DVector;
use twinlab_lab::env::{ActionLevel, InnerLoop};
use twinlab_lab::twin::{BoxedPlant, InputMapped, Plant};
use twinlab_lab::RobotError;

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
) -> Result<Option<InnerLoop>, RobotError> {
    if level != RATE_LEVEL.name {
        return Ok(None);
    }
    let (f_max, rate) = (exp.config.rotor.thrust_limits[1], RATE_LIMIT);
    Ok(Some(InnerLoop {
        plant: Box::new(rate_loop(plant, exp.cascade()?)),
        limits: vec![4.0 * f_max / exp.body.mass, rate, rate, rate],
        r: vec![0.01; 4],
        u_ref: vec![exp.scenario.gravity, 0.0, 0.0, 0.0],
    }))
}

/// Inputs of the rate level: the mass-normalised collective thrust `c` (m/s², RPG's
/// convention: `g` at hover) and body rates (rad/s).
pub const RATE_INPUTS: [twinlab_lab::Signal; 4] = twinlab_lab::signals(
    ["collective", "rate_x", "rate_y", "rate_z"],
    ["m/s²", "rad/s", "rad/s", "rad/s"],
);

/// The body-rate commands an environment accepts (rad/s), about each body axis.
pub const RATE_LIMIT: f64 = 10.0;

/// A quadrotor plant (physics or model) whose input is `[c, ω_x, ω_y, ω_z]`: at each new
/// input the cascade's body-rate LQR and mixer turn it into rotor thrust commands for the
/// state then, as the full cascade does once per control period.
pub fn rate_loop(inner: BoxedPlant, mut cascade: Cascade) -> InputMapped {
    let map =
        move |x: &DVector<f64>, u: &DVector<f64>| cascade.rate_command(x, u[0], [u[1], u[2], u[3]]);
    InputMapped::new(inner, Box::new(map))
}
