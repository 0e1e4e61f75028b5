//! [`Fitting`]: what `identify` can fit of a robot, and how it replays a log.

use crate::error::RobotResult;
use crate::fit_key::{FitKey, ReplayStart};
use crate::identify::formats::LogFit;
use crate::identify::log::{Log, ReplayInputs};
use crate::twin::{BoxedPlant, Role};
use nalgebra::DVector;

/// Where a replay starts: the plant's role, its state, and the inputs held before it.
#[derive(Clone, Copy, Debug)]
pub struct ReplayAt<'a> {
    /// The plant replayed (physics or a model).
    pub role: Role,
    /// Its start state, in the robot's state order.
    pub x: &'a DVector<f64>,
    /// The inputs held before the start, oldest first, one per control period (motors with
    /// lag or latency need them; empty at a log's start).
    pub history: &'a [DVector<f64>],
}

/// A robot's fits: its fittable keys and its replay of a log, and the fits it offers on
/// logs of other formats (a flight controller's).
pub trait Fitting: Sync {
    /// The scenario keys `identify` can fit, each with its bounds.
    fn fit_keys(&self) -> &'static [FitKey];
    /// The plant of role `at.role` (physics or a model) started from state `at.x`, its
    /// actuators primed with the inputs `at.history` ([`ReplayAt`]): what `identify`
    /// replays a log's segments on. `None` where the robot has no such replay.
    fn replay_plant(&self, at: ReplayAt<'_>) -> RobotResult<Option<BoxedPlant>>;
    /// The inputs the `role` plant's replay is driven by, where they are not the robot's
    /// inputs (`None`): `identify` reads these columns from the log instead.
    fn replay_inputs(&self, _role: Role) -> Option<ReplayInputs> {
        None
    }
    /// Which of the robot's states the `role` plant's replay predicts (`None`: all):
    /// `identify` compares only those with the log. A simplified model that leaves a state
    /// out, or derives it from the others, says so here.
    fn replayed_states(&self, _role: Role) -> Option<Vec<bool>> {
        None
    }
    /// Where `identify` may start a replay of the `role` plant: from any logged state (the
    /// default, multiple shooting) or only from rest at the log's start.
    fn replay_start(&self, _role: Role) -> ReplayStart {
        ReplayStart::AnyLoggedState
    }
    /// How much input history (s) a replay needs before its start (motors with lag or
    /// latency): `identify` starts no segment earlier in the log.
    fn replay_warm_up(&self) -> f64 {
        0.0
    }
    /// First guesses, by equation error, for those of `keys` that enter the logged signals
    /// linearly (a linear least-squares fit on the log's samples `fitted`, no replay):
    /// `(key, value)` for each it can guess. `identify` starts the fit from them instead of
    /// the scenario's values and reports them.
    fn first_guess(
        &self,
        _log: &Log,
        _fitted: std::ops::Range<usize>,
        _keys: &[&str],
    ) -> Vec<(String, f64)> {
        Vec::new()
    }
    /// The fits the robot offers on logs that are not a replay of its own signals, one per
    /// log format it reads that way (a PX4 flight log for the quadrotor's rotor model).
    fn log_fits(&self) -> Vec<Box<dyn LogFit + '_>> {
        Vec::new()
    }
}
