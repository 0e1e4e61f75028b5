//! The particle as a [`Robot`].

use super::validation::{metrics, report, summary};
use super::{ParticleError, ParticleExperiment, ParticleRun, ParticleScenario, SLIDER};
use crate::env::{EpisodeRules, ResetRange};
use crate::joint_plant::JointSpacePlant;
use crate::lab::{rows, Column, LinearizationOutput, LinearizationSource, ReportSection};
use crate::linearize::physics_jacobians;
use crate::robot::{Robot, Signal, Summary, Timing};
use crate::twin::{Role, Trajectory, Twin, TwinTimings};
use nalgebra::{DMatrix, DVector};
use twinlab_models::linearize::finite_difference_jacobians;
use twinlab_sim::WorldOptions;

/// The particle robot.
pub struct Particle;

impl Robot for Particle {
    type Scenario = ParticleScenario;
    type Experiment = ParticleExperiment;
    type Run = ParticleRun;
    type Error = ParticleError;

    fn name(&self) -> &'static str {
        "particle"
    }
    fn describe(&self) -> &'static str {
        "particle (course notes «Dynamical systems in robotics», §5.1): a mass on a frictionless Rapier prismatic joint vs the double integrator's closed forms"
    }
    fn states(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[Signal::new("position", "m"), Signal::new("velocity", "m/s")];
        SIGNALS
    }
    fn inputs(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[Signal::new("force", "N")];
        SIGNALS
    }
    fn build(&self, scenario: ParticleScenario) -> Result<ParticleExperiment, ParticleError> {
        ParticleExperiment::new(scenario)
    }
    fn timing(&self, exp: &ParticleExperiment) -> Timing {
        crate::robot::scenario_timing!(exp.scenario)
    }
    fn input_limits(&self, exp: &ParticleExperiment) -> Vec<f64> {
        vec![exp.scenario.force_limit]
    }
    fn assets(&self, exp: &ParticleExperiment) -> Vec<std::path::PathBuf> {
        vec![exp.scenario.urdf.clone()]
    }
    fn physics_twin(&self, exp: &ParticleExperiment) -> Result<Twin, ParticleError> {
        let mut twin = exp.twin()?;
        twin.members.truncate(1);
        Ok(twin)
    }
    fn twin(&self, exp: &ParticleExperiment) -> Result<Twin, ParticleError> {
        exp.twin()
    }
    const RESET_RANGES: &'static [ResetRange] = &super::RESET_RANGES;
    fn episode_rules(&self, exp: &ParticleExperiment) -> EpisodeRules {
        exp.episode_rules()
    }
    fn drawing(&self, exp: &ParticleExperiment) -> Option<std::sync::Arc<twinlab_sim::UrdfModel>> {
        Some(exp.urdf.clone())
    }
    fn run(
        &self,
        exp: &ParticleExperiment,
        recorder: Option<&twinlab_record::Recorder>,
    ) -> Result<ParticleRun, ParticleError> {
        exp.run(recorder)
    }
    fn trajectories<'a>(&self, run: &'a ParticleRun) -> Vec<(Role, &'a Trajectory)> {
        vec![
            (Role::Physics, &run.physics),
            (Role::Model("model"), &run.model),
        ]
    }
    fn extra_series(&self, run: &ParticleRun) -> Vec<Column> {
        let column = |name: &str, i: usize| Column {
            name: format!("closed_form.{name}"),
            values: run.closed_form.iter().map(|c| c[i]).collect(),
        };
        vec![column("position", 0), column("velocity", 1)]
    }
    fn timings(&self, run: &ParticleRun) -> TwinTimings {
        run.timings
    }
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
                let options = WorldOptions {
                    dt: s.dt,
                    substeps: s.substeps,
                    ..Default::default()
                };
                let plant = JointSpacePlant::new(
                    exp.physics_urdf.clone(),
                    options,
                    &[SLIDER],
                    &[SLIDER],
                    &x0,
                )?;
                physics_jacobians(&plant, &x0, &u0, 1e-2, 1.0)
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
    fn mjcf(&self, exp: &Self::Experiment) -> Result<Option<String>, ParticleError> {
        Ok(Some(twinlab_sim::mjcf::to_mjcf(
            &exp.physics_urdf,
            &exp.mjcf_options(),
        )?))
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
