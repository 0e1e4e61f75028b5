//! The quadrotor on a second engine: the physics plant's stage without Rapier.
//!
//! The engine integrates the body (the export's base link with the rotors welded on). Every
//! physics step the stage runs the rotors' drive (latency, first-order motors, battery) on
//! the held thrust commands, as the physics plant does, and gives:
//! - the four produced thrusts as the controls of the export's rotor actuators (thrust along
//!   the rotor axis, yaw torque `± g f` with the export's constant gear `g`);
//! - a wrench at the whole body's centre of mass: rotor drag and its torques (eqs. 8, 10,
//!   12, 13) and the part of the rotors' yaw torque `κ(f) f` (eqs. 1, 5) that the constant
//!   gear leaves out, `± (κ(f) f − g f)`.

use super::experiment::QuadrotorExperiment;
use super::params::{composite_body, DragSection};
use super::plants::{measured_state, powertrain, rotor_drag, BASE, SPIN};
use super::powertrain::Powertrain;
use nalgebra::{DVector, Vector3};
use twinlab_control::rpg::rotor::RotorModel;
use twinlab_lab::engine::{
    EngineCommand, EngineReadings, EngineStage, LinkReading, Wrench, WrenchPoint,
};
use twinlab_lab::RobotError;

/// The quadrotor's stage (module docs).
pub struct QuadrotorStage {
    power: Powertrain,
    rotor: RotorModel,
    drag: DragSection,
    mass: f64,
    com_body: Vector3<f64>,
    yaw_gear: f64,
    thrust_scale: f64,
}

impl QuadrotorStage {
    /// The stage of the experiment's physics plant, at its start.
    pub fn new(exp: &QuadrotorExperiment) -> Result<Self, RobotError> {
        let s = &exp.scenario;
        let (mass, com_body, _) = composite_body(&exp.physics_urdf, BASE)?;
        let hover = mass * s.gravity / 4.0;
        let config = exp.physics_config();
        Ok(Self {
            power: powertrain(&config, s.dt, hover, s.latency),
            rotor: config.rotor_model(),
            drag: config.drag.clone(),
            thrust_scale: s.physics.thrust_scale,
            mass,
            com_body,
            yaw_gear: exp.yaw_gear(),
        })
    }

    fn base<'a>(&self, readings: &'a EngineReadings) -> Option<&'a LinkReading> {
        readings.links.first()
    }
}

impl EngineStage for QuadrotorStage {
    fn links(&self) -> Vec<String> {
        vec![BASE.into()]
    }
    fn state(&mut self, readings: &EngineReadings) -> DVector<f64> {
        match self.base(readings) {
            Some(b) => measured_state(
                &b.pose,
                &self.com_body,
                &b.centre_of_mass,
                &b.linear_velocity,
                &b.angular_velocity,
                self.power.voltage(),
            ),
            None => DVector::from_element(14, f64::NAN),
        }
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        self.power.send([u[0], u[1], u[2], u[3]]);
    }
    fn step(&mut self, _t: f64, readings: &EngineReadings) -> EngineCommand {
        let produced = self.power.step().map(|f| f * self.thrust_scale);
        let Some(b) = self.base(readings) else {
            return EngineCommand::default();
        };
        let x = self.state(readings);
        let v = Vector3::new(x[3], x[4], x[5]);
        let (force, mut torque) = rotor_drag(
            &self.drag,
            self.mass,
            &b.pose.rotation,
            &v,
            &b.angular_velocity,
        );
        let zb = b.pose.rotation * Vector3::z();
        for (f, spin) in produced.iter().zip(SPIN) {
            torque += spin * (self.rotor.kappa(*f) - self.yaw_gear) * *f * zb;
        }
        EngineCommand {
            controls: produced.to_vec(),
            wrenches: vec![Wrench {
                link: BASE.into(),
                point: WrenchPoint::SubtreeCentreOfMass,
                force: force.into(),
                torque: torque.into(),
            }],
        }
    }
    fn fault(&self) -> Option<String> {
        self.power.fault()
    }
}
