//! The vehicle on a second engine: the physics plant's servos without Rapier. Every physics
//! step the steering servo (a PD per front wheel towards its Ackermann angle) and the rear
//! drive (proportional on the rear wheels' rim speed) turn the held speed and steering
//! commands into the export's four motor torques (rear left, rear right, steer left, steer
//! right); the state is the chassis position and its heading, continued across ±π.

use super::experiment::VehicleExperiment;
use super::plants::{
    ackermann, drive_torque, steering_torque, unwrap_heading, VehicleGeometry, CHASSIS,
    REAR_WHEELS, STEER,
};
use nalgebra::DVector;
use twinlab_lab::engine::{EngineCommand, EngineReadings, EngineStage};

/// The vehicle's stage (module docs).
pub struct VehicleStage {
    geometry: VehicleGeometry,
    drive_limit: f64,
    command: [f64; 2],
    heading: Option<f64>,
}

impl VehicleStage {
    /// The stage of the experiment's physics plant, at rest.
    pub fn new(exp: &VehicleExperiment) -> Self {
        Self {
            geometry: exp.geometry,
            drive_limit: exp.scenario.drive_torque_limit,
            command: [0.0; 2],
            heading: None,
        }
    }

    /// The heading of `readings`, continued from the last one read.
    fn heading(&mut self, readings: &EngineReadings) -> f64 {
        let yaw = readings
            .links
            .first()
            .map_or(f64::NAN, |c| c.pose.rotation.euler_angles().2);
        let h = match self.heading {
            Some(h) => unwrap_heading(h, yaw),
            None => yaw,
        };
        self.heading = Some(h);
        h
    }
}

impl EngineStage for VehicleStage {
    fn links(&self) -> Vec<String> {
        vec![CHASSIS.into()]
    }
    /// Steering joints (left, right), then rear wheels (left, right).
    fn joints(&self) -> Vec<String> {
        STEER
            .iter()
            .chain(&REAR_WHEELS)
            .map(|j| j.to_string())
            .collect()
    }
    fn state(&mut self, readings: &EngineReadings) -> DVector<f64> {
        let heading = self.heading(readings);
        let p = readings.links.first().map_or([f64::NAN; 2], |c| {
            [c.pose.translation.x, c.pose.translation.y]
        });
        DVector::from_vec(vec![p[0], p[1], heading])
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        self.command = [u[0], u[1]];
    }
    fn step(&mut self, _t: f64, readings: &EngineReadings) -> EngineCommand {
        self.heading(readings);
        let j = &readings.joints;
        let (left, right) = ackermann(&self.geometry, self.command[1]);
        let steer = [
            steering_torque(left, j[0][0], j[0][1]),
            steering_torque(right, j[1][0], j[1][1]),
        ];
        let torque = drive_torque(
            &self.geometry,
            self.command[0],
            [j[2][1], j[3][1]],
            self.drive_limit,
        );
        EngineCommand {
            controls: vec![0.5 * torque, 0.5 * torque, steer[0], steer[1]],
            wrenches: Vec::new(),
        }
    }
}
