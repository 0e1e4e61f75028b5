//! One particle experiment, prepared: the URDF loaded and its mass read; the plants, the
//! input law and the closed forms.

use super::scenario::{ParticleMode, ParticleScenario};
use nalgebra::DVector;
use std::sync::Arc;
use twinlab_lab::joint_plant::JointSpacePlant;
use twinlab_lab::metrics::max_abs_difference;
use twinlab_lab::twin::Role;
use twinlab_lab::{RobotError, Run, Signal, Trajectory};
use twinlab_models::particle::Particle;
use twinlab_sim::{UrdfModel, WorldOptions};

/// The prismatic joint.
pub const SLIDER: &str = "slider";
/// The moving link.
pub const MASS_LINK: &str = "particle";

/// The role of the RK4 model.
pub const MODEL: Role = Role::Model("model");
/// The role of the closed form: the exact solution the others are compared with.
pub const CLOSED_FORM: Role = Role::Reference("closed_form");

/// The state: the slider's position and velocity.
pub const STATES: [Signal; 2] = [Signal::new("position", "m"), Signal::new("velocity", "m/s")];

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

impl ParticleExperiment {
    /// The physics plant (the slider measured and driven) at state `x0`.
    pub fn physics_plant(&self, x0: &DVector<f64>) -> Result<JointSpacePlant, RobotError> {
        let options = WorldOptions {
            dt: self.scenario.dt,
            substeps: self.scenario.substeps,
            ..Default::default()
        };
        Ok(
            JointSpacePlant::new(self.physics_urdf.clone(), options, &[SLIDER], &[SLIDER], x0)?
                .with_damping(&[self.scenario.physics.damping]),
        )
    }

    /// The scenario's initial state `[p0, v0]`.
    pub fn x0(&self) -> DVector<f64> {
        DVector::from_vec(vec![self.scenario.p0, self.scenario.v0])
    }

    /// The slider's travel from its origin to the rail's end (m): the smaller magnitude of
    /// the URDF joint's limits, infinite without limits.
    pub fn rail_limit(&self) -> f64 {
        self.urdf.travel(SLIDER)
    }

    /// The closed form at time `t`.
    pub fn closed_form(&self, t: f64) -> [f64; 2] {
        closed_form(&self.model, &self.scenario, t)
    }

    /// The closed form as a function of time that owns what it needs (for a plant).
    pub fn closed_form_fn(&self) -> impl Fn(f64) -> [f64; 2] + Send + 'static {
        let (model, s) = (self.model, self.scenario.clone());
        move |t| closed_form(&model, &s, t)
    }
}

/// The closed form of `model` under scenario `s` at time `t`: eq. 5.3–5.4 for a constant
/// force (within the force limit), the PD step response for eq. 5.5.
fn closed_form(model: &Particle, s: &ParticleScenario, t: f64) -> [f64; 2] {
    match s.mode {
        ParticleMode::ConstantForce => {
            model.constant_force(s.p0, s.v0, s.force.clamp(-s.force_limit, s.force_limit), t)
        }
        ParticleMode::Pd => model.pd_response(s.kp, s.kd, s.target, s.p0, s.v0, t),
        ParticleMode::None => model.constant_force(s.p0, s.v0, 0.0, t),
    }
}

/// The largest position errors of the physics in a run: against the closed form and
/// against the RK4 model (m).
pub fn position_errors(run: &Run) -> (f64, f64) {
    let physics = run.physics().component(0);
    let against = |t: &Trajectory| max_abs_difference(&physics, &t.component(0));
    (against(run.trajectory(CLOSED_FORM)), against(run.model()))
}
