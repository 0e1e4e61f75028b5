//! The cart-pole for MuJoCo: what `twinlab export mjcf cartpole` adds to the URDF, and the
//! stage a second engine runs.

use super::experiment::CartPoleExperiment;
use super::{CART_JOINT, POLE_JOINT};
use twinlab_lab::engine::{EngineStage, JointSpaceStage};
use twinlab_lab::prelude::{Export, RobotResult};
use twinlab_sim::mjcf::{MjcfActuator, MjcfOptions};
use twinlab_sim::UrdfModel;

impl Export for CartPoleExperiment {
    fn physics_urdf(&self) -> &UrdfModel {
        &self.physics_urdf
    }
    /// What the MJCF export adds to the URDF: the rail welded to the world, the force
    /// on the cart's slider within the force limit, the scenario's substep and gravity.
    fn mjcf_options(&self) -> RobotResult<MjcfOptions> {
        Ok(MjcfOptions {
            gravity: [0.0, 0.0, -self.scenario.gravity],
            actuators: vec![MjcfActuator::JointMotor {
                joint: CART_JOINT.into(),
                limit: self.scenario.force_limit,
            }],
            ..Default::default()
        })
    }
    /// The joints' positions and velocities; the force straight to the export's motor.
    fn engine_stage(&self) -> RobotResult<Box<dyn EngineStage>> {
        Ok(Box::new(JointSpaceStage::new(&[CART_JOINT, POLE_JOINT], 1)))
    }
}
