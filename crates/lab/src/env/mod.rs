//! Environments: one plant of any robot (the physics, an analytic model or the linear
//! model), stepped one control period per action, with a reward and termination rules. The
//! shape is Gymnasium's (`reset`, `step` → observation, reward, terminated, truncated), so
//! the Python package wraps it as it is; [`VectorEnv`] steps many in parallel.
//!
//! `twinlab_robots::registry` has a worked example on the built-in cart-pole.

mod recording;
mod robot_env;
mod rules;
mod spec;
mod vector;

pub use recording::EnvRecorder;
pub use robot_env::RobotEnv;
pub use rules::{Bound, EpisodeRules, ResetRange};
pub use spec::{
    check_action, ActionLevel, Env, EnvError, EnvSpec, InnerLoop, LevelPlant, StepOutcome,
    PLANT_INPUT,
};
/// Why a recording failed.
pub use twinlab_record::RecordError as RecordingError;
pub use vector::VectorEnv;
