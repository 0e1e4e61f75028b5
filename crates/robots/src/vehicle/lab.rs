//! The vehicle as a [`Robot`].

use super::validation::report;
use super::{VehicleError, VehicleExperiment, VehicleRun};
use crate::lab::{LinearizationOutput, LinearizationSource, ReportSection};
use crate::robot::{Robot, Signal, Summary, Timing};
use nalgebra::DVector;
use twinlab_models::linearize::finite_difference_jacobians;

/// The vehicle robot.
pub struct Vehicle;

impl Robot for Vehicle {
    type Experiment = VehicleExperiment;

    const NAME: &'static str = "vehicle";
    const DESCRIPTION: &'static str = "vehicle (course notes «Dynamical systems in robotics», §5.3): a Rapier car with tyre friction vs the kinematic bicycle model";
    const STATES: &'static [Signal] = &[
        Signal::new("x", "m"),
        Signal::new("y", "m"),
        Signal::new("heading", "rad"),
    ];
    const INPUTS: &'static [Signal] = &[Signal::new("speed", "m/s"), Signal::new("steer", "rad")];
    fn timing(&self, exp: &VehicleExperiment) -> Timing {
        crate::robot::scenario_timing!(exp.scenario)
    }
    fn input_limits(&self, exp: &VehicleExperiment) -> Vec<f64> {
        vec![exp.scenario.max_speed, exp.geometry.max_steer]
    }
    fn assets(&self, exp: &VehicleExperiment) -> Vec<std::path::PathBuf> {
        vec![exp.scenario.urdf.clone()]
    }
    fn summary(&self, exp: &VehicleExperiment, run: &VehicleRun) -> Result<Summary, VehicleError> {
        let m = &run.metrics;
        let s = &exp.scenario;
        let markdown = format!(
            "# vehicle: v = {} m/s, φ = {} rad, μ = {} (L = {} m from {})\n\n| quantity | physics | kinematic model |\n|---|---|---|\n| steady path curvature (1/m) | {:.4} | {:.4} |\n| steady speed (m/s) | {:.3} | {:.3} |\n| lateral acceleration (m/s²) | {:.3} | {:.3} |\n\ncurvature error {:.2}%, largest path distance between the two {:.3} m over {:.2} m driven.\n",
            s.speed, s.steer, s.friction, exp.geometry.wheelbase, s.urdf.display(),
            m.physics_curvature, m.model_curvature, m.physics_speed, s.speed, m.lateral_acceleration, m.predicted_lateral_acceleration,
            100.0 * m.curvature_error, m.max_path_error, m.distance
        );
        let json = serde_json::json!({
            "robot": self.name(),
            "scenario": serde_json::to_value(s)?,
            "wheelbase": exp.geometry.wheelbase,
            "max_steer": exp.geometry.max_steer,
            "metrics": serde_json::to_value(m)?,
        });
        Ok(Summary { markdown, json })
    }
    fn metrics(&self, _exp: &VehicleExperiment, run: &VehicleRun) -> Vec<(String, f64)> {
        crate::metrics::named_fields!(run.metrics =>
            curvature_error, physics_curvature, model_curvature, physics_speed,
            predicted_lateral_acceleration, lateral_acceleration, max_path_error)
    }
    fn linearization_sources(&self) -> Vec<LinearizationSource> {
        vec![LinearizationSource::Analytic, LinearizationSource::Seed]
    }
    fn linearize(
        &self,
        exp: &VehicleExperiment,
        source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, VehicleError> {
        // The pose has no equilibrium under motion: there is no physics source.
        if source == LinearizationSource::Physics {
            return Ok(None);
        }
        // Along the straight-line motion x = 0, u = (v, 0).
        let x0 = DVector::zeros(3);
        let u0 = DVector::from_vec(vec![exp.scenario.speed, 0.0]);
        let lin = finite_difference_jacobians(&exp.model, &x0, &u0, 1e-6)?;
        Ok(Some(LinearizationOutput::new(
            source,
            &["x", "y", "heading"],
            &["speed", "steer"],
            &lin,
            None,
        )))
    }
    fn validate(&self) -> Result<ReportSection, VehicleError> {
        report()
    }
    fn bench_description(&self, exp: &VehicleExperiment) -> String {
        let s = &exp.scenario;
        format!(
            "vehicle, 7-link multibody + 4 tyre contacts, dt = {} s, {} substeps, recording off",
            s.dt, s.substeps
        )
    }
}
