//! The cart-pole as a Rapier plant, and link poses of the analytic model for drawing.

use super::params::{CART_JOINT, POLE_JOINT};
use nalgebra::{DVector, Isometry3};
use std::sync::Arc;
use twinlab_lab::joint_plant::JointSpacePlant;
use twinlab_lab::twin::LinkPoses;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::{SimError, UrdfModel, WorldOptions};

/// The Rapier multibody cart-pole: joint state `[p, θ, ṗ, θ̇]`, input the cart force.
pub type PhysicsCartPole = JointSpacePlant;

/// Loads the cart-pole world and puts it in state `x0 = [p, θ, ṗ, θ̇]`.
pub fn physics_cartpole(
    urdf: Arc<UrdfModel>,
    options: WorldOptions,
    x0: &DVector<f64>,
) -> Result<PhysicsCartPole, SimError> {
    JointSpacePlant::new(urdf, options, &[CART_JOINT, POLE_JOINT], &[CART_JOINT], x0)
}

/// Link poses of the cart-pole in state `x`, by the URDF's kinematics, with the rail at
/// `root`: draws the analytic model's robot.
pub fn model_link_poses(urdf: &UrdfModel, root: Isometry3<f64>, x: &DVector<f64>) -> LinkPoses {
    forward_kinematics(urdf, root, |name| match name {
        CART_JOINT => Some(x[0]),
        POLE_JOINT => Some(x[1]),
        _ => None,
    })
}
