//! The particle twin (the course notes §5.1): a mass on a frictionless prismatic joint in Rapier
//! against the double integrator and its closed forms, under a constant force (5.3–5.4)
//! or the PD move from 0 to 1 (5.5).

pub mod lab;
pub mod robustness;
mod validation;

use crate::joint_plant::JointSpacePlant;
use crate::metrics::max_abs_difference;
use crate::recording::{PlotSpec, TwinRecording};
use crate::robot::Robot as _;
use crate::scenario::{check, check_finite, ScenarioError};
use crate::twin::{ModelPlant, Trajectory, Twin, TwinTimings};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use twinlab_control::{ConstantInput, Controller, StateFeedback};
use twinlab_models::particle::Particle;
use twinlab_record::Recorder;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::mjcf::MjcfOptions;
use twinlab_sim::{UrdfModel, WorldOptions};

/// The prismatic joint.
pub const SLIDER: &str = "slider";
/// The moving link.
pub const MASS_LINK: &str = "particle";

/// Constant force or PD move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleMode {
    /// `u = force` (eq. 5.3–5.4).
    ConstantForce,
    /// `u = −kP (p − target) − kD v` (eq. 5.5).
    Pd,
    /// No controller: zero force (the free particle keeps its initial velocity).
    None,
}

/// How the physics plant's body differs from the URDF's, which the controller and the
/// model keep (1: as the URDF says).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticlePhysics {
    /// The particle's mass, as a factor on the URDF's.
    pub mass_scale: f64,
}

impl Default for ParticlePhysics {
    fn default() -> Self {
        Self { mass_scale: 1.0 }
    }
}

/// Everything that defines a particle run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticleScenario {
    /// The robot description (default: built-in `assets/particle.urdf`).
    pub urdf: PathBuf,
    /// Simulated duration (s).
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// Controller period (s), a whole multiple of `dt`.
    pub control_period: f64,
    /// Which input law.
    pub mode: ParticleMode,
    /// The constant force (N) in `constant_force` mode.
    pub force: f64,
    /// PD proportional gain kP (N/m).
    pub kp: f64,
    /// PD derivative gain kD (N·s/m).
    pub kd: f64,
    /// PD target position (m).
    pub target: f64,
    /// Initial position (m).
    pub p0: f64,
    /// Initial velocity (m/s).
    pub v0: f64,
    /// Force limit (N).
    pub force_limit: f64,
    /// Recorded sample period (s).
    pub record_period: f64,
    /// y offset of the model's ghost (m).
    pub ghost_offset: f64,
    /// The physics plant's body relative to the URDF's.
    pub physics: ParticlePhysics,
}

impl Default for ParticleScenario {
    fn default() -> Self {
        Self {
            urdf: twinlab_sim::assets::builtin("particle.urdf"),
            duration: 5.0,
            dt: 1e-3,
            substeps: 4,
            control_period: 1e-3,
            mode: ParticleMode::Pd,
            force: 1.0,
            kp: 10.0,
            kd: 5.0,
            target: 1.0,
            p0: 0.0,
            v0: 0.0,
            force_limit: 1000.0,
            record_period: 0.01,
            ghost_offset: 0.4,
            physics: ParticlePhysics::default(),
        }
    }
}

impl ParticleScenario {
    /// Range checks of every key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let fin = |v: f64| v.is_finite();
        crate::robot::scenario_timing!(self).check()?;
        let m = self.physics.mass_scale;
        check(
            fin(m) && (0.01..=100.0).contains(&m),
            "physics.mass_scale",
            m,
            "a factor from 0.01 to 100",
        )?;
        for (k, v) in [
            ("force", self.force),
            ("target", self.target),
            ("p0", self.p0),
            ("v0", self.v0),
        ] {
            check(
                fin(v) && v.abs() <= 15.0,
                k,
                v,
                "a finite number with |value| <= 15 (inside the 20 m joint limits)",
            )?;
        }
        check(
            fin(self.kp) && self.kp >= 0.0,
            "kp",
            self.kp,
            "a finite number >= 0",
        )?;
        check(
            fin(self.kd) && self.kd >= 0.0,
            "kd",
            self.kd,
            "a finite number >= 0",
        )?;
        check(
            fin(self.force_limit) && self.force_limit > 0.0,
            "force_limit",
            self.force_limit,
            "a finite number > 0",
        )?;
        check_finite("ghost_offset", self.ghost_offset)
    }
}

/// Everything that can stop a particle experiment.
pub type ParticleError = crate::error::RobotError;

/// The particle's plots.
pub const PLOTS: [PlotSpec; 3] = [
    PlotSpec::state("position (m)", "plots/position", 0),
    PlotSpec::state("velocity (m/s)", "plots/velocity", 1),
    PlotSpec::input("force (N)", "plots/force", 0),
];

/// A particle experiment.
pub struct ParticleExperiment {
    /// The scenario.
    pub scenario: ParticleScenario,
    /// The URDF.
    pub urdf: Arc<UrdfModel>,
    /// The physics plant's body: the URDF's, its mass scaled by `scenario.physics`.
    pub physics_urdf: Arc<UrdfModel>,
    /// The model (mass read from the URDF).
    pub model: Particle,
}

/// What a particle run produced.
pub struct ParticleRun {
    /// Rapier plant.
    pub physics: Trajectory,
    /// RK4 model under the same discrete controller.
    pub model: Trajectory,
    /// The closed form (continuous controller) at the same times: `[p, v]`.
    pub closed_form: Vec<[f64; 2]>,
    /// Largest |p_physics − p_closed_form| (m).
    pub max_position_error: f64,
    /// Largest |p_physics − p_model| (m).
    pub max_model_error: f64,
    /// Where the wall time went.
    pub timings: TwinTimings,
}

impl crate::robot::RobotRun for ParticleRun {
    fn plants(&self) -> crate::robot::PlantRuns<'_> {
        crate::robot::PlantRuns::physics_and_model(&self.physics, &self.model, self.timings)
    }
    /// The closed form's position and velocity.
    fn extra_series(&self) -> Vec<crate::lab::Column> {
        let column = |name: &str, i: usize| crate::lab::Column {
            name: format!("closed_form.{name}"),
            values: self.closed_form.iter().map(|c| c[i]).collect(),
        };
        vec![column("position", 0), column("velocity", 1)]
    }
}

impl ParticleExperiment {
    /// The physics plant (the slider measured and driven) at state `x0`.
    pub fn physics_plant(&self, x0: &DVector<f64>) -> Result<JointSpacePlant, ParticleError> {
        let options = WorldOptions {
            dt: self.scenario.dt,
            substeps: self.scenario.substeps,
            ..Default::default()
        };
        Ok(JointSpacePlant::new(
            self.physics_urdf.clone(),
            options,
            &[SLIDER],
            &[SLIDER],
            x0,
        )?)
    }

    /// Validates, loads the URDF and reads the mass from it.
    pub fn new(scenario: ParticleScenario) -> Result<Self, ParticleError> {
        scenario.validate()?;
        let urdf = Arc::new(UrdfModel::load(&scenario.urdf)?);
        urdf.joint_of_type(
            SLIDER,
            &[twinlab_sim::urdf_rs::JointType::Prismatic],
            "the particle needs it",
        )?;
        let mass = urdf
            .link(MASS_LINK, "the particle needs it")?
            .inertial
            .mass
            .value;
        let model = Particle::new(mass)?;
        let physics_urdf = match scenario.physics.mass_scale {
            1.0 => urdf.clone(),
            s => Arc::new(urdf.with_link_scaled(MASS_LINK, s, 1.0)?),
        };
        Ok(Self {
            scenario,
            urdf,
            physics_urdf,
            model,
        })
    }

    fn controller(&self) -> Box<dyn Controller> {
        let s = &self.scenario;
        match s.mode {
            ParticleMode::ConstantForce => {
                Box::new(ConstantInput(DVector::from_element(1, s.force)))
            }
            ParticleMode::None => Box::new(ConstantInput(DVector::zeros(1))),
            ParticleMode::Pd => Box::new(StateFeedback {
                k: DMatrix::from_row_slice(1, 2, &[s.kp, s.kd]),
                x_ref: DVector::from_vec(vec![s.target, 0.0]),
                u_ref: DVector::zeros(1),
                label: "PD".into(),
            }),
        }
    }

    fn x0(&self) -> DVector<f64> {
        DVector::from_vec(vec![self.scenario.p0, self.scenario.v0])
    }

    /// What the MJCF export adds to the URDF: the force on the slider within the force
    /// limit, the scenario's substep.
    pub fn mjcf_options(&self) -> twinlab_sim::mjcf::MjcfOptions {
        let s = &self.scenario;
        twinlab_sim::mjcf::MjcfOptions {
            timestep: s.dt / s.substeps as f64,
            actuators: vec![twinlab_sim::mjcf::MjcfActuator::JointMotor {
                joint: SLIDER.into(),
                limit: s.force_limit,
            }],
            ..Default::default()
        }
    }

    /// The slider's travel from its origin to the rail's end (m): the smaller magnitude of
    /// the URDF joint's limits, infinite without limits.
    pub fn rail_limit(&self) -> f64 {
        self.urdf.travel(SLIDER)
    }

    /// The closed form at time `t`.
    pub fn closed_form(&self, t: f64) -> [f64; 2] {
        let s = &self.scenario;
        match s.mode {
            ParticleMode::ConstantForce => self.model.constant_force(
                s.p0,
                s.v0,
                s.force.clamp(-s.force_limit, s.force_limit),
                t,
            ),
            ParticleMode::Pd => self.model.pd_response(s.kp, s.kd, s.target, s.p0, s.v0, t),
            ParticleMode::None => self.model.constant_force(s.p0, s.v0, 0.0, t),
        }
    }
}

/// What a random reset of a particle environment draws: start within ±1 m, ±1 m/s.
pub const RESET_RANGES: [crate::env::ResetRange; 2] = [
    crate::env::ResetRange::new("p0", -1.0, 1.0, "m"),
    crate::env::ResetRange::new("v0", -1.0, 1.0, "m/s"),
];

impl crate::robot::Experiment for ParticleExperiment {
    type Scenario = ParticleScenario;
    type Run = ParticleRun;

    fn build(scenario: ParticleScenario) -> Result<Self, ParticleError> {
        Self::new(scenario)
    }
    /// An environment's rules: hold the slider at `target` (weights 1 on position, 0.1 on
    /// velocity, 0.01 on force); the episode ends at the rail's end.
    fn episode_rules(&self) -> Option<crate::env::EpisodeRules> {
        Some(crate::env::EpisodeRules {
            q: vec![1.0, 0.1],
            r: vec![0.01],
            x_ref: vec![self.scenario.target, 0.0],
            u_ref: vec![0.0],
            bounds: vec![crate::env::Bound {
                state: 0,
                limit: self.rail_limit() - self.scenario.target.abs(),
                reason: "the slider reached the rail's end",
            }],
        })
    }
    /// The physics and, with `models`, the RK4 model.
    fn twin(&self, models: bool) -> Result<Twin, ParticleError> {
        let s = &self.scenario;
        let physics = self.physics_plant(&self.x0())?;
        let urdf = self.urdf.clone();
        let root = Isometry3::from_parts(
            Translation3::new(0.0, s.ghost_offset, 0.0),
            Default::default(),
        );
        let model = ModelPlant::new(
            self.model,
            self.x0(),
            s.dt,
            Box::new(move |x| forward_kinematics(&urdf, root, |n| (n == SLIDER).then_some(x[0]))),
        );
        let model = || Ok(Box::new(model) as Box<dyn crate::twin::Plant>);
        let controller = || Ok(self.controller());
        let names = ["position", "velocity"];
        Twin::physics_and_model(Box::new(physics), model, controller, models, &names, 1e4)
    }
    /// Runs, recording if asked; the closed form is logged as a third series.
    fn run(&self, recorder: Option<&Recorder>) -> Result<ParticleRun, ParticleError> {
        let mut twin = self.twin(true)?;
        let layout = TwinRecording {
            plots: &PLOTS,
            urdf: &self.urdf,
            labels: vec!["physics".into(), "model".into(), "closed_form".into()],
            extra_views: &[],
            follow: None,
        };
        let timing = lab::Particle.timing(self);
        let limits = lab::Particle.input_limits(self);
        let timings = layout.run(&mut twin, timing, limits, recorder, |tick, rec| {
            let Some(rec) = rec else {
                return Ok(());
            };
            let [p, v] = self.closed_form(tick.time);
            rec.scalar("plots/position/closed_form", p)?;
            rec.scalar("plots/velocity/closed_form", v)
        })?;
        let [physics, model] = twin.into_trajectories();
        let closed_form: Vec<[f64; 2]> = physics.t.iter().map(|&t| self.closed_form(t)).collect();
        let cf_p: Vec<f64> = closed_form.iter().map(|c| c[0]).collect();
        Ok(ParticleRun {
            max_position_error: max_abs_difference(&physics.component(0), &cf_p),
            max_model_error: max_abs_difference(&physics.component(0), &model.component(0)),
            physics,
            model,
            closed_form,
            timings,
        })
    }
    fn drawing(&self) -> Option<Arc<UrdfModel>> {
        Some(self.urdf.clone())
    }
    fn mjcf_export(&self) -> Result<Option<(&UrdfModel, MjcfOptions)>, ParticleError> {
        Ok(Some((&self.physics_urdf, self.mjcf_options())))
    }
}
