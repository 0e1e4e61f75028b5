//! [`RobotEnv`]: the one [`Env`] implementation, over any [`Robot`].

use super::rules::EpisodeRules;
use super::spec::{check_action, Env, EnvError, EnvSpec, LevelPlant, StepOutcome, PLANT_INPUT};
use crate::outputs::{lab_err, typed, LabError};
use crate::robot::Robot;
use crate::scenario::set_value;
use crate::twin::{LinkPoses, Plant, Role};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The generator a fresh environment starts with, before any seeded reset.
const DEFAULT_SEED: u64 = 0;

/// One plant of a [`Robot`] as an environment.
pub struct RobotEnv<R: Robot> {
    robot: std::marker::PhantomData<fn() -> R>,
    scenario: toml::Value,
    spec: EnvSpec,
    state_names: Vec<String>,
    /// The observation's names, for termination reasons (kept to spare a per-step vector).
    signal_names: Vec<&'static str>,
    rng: ChaCha8Rng,
    plant: Box<dyn Plant>,
    divergence_bound: f64,
    physics_steps_per_control: usize,
    observation: Vec<f64>,
    steps: usize,
    ended: Option<String>,
    urdf: Option<std::sync::Arc<twinlab_sim::UrdfModel>>,
}

/// A plant built from a scenario, with what the environment needs to run it.
struct Built {
    plant: Box<dyn Plant>,
    urdf: Option<std::sync::Arc<twinlab_sim::UrdfModel>>,
    state_names: Vec<String>,
    divergence_bound: f64,
    spec: EnvSpec,
    physics_steps_per_control: usize,
}

impl<R: Robot> RobotEnv<R> {
    /// The environment of robot `R`'s plant labelled `plant` (`physics`, a model's name,
    /// `linear`) at action level `action` under `scenario`, reset to the scenario's initial
    /// state.
    pub fn new(scenario: &toml::Value, plant: &str, action: &str) -> Result<Self, LabError> {
        let built = build::<R>(scenario, plant, action, None)?;
        Ok(Self {
            robot: std::marker::PhantomData,
            scenario: scenario.clone(),
            observation: built.plant.state().iter().copied().collect(),
            signal_names: built.spec.states.iter().map(|s| s.name).collect(),
            spec: built.spec,
            state_names: built.state_names,
            rng: ChaCha8Rng::seed_from_u64(DEFAULT_SEED),
            plant: built.plant,
            divergence_bound: built.divergence_bound,
            physics_steps_per_control: built.physics_steps_per_control,
            steps: 0,
            ended: None,
            urdf: built.urdf,
        })
    }

    /// The scenario with every [`super::ResetRange`] key drawn from the generator.
    fn drawn_scenario(&mut self) -> Result<toml::Value, LabError> {
        let mut v = self.scenario.clone();
        for range in &self.spec.reset_ranges {
            let x = if range.high > range.low {
                self.rng.random_range(range.low..=range.high)
            } else {
                range.low
            };
            v = set_value(&v, range.key, toml::Value::Float(x))
                .map_err(|e| lab_err(R::NAME)(&e))?;
        }
        Ok(v)
    }

    /// Where the plant is out of bounds or broken, the reason; `None` while it is sound.
    fn divergence(&self, x: &DVector<f64>) -> Option<String> {
        if let Some(fault) = self.plant.fault() {
            return Some(fault);
        }
        x.iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite() || v.abs() > self.divergence_bound)
            .map(|(i, v)| {
                let name = self.state_names.get(i).map(String::as_str).unwrap_or("x");
                format!("diverged: {name} = {v}")
            })
    }
}

/// "`what` `name`: this robot has `a`, `b`": a choice the robot does not offer.
fn not_offered(robot: &'static str, what: &str, name: &str, offered: &[String]) -> LabError {
    let offered: Vec<String> = offered.iter().map(|o| format!("`{o}`")).collect();
    LabError {
        robot,
        message: format!("{what} `{name}`: this robot has {}", offered.join(", ")),
    }
}

/// Whether a member of this role can be an environment's plant (a reference solution
/// ignores its input, so it cannot).
fn is_env_plant(role: Role) -> bool {
    !matches!(role, Role::Reference(_))
}

/// The rules of a robot without its own: `Q = I`, `R = 0` about the origin and no bounds
/// beyond divergence.
fn default_rules<R: Robot>() -> EpisodeRules {
    let (n, m) = (R::STATES.len(), R::INPUTS.len());
    EpisodeRules {
        q: vec![1.0; n],
        r: vec![0.0; m],
        x_ref: vec![0.0; n],
        u_ref: vec![0.0; m],
        bounds: Vec::new(),
    }
}

/// Builds the plant; `known_plants` is the robot's plant list when already known (a
/// reset), which spares building the whole twin for the physics alone.
fn build<R: Robot>(
    scenario: &toml::Value,
    plant: &str,
    action: &str,
    known_plants: Option<&[String]>,
) -> Result<Built, LabError> {
    let err = lab_err(R::NAME);
    let exp = R::build(typed(R::NAME, scenario)?).map_err(|e| err(&e))?;
    let twin = exp
        .twin(plant != Role::Physics.label())
        .map_err(|e| err(&e))?;
    let plants: Vec<String> = match known_plants {
        Some(known) => known.to_vec(),
        None if plant == Role::Physics.label() => {
            let all = exp.twin(true).map_err(|e| err(&e))?;
            all.members
                .iter()
                .filter(|m| is_env_plant(m.role))
                .map(|m| m.label.clone())
                .collect()
        }
        None => twin
            .members
            .iter()
            .filter(|m| is_env_plant(m.role))
            .map(|m| m.label.clone())
            .collect(),
    };
    let divergence_bound = twin.divergence_bound;
    let state_names = twin.state_names.clone();
    let member = twin
        .members
        .into_iter()
        .find(|m| m.label == plant && is_env_plant(m.role))
        .ok_or_else(|| not_offered(R::NAME, "plant", plant, &plants))?;
    let timing = exp.timing();
    let groups = exp.capabilities();
    let environment = groups.environment;
    let levels = environment.map_or(&[][..], |e| e.action_levels());
    let actions: Vec<String> = std::iter::once(PLANT_INPUT)
        .chain(levels.iter().map(|l| l.name))
        .map(String::from)
        .collect();
    let mut rules = environment
        .and_then(|e| e.episode_rules())
        .unwrap_or_else(default_rules::<R>);
    let (plant_box, inputs, action_limits) = if action == PLANT_INPUT {
        let limits = environment.and_then(|e| e.action_limits());
        let limits = limits.unwrap_or_else(|| exp.input_limits());
        (member.plant, R::INPUTS.to_vec(), limits)
    } else {
        let unknown = || not_offered(R::NAME, "action", action, &actions);
        let level = levels
            .iter()
            .find(|l| l.name == action)
            .ok_or_else(unknown)?;
        let inner = environment
            .ok_or_else(unknown)?
            .inner_loop(
                action,
                LevelPlant {
                    role: member.role,
                    plant: member.plant,
                },
            )
            .map_err(|e| err(&e))?
            .ok_or_else(unknown)?;
        rules.r = inner.r;
        rules.u_ref = inner.u_ref;
        (inner.plant, level.inputs.to_vec(), inner.limits)
    };
    let spec = EnvSpec {
        robot: R::NAME,
        plant: plant.to_string(),
        plants,
        action: action.to_string(),
        actions,
        states: R::STATES.to_vec(),
        inputs,
        action_limits,
        control_period: timing.control_dt(),
        max_steps: ((timing.duration / timing.control_period).round() as usize).max(1),
        reset_ranges: environment.map_or(&[][..], |e| e.reset_ranges()).to_vec(),
        rules,
    };
    Ok(Built {
        urdf: groups.drawing.and_then(|d| d.urdf()).cloned(),
        plant: plant_box,
        state_names,
        divergence_bound,
        spec,
        physics_steps_per_control: timing.physics_steps_per_control(),
    })
}

impl<R: Robot> Env for RobotEnv<R> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>, random: bool) -> Result<(), EnvError> {
        if let Some(seed) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(seed);
        }
        let scenario = if random {
            self.drawn_scenario()?
        } else {
            self.scenario.clone()
        };
        let built = build::<R>(
            &scenario,
            &self.spec.plant,
            &self.spec.action,
            Some(&self.spec.plants),
        )?;
        self.plant = built.plant;
        self.spec.rules = built.spec.rules;
        self.spec.action_limits = built.spec.action_limits;
        self.observation = self.plant.state().iter().copied().collect();
        self.steps = 0;
        self.ended = None;
        Ok(())
    }

    fn observation(&self) -> &[f64] {
        &self.observation
    }

    fn time(&self) -> f64 {
        self.steps as f64 * self.spec.control_period
    }

    fn steps(&self) -> usize {
        self.steps
    }

    fn step(&mut self, action: &[f64]) -> Result<StepOutcome, EnvError> {
        if let Some(reason) = &self.ended {
            return Err(EnvError::Ended {
                robot: self.spec.robot,
                reason: reason.clone(),
            });
        }
        check_action(&self.spec, action)?;
        self.plant.set_input(&DVector::from_column_slice(action));
        for _ in 0..self.physics_steps_per_control {
            self.plant.step();
        }
        self.steps += 1;
        let x = self.plant.state();
        let mut reason = self.divergence(&x);
        if reason.is_none() {
            self.observation.clear();
            self.observation.extend(x.iter());
            reason = self
                .spec
                .rules
                .violated(&self.observation, &self.signal_names);
        }
        let reward = self.spec.rules.reward(&self.observation, action);
        let terminated = reason.is_some();
        let truncated = !terminated && self.steps >= self.spec.max_steps;
        if terminated || truncated {
            self.ended = Some(reason.clone().unwrap_or_else(|| "time limit".into()));
        }
        Ok(StepOutcome {
            reward,
            terminated,
            truncated,
            reason,
        })
    }

    fn link_poses(&self) -> LinkPoses {
        self.plant.link_poses()
    }

    fn urdf(&self) -> Option<std::sync::Arc<twinlab_sim::UrdfModel>> {
        self.urdf.clone()
    }
}
