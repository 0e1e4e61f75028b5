//! One cart-pole experiment, prepared: the URDF loaded, the model's parameters read from
//! it, the LQR designed; its plants, controllers and twin.

use super::controller::CascadedPid;
use super::plants::{model_link_poses, physics_cartpole, PhysicsCartPole};
use super::scenario::{CartPoleScenario, ControllerKind};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3};
use std::sync::Arc;
use twinlab_control::{Controller, LqrDesign, StateFeedback};
use twinlab_lab::twin::{Member, ModelPlant, Role, Saturation, Twin, TwinError, TwinTimings};
use twinlab_lab::{RobotError, Signal, Timing};
use twinlab_models::cartpole::{CartPole, CartPoleParams};
use twinlab_models::{LinearModel, Linearization};
use twinlab_sim::{UrdfModel, WorldOptions};

/// The state everywhere: `[p, θ, ṗ, θ̇]`.
pub const STATES: [Signal; 4] = [
    Signal::new("cart_position", "m"),
    Signal::new("pole_angle", "rad"),
    Signal::new("cart_velocity", "m/s"),
    Signal::new("pole_rate", "rad/s"),
];

/// Names of the state components, in order.
pub const STATE_NAMES: [&str; 4] = ["cart_position", "pole_angle", "cart_velocity", "pole_rate"];

/// The role of the analytic nonlinear model.
pub const MODEL: Role = Role::Model("model");

/// A cart-pole experiment, designed and ready to run.
pub struct CartPoleExperiment {
    /// The scenario.
    pub scenario: CartPoleScenario,
    /// The URDF both plants come from.
    pub urdf: Arc<UrdfModel>,
    /// The physics plant's body: the URDF's, scaled by `scenario.physics`.
    pub physics_urdf: Arc<UrdfModel>,
    /// Parameters the analytic model read from it.
    pub params: CartPoleParams,
    /// The nonlinear analytic model.
    pub model: CartPole,
    /// Its upright linearisation, as a model.
    pub linear: LinearModel,
    /// The LQR design (always computed; used when the controller is LQR).
    pub lqr: LqrDesign,
}

impl CartPoleExperiment {
    /// An LQR with the scenario's weights and period on any `(A, B)` (e.g. another
    /// source's linearisation).
    pub fn design_on(&self, lin: &Linearization) -> Result<LqrDesign, RobotError> {
        design(&self.scenario, lin)
    }

    /// The experiment's timing: the scenario's five timing keys.
    pub fn timing(&self) -> Timing {
        twinlab_lab::scenario_timing!(self.scenario)
    }

    /// The initial state of the scenario.
    pub fn initial_state(&self) -> DVector<f64> {
        let i = &self.scenario.initial;
        DVector::from_vec(vec![i.x, i.theta, i.x_dot, i.theta_dot])
    }

    /// A fresh instance of the scenario's controller.
    pub fn controller(&self) -> Box<dyn Controller> {
        let c = self.bare_controller();
        if self.scenario.excitation.amplitude > 0.0 {
            Box::new(super::excitation::Excited::new(
                c,
                &self.scenario.excitation,
            ))
        } else {
            c
        }
    }

    fn bare_controller(&self) -> Box<dyn Controller> {
        match self.scenario.controller {
            ControllerKind::Lqr => Box::new(StateFeedback::regulator(self.lqr.k.clone(), "LQR")),
            ControllerKind::None => Box::new(twinlab_control::ConstantInput(DVector::zeros(1))),
            ControllerKind::Pid => {
                let (outer, inner) = self.scenario.pid.gains(self.scenario.force_limit);
                Box::new(CascadedPid::new(outer, inner, self.scenario.control_period))
            }
        }
    }

    /// The physics options of the scenario.
    pub fn world_options(&self) -> WorldOptions {
        WorldOptions {
            dt: self.scenario.dt,
            substeps: self.scenario.substeps,
            gravity: [0.0, 0.0, -self.scenario.gravity],
            fixed_root: true,
            ..Default::default()
        }
    }

    /// The Rapier plant in the scenario's initial state.
    pub fn physics_plant(&self) -> Result<PhysicsCartPole, RobotError> {
        self.physics_plant_at(&self.initial_state())
    }

    /// The Rapier plant in state `x0`, with the scenario's joint friction.
    pub fn physics_plant_at(&self, x0: &DVector<f64>) -> Result<PhysicsCartPole, RobotError> {
        let p = &self.scenario.physics;
        Ok(
            physics_cartpole(self.physics_urdf.clone(), self.world_options(), x0)?
                .with_damping(&[p.cart_damping, p.pole_damping]),
        )
    }

    fn model_member<M: twinlab_models::Dynamics + Send + 'static>(
        &self,
        role: Role,
        model: M,
    ) -> Member {
        let urdf = self.urdf.clone();
        let root = Isometry3::from_parts(
            Translation3::new(0.0, self.scenario.ghost_offset, 0.0),
            Default::default(),
        );
        let plant = ModelPlant::new(
            model,
            self.initial_state(),
            self.scenario.dt,
            Box::new(move |x| model_link_poses(&urdf, root, x)),
        );
        Member::new(role, Box::new(plant), self.controller())
    }

    /// One member of the twin: the physics, the nonlinear model or the linear model (the
    /// cart-pole has no reference solution: it is refused).
    pub fn member(&self, role: Role) -> Result<Member, RobotError> {
        Ok(match role {
            Role::Physics => Member::new(role, Box::new(self.physics_plant()?), self.controller()),
            Role::Model(_) => self.model_member(role, self.model),
            Role::Linear => self.model_member(role, self.linear.clone()),
            Role::Reference(name) => {
                return Err(RobotError::Config(format!(
                    "the cart-pole has no reference solution `{name}`"
                )))
            }
        })
    }

    /// A twin of the given members, in order.
    pub fn twin_of(&self, roles: &[Role]) -> Result<Twin, RobotError> {
        let members = roles
            .iter()
            .map(|r| self.member(*r))
            .collect::<Result<_, _>>()?;
        // Far beyond anything a cart on a 10 m rail does: only a blow-up gets there.
        Ok(Twin::new(members, &STATE_NAMES, 1e4))
    }

    /// Runs a twin for the scenario's duration without recording.
    pub fn run_twin(&self, twin: &mut Twin) -> Result<TwinTimings, TwinError> {
        let saturation = Saturation(DVector::from_element(1, self.scenario.force_limit));
        twin.run(&self.timing(), &saturation, |_| Ok(()))
    }
}

/// The scenario's LQR on `(A, B)`: its weights, discrete at its control period (DARE on
/// the ZOH model) or continuous (CARE).
pub fn design(sc: &CartPoleScenario, lin: &Linearization) -> Result<LqrDesign, RobotError> {
    let q = DMatrix::from_diagonal(&DVector::from_row_slice(&sc.lqr.q));
    let r = DMatrix::from_element(1, 1, sc.lqr.r);
    Ok(if sc.lqr.discrete {
        LqrDesign::discrete(&lin.a, &lin.b, &q, &r, sc.control_period)?
    } else {
        LqrDesign::continuous(&lin.a, &lin.b, &q, &r)?
    })
}
