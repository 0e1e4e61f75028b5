//! What an environment is and does: its spec, one step's outcome, its errors, the [`Env`]
//! trait, and the action levels a robot offers.

use super::rules::{EpisodeRules, ResetRange};
use crate::outputs::LabError;
use crate::signal::Signal;
use crate::twin::LinkPoses;

/// The name of the action level that is the plant's own input.
pub const PLANT_INPUT: &str = "plant";

/// An action level an environment offers beyond the plant's own input: the same plant
/// driven through some of the robot's own inner loops.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ActionLevel {
    /// Its name (`rates`).
    pub name: &'static str,
    /// Its inputs, in order, with units.
    pub inputs: &'static [Signal],
    /// One line on what the inner loops do.
    pub describe: &'static str,
}

/// The plant an action level is asked to wrap: the experiment's plant of role `role`.
pub struct LevelPlant {
    /// Its role in the twin.
    pub role: crate::twin::Role,
    /// The plant.
    pub plant: Box<dyn crate::twin::Plant>,
}

/// A plant wrapped in an action level's inner loops, with that level's limits and reward
/// weights on its inputs.
pub struct InnerLoop {
    /// The wrapped plant, taking the level's inputs.
    pub plant: Box<dyn crate::twin::Plant>,
    /// Symmetric limits of the level's inputs.
    pub limits: Vec<f64>,
    /// Input weights of the reward.
    pub r: Vec<f64>,
    /// The input that holds the task's state.
    pub u_ref: Vec<f64>,
}

/// What an environment is: its robot and plant, signals, action limits and clock.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EnvSpec {
    /// The robot's name.
    pub robot: &'static str,
    /// The plant stepped (`physics`, a model's name, `linear`).
    pub plant: String,
    /// Every plant the robot offers, in the order of its twin.
    pub plants: Vec<String>,
    /// The action level (`plant`: the plant's own input).
    pub action: String,
    /// Every action level the robot offers, `plant` first.
    pub actions: Vec<String>,
    /// The observation: the controller's state vector, with units.
    pub states: Vec<Signal>,
    /// The action: the plant's input vector (or the action level's), with units.
    pub inputs: Vec<Signal>,
    /// Symmetric action limits, `|a_i| ≤ limit_i` (infinite where the robot saturates
    /// inside its own actuators).
    pub action_limits: Vec<f64>,
    /// Simulated time one step covers (s): the robot's control period.
    pub control_period: f64,
    /// Steps until truncation (the scenario's duration over the control period).
    pub max_steps: usize,
    /// What a random reset draws.
    pub reset_ranges: Vec<ResetRange>,
    /// The reward's weights and the termination bounds.
    pub rules: EpisodeRules,
}

/// What one step produced besides the new observation.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOutcome {
    /// The reward of the step: minus the stage cost of the new state and the action.
    pub reward: f64,
    /// The episode ended for a reason of the task (tipped, left its bounds, diverged).
    pub terminated: bool,
    /// The episode reached the scenario's duration.
    pub truncated: bool,
    /// Why it was terminated, if it was.
    pub reason: Option<String>,
}

/// Why an environment refused a call.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The action has the wrong length, a non-finite entry or an entry beyond its limit.
    #[error("{robot}: action: {message}")]
    Action {
        /// The robot.
        robot: &'static str,
        /// What was wrong, naming the entry and its limit.
        message: String,
    },
    /// A step after the episode ended, before a reset.
    #[error("{robot}: the episode has ended ({reason}); call reset() first")]
    Ended {
        /// The robot.
        robot: &'static str,
        /// Why it ended.
        reason: String,
    },
    /// Building the plant failed (a scenario key out of range, an unknown plant).
    #[error(transparent)]
    Lab(#[from] LabError),
}

/// One plant stepped one control period per action.
pub trait Env: Send {
    /// What the environment is.
    fn spec(&self) -> &EnvSpec;
    /// Starts an episode. `seed` reseeds the environment's generator (none: it goes on
    /// from where it was); with `random` the [`ResetRange`] keys are drawn from it,
    /// otherwise the episode starts from the scenario's own initial state.
    fn reset(&mut self, seed: Option<u64>, random: bool) -> Result<(), EnvError>;
    /// The current observation (the controller's state vector).
    fn observation(&self) -> &[f64];
    /// Simulated time of the episode (s).
    fn time(&self) -> f64;
    /// Steps since the reset.
    fn steps(&self) -> usize;
    /// Holds `action` for one control period. A plant that diverges or faults ends the
    /// episode (`terminated`, with the reason), keeping the last finite observation.
    fn step(&mut self, action: &[f64]) -> Result<StepOutcome, EnvError>;
    /// World poses of the plant's links (for drawing).
    fn link_poses(&self) -> LinkPoses;
    /// The robot's URDF, for drawing (none: a recording has the signals only).
    fn urdf(&self) -> Option<std::sync::Arc<twinlab_sim::UrdfModel>>;
}

/// Checks an action against a spec: its length, finiteness and limits.
pub fn check_action(spec: &EnvSpec, action: &[f64]) -> Result<(), EnvError> {
    let refuse = |message: String| EnvError::Action {
        robot: spec.robot,
        message,
    };
    if action.len() != spec.inputs.len() {
        return Err(refuse(format!(
            "expected {} values ({}), got {}",
            spec.inputs.len(),
            spec.inputs
                .iter()
                .map(|s| s.name)
                .collect::<Vec<_>>()
                .join(", "),
            action.len()
        )));
    }
    for ((a, limit), signal) in action.iter().zip(&spec.action_limits).zip(&spec.inputs) {
        if !a.is_finite() {
            return Err(refuse(format!(
                "{} = {a} is not a finite number",
                signal.name
            )));
        }
        if a.abs() > *limit {
            return Err(refuse(format!(
                "{} = {a} {} is outside [-{limit}, {limit}]",
                signal.name, signal.unit
            )));
        }
    }
    Ok(())
}
