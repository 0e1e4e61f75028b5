//! The vehicle's scenario: the commands, the friction, timing and the physics' body scale.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use twinlab_lab::scenario::{check, ScenarioError};

/// What drives the vehicle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleController {
    /// The command profile: the speed ramp and the constant steering angle.
    #[default]
    Command,
    /// No controller: zero speed and steering commands.
    None,
}

/// Everything that defines a vehicle run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleScenario {
    /// What drives it: `command` or `none` (zero commands).
    pub controller: VehicleController,
    /// The robot description (default: built-in `assets/vehicle.urdf`).
    pub urdf: PathBuf,
    /// Simulated duration (s).
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// Command period (s), a whole multiple of `dt`.
    pub control_period: f64,
    /// Commanded speed v (m/s), reached by a linear ramp.
    pub speed: f64,
    /// Commanded (bicycle) steering angle φ (rad).
    pub steer: f64,
    /// Ramp time of the speed command (s).
    pub ramp_time: f64,
    /// Largest commanded speed (m/s), the model's v_max.
    pub max_speed: f64,
    /// Tyre–ground Coulomb friction coefficient μ.
    pub friction: f64,
    /// Largest total drive torque on the rear axle (N·m).
    pub drive_torque_limit: f64,
    /// Recorded sample period (s).
    pub record_period: f64,
    /// The physics plant's body relative to the URDF's (the kinematic model has no mass).
    pub physics: VehiclePhysics,
}

/// How the physics car's body differs from the URDF's (1: as the URDF says).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehiclePhysics {
    /// The chassis's mass (and its inertia with it), as a factor on the URDF's.
    pub chassis_mass_scale: f64,
}

impl Default for VehiclePhysics {
    fn default() -> Self {
        Self {
            chassis_mass_scale: 1.0,
        }
    }
}

impl Default for VehicleScenario {
    fn default() -> Self {
        Self {
            urdf: twinlab_sim::assets::builtin("vehicle.urdf"),
            duration: 6.0,
            dt: 1e-3,
            substeps: 4,
            control_period: 1e-3,
            speed: 2.0,
            steer: 0.3,
            ramp_time: 1.0,
            controller: VehicleController::Command,
            max_speed: 10.0,
            friction: 0.9,
            drive_torque_limit: 1.0,
            record_period: 0.01,
            physics: VehiclePhysics::default(),
        }
    }
}

impl VehicleScenario {
    /// Range checks of every key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        twinlab_lab::scenario_timing!(self).check()?;
        let fin = |v: f64| v.is_finite();
        check(
            fin(self.max_speed) && self.max_speed > 0.0 && self.max_speed <= 30.0,
            "max_speed",
            self.max_speed,
            "0 < max_speed <= 30 m/s",
        )?;
        check(
            fin(self.speed) && self.speed.abs() <= self.max_speed,
            "speed",
            self.speed,
            "|speed| <= max_speed",
        )?;
        check(
            fin(self.steer) && self.steer.abs() < 1.5,
            "steer",
            self.steer,
            "|steer| < 1.5 rad",
        )?;
        check(
            fin(self.ramp_time) && self.ramp_time >= 0.0,
            "ramp_time",
            self.ramp_time,
            "a finite number >= 0 s",
        )?;
        check(
            fin(self.friction) && self.friction > 0.0 && self.friction <= 5.0,
            "friction",
            self.friction,
            "0 < friction <= 5",
        )?;
        check(
            fin(self.drive_torque_limit) && self.drive_torque_limit > 0.0,
            "drive_torque_limit",
            self.drive_torque_limit,
            "a finite number > 0 N·m",
        )
    }
}
