//! The vehicle for MuJoCo: the URDF's seven links on a free chassis, the four tyre spheres
//! on a floor with the scenario's friction, the rear wheels' drive torques and the steering
//! torques as motors (the plant's steering servo is a PD on those torques), limited by the
//! URDF's `effort`.

use super::experiment::VehicleExperiment;
use super::plants::{REAR_WHEELS, STEER};
use twinlab_lab::prelude::{Export, RobotResult};
use twinlab_sim::mjcf::{MjcfActuator, MjcfFloor, MjcfOptions};
use twinlab_sim::UrdfModel;

impl Export for VehicleExperiment {
    fn physics_urdf(&self) -> &UrdfModel {
        &self.urdf
    }
    /// The MuJoCo export's options (module docs).
    fn mjcf_options(&self) -> RobotResult<MjcfOptions> {
        let s = &self.scenario;
        let motor = |joint: &str, limit: f64| MjcfActuator::JointMotor {
            joint: joint.into(),
            limit,
        };
        let drive = REAR_WHEELS.map(|j| motor(j, s.drive_torque_limit));
        let mut steer = Vec::new();
        for j in STEER {
            let effort = self.urdf.joint(j, "the steering export")?.limit.effort;
            steer.push(motor(j, effort));
        }
        Ok(MjcfOptions {
            floating_root: true,
            friction: [s.friction, 0.005, 0.0001],
            actuators: drive.into_iter().chain(steer).collect(),
            // The plant's start: wheels resting on the ground with 0.1 mm of clearance.
            root_position: [0.0, 0.0, self.geometry.wheel_radius + 1e-4],
            floor: Some(MjcfFloor::default()),
            ..Default::default()
        })
    }
    /// The steering servo and the rear drive ([`super::engine`]).
    fn engine_stage(&self) -> RobotResult<Box<dyn twinlab_lab::engine::EngineStage>> {
        Ok(Box::new(super::engine::VehicleStage::new(self)))
    }
}
