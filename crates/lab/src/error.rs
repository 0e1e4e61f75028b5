//! The one error type of a robot experiment, shared by every robot module.

use crate::scenario::ScenarioError;
use crate::twin::TwinError;
use twinlab_control::RiccatiError;
use twinlab_models::ModelError;
use twinlab_record::RecordError;
use twinlab_sim::SimError;

/// Everything that can stop a robot experiment.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// Bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Bad URDF or engine setup.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Bad model parameters.
    #[error("model: {0}")]
    Model(#[from] ModelError),
    /// An LQR design failed.
    #[error("LQR design: {0}")]
    Riccati(#[from] RiccatiError),
    /// A bad sidecar or configuration file.
    #[error("{0}")]
    Config(String),
    /// The run diverged.
    #[error(transparent)]
    Twin(#[from] TwinError),
    /// The recording failed.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A summary could not be written as JSON.
    #[error("summary JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// What a robot's fallible methods return.
pub type RobotResult<T> = Result<T, RobotError>;
