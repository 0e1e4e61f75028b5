//! The particle for MuJoCo: what `twinlab export mjcf particle` adds to the URDF, and the
//! stage a second engine runs.

use super::experiment::{ParticleExperiment, SLIDER};
use twinlab_lab::engine::{EngineStage, JointSpaceStage};
use twinlab_lab::prelude::{Export, RobotResult};
use twinlab_sim::mjcf::{MjcfActuator, MjcfOptions};
use twinlab_sim::UrdfModel;

impl Export for ParticleExperiment {
    fn physics_urdf(&self) -> &UrdfModel {
        &self.physics_urdf
    }
    /// What the MJCF export adds to the URDF: the force on the slider within the force
    /// limit, the scenario's substep.
    fn mjcf_options(&self) -> RobotResult<MjcfOptions> {
        let s = &self.scenario;
        Ok(MjcfOptions {
            actuators: vec![MjcfActuator::JointMotor {
                joint: SLIDER.into(),
                limit: s.force_limit,
            }],
            ..Default::default()
        })
    }
    /// The joints' positions and velocities; the force straight to the export's motor.
    fn engine_stage(&self) -> RobotResult<Box<dyn EngineStage>> {
        Ok(Box::new(JointSpaceStage::new(&[SLIDER], 1)))
    }
}
