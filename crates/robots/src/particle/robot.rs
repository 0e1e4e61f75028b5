//! The particle as a [`Robot`].

use super::experiment::{ParticleExperiment, CLOSED_FORM, MASS_LINK, SLIDER, STATES};
use super::plants::ClosedFormPlant;
use super::scenario::{ParticleScenario, RESET_RANGES};
use super::validation::{metrics, report, summary};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3};
use std::sync::Arc;
use twinlab_lab::linearize::physics_jacobians;
use twinlab_lab::outputs::rows;
use twinlab_lab::prelude::*;
use twinlab_lab::twin::{Member, ModelPlant};
use twinlab_models::linearize::finite_difference_jacobians;
use twinlab_models::particle::Particle;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::UrdfModel;

/// The slider's mass and its viscous friction, which only the physics has.
const FIT_KEYS: [FitKey; 2] = [
    FitKey::scale(
        "physics.mass_scale",
        0.05,
        20.0,
        &["position", "velocity"],
        false,
    ),
    FitKey {
        key: "physics.damping",
        lower: 0.0,
        upper: 100.0,
        unit: "N·s/m",
        explains: &["velocity"],
        in_models: false,
    },
];

impl Robot for ParticleExperiment {
    type Scenario = ParticleScenario;
    const NAME: &'static str = "particle";
    const DESCRIPTION: &'static str = "particle (course notes «Dynamical systems in robotics», §5.1): a mass on a frictionless Rapier prismatic joint vs the double integrator's closed forms";
    const STATES: &'static [Signal] = &STATES;
    const INPUTS: &'static [Signal] = &[Signal::new("force", "N")];
    /// Validates, loads the URDF and reads the mass from it.
    fn build(scenario: ParticleScenario) -> RobotResult<Self> {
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
    fn timing(&self) -> Timing {
        twinlab_lab::scenario_timing!(self.scenario)
    }
    fn input_limits(&self) -> Vec<f64> {
        vec![self.scenario.force_limit]
    }
    /// The physics and, with `models`, the RK4 model and the closed form.
    fn twin(&self, models: bool) -> RobotResult<Twin> {
        let s = &self.scenario;
        let physics = self.physics_plant(&self.x0())?;
        let mut members = vec![Member::new(
            twinlab_lab::twin::Role::Physics,
            Box::new(physics),
            self.controller(),
        )];
        if models {
            let urdf = self.urdf.clone();
            let root = Isometry3::from_parts(
                Translation3::new(0.0, s.ghost_offset, 0.0),
                Default::default(),
            );
            let model = ModelPlant::new(
                self.model,
                self.x0(),
                s.dt,
                Box::new(move |x| {
                    forward_kinematics(&urdf, root, |n| (n == SLIDER).then_some(x[0]))
                }),
            );
            let closed = ClosedFormPlant::new(Box::new(self.closed_form_fn()), s.dt);
            let model: BoxedPlant = Box::new(model);
            members.push(Member::new(
                super::experiment::MODEL,
                model,
                self.controller(),
            ));
            members.push(Member::new(
                CLOSED_FORM,
                Box::new(closed),
                self.controller(),
            ));
        }
        Ok(Twin::new(members, &["position", "velocity"], 1e4))
    }
    fn summary(&self, run: &Run) -> RobotResult<Summary> {
        summary(self, run)
    }
    fn metrics(&self, run: &Run) -> Vec<(String, f64)> {
        metrics(self, run)
    }
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default()
            .provenance(&self.urdf)
            .drawing(&self.urdf)
            .studies(self)
            .environment(self)
            .fitting(self)
            .export(self)
    }
}

impl Studies for ParticleExperiment {
    fn linearization_sources(&self) -> &'static [LinearizationSource] {
        &LinearizationSource::ALL
    }
    fn linearize(&self, source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        let s = &self.scenario;
        let x0 = DVector::from_vec(vec![s.target, 0.0]);
        let u0 = DVector::zeros(1);
        let lin = match source {
            // The model is linear: its Jacobian is exact by construction, and the
            // document's equation (5.2) is the same model.
            LinearizationSource::Analytic | LinearizationSource::Seed => {
                finite_difference_jacobians(&self.model, &x0, &u0, 1e-6)?
            }
            LinearizationSource::Physics => {
                physics_jacobians(&self.physics_plant(&x0)?, &x0, &u0, 1e-2, 1.0)
            }
        };
        let k = DMatrix::from_row_slice(1, 2, &[s.kp, s.kd]);
        let poles = (&lin.a - &lin.b * &k)
            .complex_eigenvalues()
            .iter()
            .map(|c| [c.re, c.im])
            .collect();
        let mut out = linearization::<Self>(source, &lin, None);
        out.k = Some(rows(&k));
        out.k_is = Some("the scenario's PD gains [kp, kd] (u = −K x, continuous)".into());
        out.closed_loop_poles = Some(poles);
        out.closed_loop_poles_are = Some("eigenvalues of A − BK".into());
        Ok(Some(out))
    }
    fn validate(&self, _seed: Option<u64>) -> RobotResult<Option<ReportSection>> {
        report().map(Some)
    }
}

impl Environment for ParticleExperiment {
    fn reset_ranges(&self) -> &'static [ResetRange] {
        &RESET_RANGES
    }
    /// An environment's rules: hold the slider at `target` (weights 1 on position, 0.1 on
    /// velocity, 0.01 on force); the episode ends at the rail's end.
    fn episode_rules(&self) -> Option<EpisodeRules> {
        Some(EpisodeRules {
            q: vec![1.0, 0.1],
            r: vec![0.01],
            x_ref: vec![self.scenario.target, 0.0],
            u_ref: vec![0.0],
            bounds: vec![Bound {
                state: 0,
                limit: self.rail_limit() - self.scenario.target.abs(),
                reason: "the slider reached the rail's end",
            }],
        })
    }
}

impl Fitting for ParticleExperiment {
    fn fit_keys(&self) -> &'static [FitKey] {
        &FIT_KEYS
    }
    /// The Rapier slider from a logged state.
    fn replay_plant(&self, at: ReplayAt<'_>) -> RobotResult<Option<BoxedPlant>> {
        Ok(match at.role {
            twinlab_lab::twin::Role::Physics => Some(Box::new(self.physics_plant(at.x)?)),
            _ => None,
        })
    }
}
