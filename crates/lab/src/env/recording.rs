//! [`EnvRecorder`]: an environment's episodes as a Rerun recording — the plant's robot in
//! 3D, its state, the action and the reward over time, one episode after the other.

use super::spec::{Env, StepOutcome};
use crate::drawing::visual_shapes;
use twinlab_record::{standard_blueprint, RecordError, Recorder, VisualStyle};

/// Records what an environment does, step by step.
pub struct EnvRecorder {
    rec: Recorder,
    root: String,
    states: Vec<String>,
    inputs: Vec<String>,
    /// Simulated time at the start of the current episode: episodes follow each other on
    /// the recording's time line.
    episode_start: f64,
    last_time: f64,
    episode: u64,
}

impl EnvRecorder {
    /// A recording of `env` written to `path` (its directory is created), starting with
    /// the current observation.
    pub fn create(env: &dyn Env, path: &std::path::Path) -> Result<Self, RecordError> {
        let spec = env.spec();
        let rec = Recorder::create(&format!("twinlab_{}_env", spec.robot), path)?;
        let root = format!("world/{}", spec.plant);
        rec.z_up("world")?;
        if let Some(urdf) = env.urdf() {
            rec.log_robot_shapes(&root, &visual_shapes(&urdf), VisualStyle::Solid)?;
        }
        rec.send_blueprint(standard_blueprint(
            &[
                ("state", "state"),
                ("action", "action"),
                ("reward", "reward"),
            ],
            None,
        ))?;
        let mut out = Self {
            rec,
            root,
            states: spec
                .states
                .iter()
                .map(|s| format!("state/{}", s.name))
                .collect(),
            inputs: spec
                .inputs
                .iter()
                .map(|s| format!("action/{}", s.name))
                .collect(),
            episode_start: 0.0,
            last_time: 0.0,
            episode: 0,
        };
        out.log_state(env)?;
        Ok(out)
    }

    fn log_state(&mut self, env: &dyn Env) -> Result<(), RecordError> {
        let t = self.episode_start + env.time();
        self.last_time = t;
        self.rec.set_time(t);
        self.rec.log_link_poses(&self.root, &env.link_poses())?;
        for (path, v) in self.states.iter().zip(env.observation()) {
            self.rec.scalar(path, *v)?;
        }
        self.rec.scalar("episode", self.episode as f64)
    }

    /// Logs a step: the action held, the reward and the state reached.
    pub fn step(
        &mut self,
        env: &dyn Env,
        action: &[f64],
        out: &StepOutcome,
    ) -> Result<(), RecordError> {
        for (path, a) in self.inputs.iter().zip(action) {
            self.rec.scalar(path, *a)?;
        }
        self.log_state(env)?;
        self.rec.scalar("reward", out.reward)
    }

    /// Logs the start of a new episode, after the environment's reset.
    pub fn reset(&mut self, env: &dyn Env) -> Result<(), RecordError> {
        self.episode += 1;
        self.episode_start = self.last_time;
        self.log_state(env)
    }

    /// Writes everything to the file.
    pub fn finish(self) -> Result<std::path::PathBuf, RecordError> {
        self.rec.finish()
    }
}
