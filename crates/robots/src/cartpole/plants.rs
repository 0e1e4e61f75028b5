//! The cart-pole as a Rapier plant, and link poses of the analytic model for drawing.

use super::params::{CART_JOINT, POLE_JOINT};
use crate::twin::Plant;
use nalgebra::{DVector, Isometry3};
use std::sync::Arc;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::{JointDof, MultibodyWorld, SimError, UrdfModel, WorldOptions};

/// The Rapier multibody cart-pole.
pub struct PhysicsCartPole {
    /// The world (public for inspection and cloning).
    pub world: MultibodyWorld,
    cart: JointDof,
    pole: JointDof,
}

impl PhysicsCartPole {
    /// Loads the world and puts it in state `x0 = [p, θ, ṗ, θ̇]`.
    pub fn new(
        urdf: Arc<UrdfModel>,
        options: WorldOptions,
        x0: &DVector<f64>,
    ) -> Result<Self, SimError> {
        let world = MultibodyWorld::new(urdf, options)?;
        let cart = world.joint(CART_JOINT)?;
        let pole = world.joint(POLE_JOINT)?;
        let mut plant = Self { world, cart, pole };
        plant.set_state(x0);
        Ok(plant)
    }

    /// Sets the joint state.
    pub fn set_state(&mut self, x: &DVector<f64>) {
        self.world.set_joint_state(&self.cart, x[0], x[2]);
        self.world.set_joint_state(&self.pole, x[1], x[3]);
    }

    /// Generalised accelerations `[p̈, θ̈]` of the last substep.
    pub fn accelerations(&self) -> [f64; 2] {
        [
            self.world.acceleration(&self.cart),
            self.world.acceleration(&self.pole),
        ]
    }
}

impl Plant for PhysicsCartPole {
    fn state(&self) -> DVector<f64> {
        DVector::from_vec(vec![
            self.world.position(&self.cart),
            self.world.position(&self.pole),
            self.world.velocity(&self.cart),
            self.world.velocity(&self.pole),
        ])
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        let cart = self.cart.clone();
        self.world.set_effort(&cart, u[0]);
    }
    fn step(&mut self) {
        self.world.step();
    }
    fn time(&self) -> f64 {
        self.world.time()
    }
    fn link_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        self.world.link_poses()
    }
}

/// Link poses of the cart-pole in state `x`, by the URDF's kinematics, with the rail at
/// `root`: draws the analytic model's robot.
pub fn model_link_poses(
    urdf: &UrdfModel,
    root: Isometry3<f64>,
    x: &DVector<f64>,
) -> Vec<(String, Isometry3<f64>)> {
    forward_kinematics(urdf, root, |name| match name {
        CART_JOINT => Some(x[0]),
        POLE_JOINT => Some(x[1]),
        _ => None,
    })
}
