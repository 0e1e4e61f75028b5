//! The ballbot driven by raw motor commands: the three DC motors' terminal voltages, with
//! the wheel-speed loops bypassed.

use super::experiment::BallbotExperiment;
use super::scenario::ModelKind;
use twinlab_lab::env::{ActionLevel, InnerLoop};
use twinlab_lab::identify::log::ReplayInputs;
use twinlab_lab::twin::Role;
use twinlab_lab::RobotError;
use twinlab_lab::{signals, Signal};

/// Inputs of the voltage level.
pub const VOLTAGE_INPUTS: [Signal; 3] =
    signals(["voltage_1", "voltage_2", "voltage_3"], ["V", "V", "V"]);

/// The environments' `voltages` action level.
pub const VOLTAGE_LEVEL: ActionLevel = ActionLevel {
    name: "voltages",
    inputs: &VOLTAGE_INPUTS,
    describe: "the three motors' terminal voltages, the wheel-speed loops bypassed",
};

/// The physics at action level `level` (`voltages`; `None` for any other): a fresh physics
/// plant whose inputs are the motor voltages, within the supply, with no weight in the
/// reward. Only the physics has motors to drive: other roles are refused.
pub fn inner_loop(
    exp: &BallbotExperiment,
    level: &str,
    role: Role,
) -> Result<Option<InnerLoop>, RobotError> {
    if level != VOLTAGE_LEVEL.name {
        return Ok(None);
    }
    if role != Role::Physics {
        return Err(RobotError::Config(format!(
            "action `voltages` drives the physics plant's motors; the `{role}` plant has none to drive"
        )));
    }
    let mut plant = exp.physics()?;
    plant.set_open_loop_voltages(true);
    let supply = exp.params.motor.supply_voltage;
    Ok(Some(InnerLoop {
        plant: Box::new(plant),
        limits: vec![supply; 3],
        r: vec![0.0; 3],
        u_ref: vec![0.0; 3],
    }))
}

/// What a replay of the model is driven by: for `model = "drives"` the motor voltages
/// ([`VOLTAGE_INPUTS`], the physics' telemetry in twinlab's own logs); `None` (the robot's
/// inputs) for the commanded model.
pub fn replay_inputs(exp: &BallbotExperiment) -> Option<ReplayInputs> {
    (exp.scenario.model == ModelKind::Drives).then_some(ReplayInputs {
        signals: &VOLTAGE_INPUTS,
        telemetry: true,
    })
}
