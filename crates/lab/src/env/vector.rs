//! [`VectorEnv`]: many environments stepped in parallel, with Gymnasium's next-step
//! autoreset.

use super::spec::{check_action, Env, EnvError, EnvSpec};
use rayon::prelude::*;

struct Slot<'a> {
    env: Box<dyn Env + 'a>,
    /// The episode ended at the last step: the next step resets instead.
    needs_reset: bool,
}

impl Slot<'_> {
    /// Steps with `action`, or resets if the last step ended the episode.
    fn step(&mut self, action: &[f64], random: bool) -> Result<SlotStep, EnvError> {
        if self.needs_reset {
            self.needs_reset = false;
            self.env.reset(None, random)?;
            return Ok(SlotStep {
                reward: 0.0,
                terminated: false,
                truncated: false,
                reason: None,
            });
        }
        let out = self.env.step(action)?;
        self.needs_reset = out.terminated || out.truncated;
        Ok(SlotStep {
            reward: out.reward,
            terminated: out.terminated,
            truncated: out.truncated,
            reason: out.reason,
        })
    }

    /// Resets with `seed`.
    fn reset(&mut self, seed: Option<u64>, random: bool) -> Result<(), EnvError> {
        self.needs_reset = false;
        self.env.reset(seed, random)
    }
}

/// What one slot reports from a step.
struct SlotStep {
    reward: f64,
    terminated: bool,
    truncated: bool,
    reason: Option<String>,
}

/// `n` environments of the same robot and plant, stepped in parallel on rayon's pool.
///
/// Observations, rewards and flags are kept in flat buffers (row `i` is environment `i`),
/// so a caller reads all of them without a copy per environment. An environment whose
/// episode ended is reset by the next [`VectorEnv::step`], which then reports its first
/// observation with reward 0 and both flags false (Gymnasium's `NEXT_STEP` autoreset).
pub struct VectorEnv<'a> {
    slots: Vec<Slot<'a>>,
    random: bool,
    /// A pool of its own (`with_threads`), or rayon's global one.
    pool: Option<rayon::ThreadPool>,
    /// Step in the calling thread (one environment, or one thread asked for): no hand-off
    /// to a pool's thread, whose wake-up costs tens of µs.
    sequential: bool,
    /// Observations, `n × state dimension`, row-major.
    pub observations: Vec<f64>,
    /// The last step's rewards.
    pub rewards: Vec<f64>,
    /// The last step's `terminated` flags.
    pub terminated: Vec<bool>,
    /// The last step's `truncated` flags.
    pub truncated: Vec<bool>,
    /// Why each environment was terminated at the last step, if it was.
    pub reasons: Vec<Option<String>>,
}

impl<'a> VectorEnv<'a> {
    /// Environments that must share their spec's dimensions; `random` chooses random resets
    /// (from each environment's own generator) over the scenario's initial state.
    pub fn new(envs: Vec<Box<dyn Env + 'a>>, random: bool) -> Result<Self, EnvError> {
        let first = envs.first().ok_or_else(|| EnvError::Action {
            robot: "vector",
            message: "a vector environment needs at least one environment".into(),
        })?;
        let (robot, d, m) = (
            first.spec().robot,
            first.spec().states.len(),
            first.spec().inputs.len(),
        );
        if let Some(other) = envs
            .iter()
            .find(|e| e.spec().states.len() != d || e.spec().inputs.len() != m)
        {
            return Err(EnvError::Action {
                robot,
                message: format!(
                    "environments differ in shape: {}×{} and {}×{}",
                    d,
                    m,
                    other.spec().states.len(),
                    other.spec().inputs.len()
                ),
            });
        }
        let n = envs.len();
        let mut out = Self {
            slots: envs
                .into_iter()
                .map(|env| Slot {
                    env,
                    needs_reset: false,
                })
                .collect(),
            random,
            pool: None,
            sequential: n == 1,
            observations: vec![0.0; n * d],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            reasons: vec![None; n],
        };
        out.gather_observations();
        Ok(out)
    }

    /// The same, stepped on a pool of `threads` threads of its own instead of rayon's
    /// global pool (one per core): for measuring how stepping scales with threads.
    pub fn with_threads(mut self, threads: usize) -> Result<Self, EnvError> {
        if threads == 1 {
            self.sequential = true;
            return Ok(self);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| EnvError::Action {
                robot: self.spec().robot,
                message: format!("threads = {threads}: {e}"),
            })?;
        self.pool = Some(pool);
        Ok(self)
    }

    /// Runs `f` on the vector's pool.
    fn on_pool<T: Send>(&mut self, f: impl FnOnce(&mut Self) -> T + Send) -> T {
        match self.pool.take() {
            Some(pool) => {
                let out = pool.install(|| f(self));
                self.pool = Some(pool);
                out
            }
            None => f(self),
        }
    }

    /// How many environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are none (never: [`VectorEnv::new`] refuses that).
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The first environment's spec (all share its shape).
    pub fn spec(&self) -> &EnvSpec {
        self.slots[0].env.spec()
    }

    /// Environment `i`.
    pub fn env(&self, i: usize) -> Option<&dyn Env> {
        self.slots.get(i).map(|s| &*s.env as &dyn Env)
    }

    fn gather_observations(&mut self) {
        let d = self.spec().states.len();
        for (row, slot) in self.observations.chunks_mut(d).zip(&self.slots) {
            row.copy_from_slice(slot.env.observation());
        }
    }

    /// Resets every environment, environment `i` with seed `seed + i` when a seed is given.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), EnvError> {
        self.on_pool(|v| v.reset_all(seed))
    }

    fn reset_all(&mut self, seed: Option<u64>) -> Result<(), EnvError> {
        let random = self.random;
        let seed_of = |i: usize| seed.map(|s| s.wrapping_add(i as u64));
        if self.sequential {
            for (i, slot) in self.slots.iter_mut().enumerate() {
                slot.reset(seed_of(i), random)?;
            }
        } else {
            self.slots
                .par_iter_mut()
                .enumerate()
                .map(|(i, slot)| slot.reset(seed_of(i), random))
                .collect::<Result<Vec<()>, EnvError>>()?;
        }
        self.rewards.fill(0.0);
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.reasons.fill(None);
        self.gather_observations();
        Ok(())
    }

    /// Steps every environment with its row of `actions` (`n × input dimension`,
    /// row-major). Every action is checked before any environment moves, so a refused
    /// call leaves them all as they were.
    pub fn step(&mut self, actions: &[f64]) -> Result<(), EnvError> {
        let m = self.spec().inputs.len();
        if actions.len() != self.len() * m {
            return Err(EnvError::Action {
                robot: self.spec().robot,
                message: format!(
                    "expected {} × {} = {} values, got {}",
                    self.len(),
                    m,
                    self.len() * m,
                    actions.len()
                ),
            });
        }
        for (i, (slot, a)) in self.slots.iter().zip(actions.chunks(m)).enumerate() {
            check_action(slot.env.spec(), a).map_err(|e| match e {
                EnvError::Action { robot, message } => EnvError::Action {
                    robot,
                    message: format!("environment {i}: {message}"),
                },
                other => other,
            })?;
        }
        self.on_pool(|v| v.step_all(actions))
    }

    fn step_all(&mut self, actions: &[f64]) -> Result<(), EnvError> {
        let m = self.spec().inputs.len();
        let random = self.random;
        let steps = if self.sequential {
            self.slots
                .iter_mut()
                .zip(actions.chunks(m))
                .map(|(slot, a)| slot.step(a, random))
                .collect::<Result<Vec<SlotStep>, EnvError>>()?
        } else {
            self.slots
                .par_iter_mut()
                .zip(actions.par_chunks(m))
                .map(|(slot, a)| slot.step(a, random))
                .collect::<Result<Vec<SlotStep>, EnvError>>()?
        };
        for (i, s) in steps.into_iter().enumerate() {
            self.rewards[i] = s.reward;
            self.terminated[i] = s.terminated;
            self.truncated[i] = s.truncated;
            self.reasons[i] = s.reason;
        }
        self.gather_observations();
        Ok(())
    }
}
