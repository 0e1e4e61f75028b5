//! One vehicle experiment, prepared: the URDF loaded and its geometry read, the kinematic
//! model; the steady-state figures of a run.

use super::controller::CommandProfile;
use super::plants::VehicleGeometry;
use super::scenario::{VehicleController, VehicleScenario};
use nalgebra::DVector;
use serde::Serialize;
use std::sync::Arc;
use twinlab_control::Controller;
use twinlab_lab::metrics::largest;
use twinlab_lab::{RobotError, Run};
use twinlab_models::vehicle::KinematicBicycle;
use twinlab_sim::UrdfModel;

/// The state: the rear-axle centre's position and the heading.
pub const STATES: [twinlab_lab::Signal; 3] = [
    twinlab_lab::Signal::new("x", "m"),
    twinlab_lab::Signal::new("y", "m"),
    twinlab_lab::Signal::new("heading", "rad"),
];

/// A vehicle experiment.
pub struct VehicleExperiment {
    /// The scenario.
    pub scenario: VehicleScenario,
    /// The URDF.
    pub urdf: Arc<UrdfModel>,
    /// Geometry read from it.
    pub geometry: VehicleGeometry,
    /// The kinematic model.
    pub model: KinematicBicycle,
}

/// Steady-state figures of a run.
#[derive(Clone, Debug, Serialize)]
pub struct VehicleMetrics {
    /// Path curvature of the physics over the steady window (1/m).
    pub physics_curvature: f64,
    /// The kinematic model's curvature tan φ / L (1/m).
    pub model_curvature: f64,
    /// |κ_physics − κ_model| / |κ_model| (or |κ_physics|·L when φ = 0).
    pub curvature_error: f64,
    /// Speed of the physics over the steady window (m/s).
    pub physics_speed: f64,
    /// Lateral acceleration the kinematic model predicts at the commanded speed, v² tan φ / L.
    pub predicted_lateral_acceleration: f64,
    /// Lateral acceleration the physics reached, v_physics² κ_physics.
    pub lateral_acceleration: f64,
    /// Largest distance between the physics and model paths over the run (m).
    pub max_path_error: f64,
    /// Distance the physics travelled (m).
    pub distance: f64,
}

impl VehicleExperiment {
    /// A fresh instance of the scenario's commands.
    pub fn command(&self) -> Box<dyn Controller> {
        let s = &self.scenario;
        if s.controller == VehicleController::None {
            return Box::new(twinlab_control::ConstantInput(DVector::zeros(2)));
        }
        Box::new(CommandProfile {
            speed: s.speed,
            steer: s.steer,
            ramp: s.ramp_time,
        })
    }

    /// The steady-state figures of a run.
    pub fn steady_metrics(&self, run: &Run) -> VehicleMetrics {
        let (physics, model) = (run.physics(), run.model());
        let s = &self.scenario;
        let start_t = (s.ramp_time + 1.0).max(0.5 * s.duration).min(s.duration);
        let k0 = physics.t.iter().position(|&t| t >= start_t).unwrap_or(0);
        let xs = &physics.x[k0..];
        let arc: f64 = xs
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum();
        // Heading change, unwrapped.
        let dtheta: f64 = xs
            .windows(2)
            .map(|w| {
                let mut d = w[1][2] - w[0][2];
                while d > std::f64::consts::PI {
                    d -= 2.0 * std::f64::consts::PI;
                }
                while d < -std::f64::consts::PI {
                    d += 2.0 * std::f64::consts::PI;
                }
                d
            })
            .sum();
        let window =
            physics.t.last().copied().unwrap_or(0.0) - physics.t.get(k0).copied().unwrap_or(0.0);
        let physics_curvature = if arc > 1e-9 { dtheta / arc } else { 0.0 };
        let model_curvature = self.model.curvature(s.steer);
        let curvature_error = if model_curvature.abs() > 1e-12 {
            (physics_curvature - model_curvature).abs() / model_curvature.abs()
        } else {
            physics_curvature.abs() * self.geometry.wheelbase
        };
        let physics_speed = if window > 0.0 { arc / window } else { 0.0 };
        let path: Vec<f64> = physics
            .x
            .iter()
            .zip(&model.x)
            .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .collect();
        let distance: f64 = physics
            .x
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum();
        VehicleMetrics {
            physics_curvature,
            model_curvature,
            curvature_error,
            physics_speed,
            predicted_lateral_acceleration: s.speed * s.speed * model_curvature,
            lateral_acceleration: physics_speed * physics_speed * physics_curvature,
            max_path_error: largest(path.iter().copied()),
            distance,
        }
    }

    /// Runs the scenario without recording and returns its steady-state figures.
    pub fn run_metrics(&self) -> Result<VehicleMetrics, RobotError> {
        Ok(self.steady_metrics(&twinlab_lab::runner::run(self, None)?))
    }
}
