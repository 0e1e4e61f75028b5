//! The particle as a [`Robot`].

use super::validation::{metrics, report, summary};
use super::{ParticleError, ParticleExperiment, ParticleRun};
use crate::env::ResetRange;
use crate::lab::{rows, LinearizationOutput, LinearizationSource, ReportSection};
use crate::linearize::physics_jacobians;
use crate::robot::{Robot, Signal, Summary, Timing};
use nalgebra::{DMatrix, DVector};
use twinlab_models::linearize::finite_difference_jacobians;

/// The particle robot.
pub struct Particle;

impl Robot for Particle {
    type Experiment = ParticleExperiment;

    const NAME: &'static str = "particle";
    const DESCRIPTION: &'static str = "particle (course notes «Dynamical systems in robotics», §5.1): a mass on a frictionless Rapier prismatic joint vs the double integrator's closed forms";
    const STATES: &'static [Signal] =
        &[Signal::new("position", "m"), Signal::new("velocity", "m/s")];
    const INPUTS: &'static [Signal] = &[Signal::new("force", "N")];
    fn timing(&self, exp: &ParticleExperiment) -> Timing {
        crate::robot::scenario_timing!(exp.scenario)
    }
    fn input_limits(&self, exp: &ParticleExperiment) -> Vec<f64> {
        vec![exp.scenario.force_limit]
    }
    fn assets(&self, exp: &ParticleExperiment) -> Vec<std::path::PathBuf> {
        vec![exp.scenario.urdf.clone()]
    }
    const RESET_RANGES: &'static [ResetRange] = &super::RESET_RANGES;
    fn summary(
        &self,
        exp: &ParticleExperiment,
        run: &ParticleRun,
    ) -> Result<Summary, ParticleError> {
        summary(exp, run)
    }
    fn metrics(&self, exp: &ParticleExperiment, run: &ParticleRun) -> Vec<(String, f64)> {
        metrics(exp, run)
    }
    fn linearize(
        &self,
        exp: &ParticleExperiment,
        source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, ParticleError> {
        let s = &exp.scenario;
        let x0 = DVector::from_vec(vec![s.target, 0.0]);
        let u0 = DVector::zeros(1);
        let lin = match source {
            // The model is linear: its Jacobian is exact by construction, and the
            // document's equation (5.2) is the same model.
            LinearizationSource::Analytic | LinearizationSource::Seed => {
                finite_difference_jacobians(&exp.model, &x0, &u0, 1e-6)?
            }
            LinearizationSource::Physics => {
                physics_jacobians(&exp.physics_plant(&x0)?, &x0, &u0, 1e-2, 1.0)
            }
        };
        let k = DMatrix::from_row_slice(1, 2, &[s.kp, s.kd]);
        let poles = (&lin.a - &lin.b * &k)
            .complex_eigenvalues()
            .iter()
            .map(|c| [c.re, c.im])
            .collect();
        let mut out =
            LinearizationOutput::new(source, &["position", "velocity"], &["force"], &lin, None);
        out.k = Some(rows(&k));
        out.closed_loop_poles = Some(poles);
        Ok(Some(out))
    }
    fn validate(&self) -> Result<ReportSection, ParticleError> {
        report()
    }
    fn bench_description(&self, exp: &ParticleExperiment) -> String {
        let s = &exp.scenario;
        format!(
            "particle, physics + {:?}, dt = {} s, {} substeps, recording off",
            s.mode, s.dt, s.substeps
        )
    }
}
