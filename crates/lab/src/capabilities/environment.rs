//! [`Environment`]: what an environment offers beyond the plant's own input.

use crate::env::{ActionLevel, EpisodeRules, InnerLoop, LevelPlant, ResetRange};
use crate::error::RobotResult;

/// A robot's environments: random resets, action levels, limits, reward and termination.
pub trait Environment: Sync {
    /// The scenario keys a seeded random reset draws, each uniformly in its range (none: a
    /// random reset starts where the scenario does).
    fn reset_ranges(&self) -> &'static [ResetRange] {
        &[]
    }
    /// Action levels beyond the plant's own input, each driving the plant through some of
    /// the robot's inner loops ([`Environment::inner_loop`]).
    fn action_levels(&self) -> &'static [ActionLevel] {
        &[]
    }
    /// The bounds of the plant-level action space, `|u_i| ≤ limit_i` (none: the input
    /// limits). A robot whose inputs the twin does not saturate (infinite limits) gives
    /// finite physical ones here, as Gymnasium's checkers and most learning libraries need;
    /// actions beyond are refused, and the twin's runs are unaffected.
    fn action_limits(&self) -> Option<Vec<f64>> {
        None
    }
    /// `of`'s plant (this experiment's plant of its role) driven through the inner loops
    /// of action level `level`, one of [`Environment::action_levels`]; `None` where the
    /// robot has no such level.
    fn inner_loop(&self, _level: &str, _of: LevelPlant) -> RobotResult<Option<InnerLoop>> {
        Ok(None)
    }
    /// The reward and termination rules (none: `Q = I`, `R = 0` about the origin, and no
    /// bounds beyond divergence).
    fn episode_rules(&self) -> Option<EpisodeRules> {
        None
    }
}
