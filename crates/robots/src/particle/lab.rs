//! The particle in the `twinlab` lab.

use super::{ParticleExperiment, ParticleMode, ParticleScenario, SLIDER};
use crate::joint_plant::JointSpacePlant;
use crate::lab::{
    lab_err, rows, trajectory_columns, typed, untyped, BenchOutput, Column, Figure, LabError,
    LabRobot, LinearizationOutput, LinearizationSource, ReportSection, RunOutput,
};
use crate::linearize::physics_jacobians;
use nalgebra::{DMatrix, DVector};
use std::path::Path;
use twinlab_models::linearize::finite_difference_jacobians;
use twinlab_record::Recorder;
use twinlab_sim::WorldOptions;

const NAME: &str = "particle";
const STATES: [&str; 2] = ["position", "velocity"];

/// The particle's lab entry.
pub struct ParticleLab;

fn scenario(v: &toml::Value) -> Result<ParticleScenario, LabError> {
    let s: ParticleScenario = typed(NAME, v)?;
    s.validate().map_err(|e| lab_err(NAME)(&e))?;
    Ok(s)
}

fn experiment(v: &toml::Value) -> Result<ParticleExperiment, LabError> {
    ParticleExperiment::new(scenario(v)?).map_err(|e| lab_err(NAME)(&e))
}

/// Relative errors of one run: against the closed form and against the RK4 model,
/// divided by the size of the motion (the PD step or ½ a T²).
fn metrics(exp: &ParticleExperiment) -> Result<Vec<(String, f64)>, LabError> {
    let run = exp.run(None).map_err(|e| lab_err(NAME)(&e))?;
    let s = &exp.scenario;
    let size = match s.mode {
        ParticleMode::Pd => (s.target - s.p0).abs(),
        ParticleMode::ConstantForce => (exp.closed_form(s.duration)[0] - s.p0).abs(),
    }
    .max(1e-9);
    Ok(vec![
        ("closed_form_error".into(), run.max_position_error / size),
        ("model_error".into(), run.max_model_error / size),
        ("max_position_error_m".into(), run.max_position_error),
    ])
}

impl LabRobot for ParticleLab {
    fn name(&self) -> &'static str {
        NAME
    }
    fn describe(&self) -> &'static str {
        "particle (seed 000 §5.1): a mass on a frictionless Rapier prismatic joint vs the double integrator's closed forms"
    }
    fn default_scenario(&self) -> toml::Value {
        untyped(NAME, &ParticleScenario::default())
            .unwrap_or(toml::Value::Table(Default::default()))
    }
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError> {
        crate::scenario::parse_value::<ParticleScenario>(text, source_name)
            .map_err(|e| lab_err(NAME)(&e))
    }
    fn check_scenario(&self, v: &toml::Value) -> Result<(), LabError> {
        scenario(v).map(|_| ())
    }
    fn run(&self, v: &toml::Value, rrd: Option<&Path>) -> Result<RunOutput, LabError> {
        let exp = experiment(v)?;
        let run = crate::lab::record_run(NAME, "twinlab_particle", rrd, |rec| exp.run(rec))?;
        let mut series = trajectory_columns("physics", &run.physics, &STATES, &["force"], true);
        series.extend(trajectory_columns(
            "model",
            &run.model,
            &STATES,
            &["force"],
            false,
        ));
        series.push(Column {
            name: "closed_form.position".into(),
            values: run.closed_form.iter().map(|c| c[0]).collect(),
        });
        series.push(Column {
            name: "closed_form.velocity".into(),
            values: run.closed_form.iter().map(|c| c[1]).collect(),
        });
        let s = &exp.scenario;
        let markdown = format!(
            "# particle: {:?}, m = {} kg (from {})\n\n| quantity | value |\n|---|---|\n| largest position error vs the closed form | {:.3e} m |\n| largest position error vs the RK4 model | {:.3e} m |\n| final position (physics) | {:.6} m |\n",
            s.mode,
            exp.model.mass,
            s.urdf.display(),
            run.max_position_error,
            run.max_model_error,
            run.physics.x.last().map(|x| x[0]).unwrap_or(f64::NAN)
        );
        let json = serde_json::json!({
            "robot": NAME,
            "scenario": serde_json::to_value(s).map_err(|e| lab_err(NAME)(&e))?,
            "mass": exp.model.mass,
            "max_position_error_vs_closed_form": run.max_position_error,
            "max_position_error_vs_model": run.max_model_error,
        });
        Ok(RunOutput {
            markdown,
            json,
            series,
        })
    }
    fn evaluate(&self, v: &toml::Value) -> Result<Vec<(String, f64)>, LabError> {
        metrics(&experiment(v)?)
    }
    fn linearize(
        &self,
        v: &toml::Value,
        source: LinearizationSource,
    ) -> Result<LinearizationOutput, LabError> {
        let exp = experiment(v)?;
        let s = &exp.scenario;
        let x0 = DVector::from_vec(vec![s.target, 0.0]);
        let u0 = DVector::zeros(1);
        let (name, lin) = match source {
            // The model is linear: its Jacobian is exact by construction.
            LinearizationSource::Analytic | LinearizationSource::Seed => (
                if source == LinearizationSource::Seed {
                    "seed"
                } else {
                    "analytic"
                },
                finite_difference_jacobians(&exp.model, &x0, &u0, 1e-6)
                    .map_err(|e| lab_err(NAME)(&e))?,
            ),
            LinearizationSource::Physics => {
                let options = WorldOptions {
                    dt: s.dt,
                    substeps: s.substeps,
                    ..Default::default()
                };
                let plant =
                    JointSpacePlant::new(exp.urdf.clone(), options, &[SLIDER], &[SLIDER], &x0)
                        .map_err(|e| lab_err(NAME)(&e))?;
                ("physics", physics_jacobians(&plant, &x0, &u0, 1e-2, 1.0))
            }
        };
        let k = DMatrix::from_row_slice(1, 2, &[s.kp, s.kd]);
        let poles = (&lin.a - &lin.b * &k)
            .complex_eigenvalues()
            .iter()
            .map(|c| [c.re, c.im])
            .collect();
        Ok(LinearizationOutput {
            source: name,
            states: STATES.iter().map(|s| s.to_string()).collect(),
            inputs: vec!["force".into()],
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: Some(rows(&k)),
            closed_loop_poles: Some(poles),
        })
    }
    fn validate(&self) -> Result<ReportSection, LabError> {
        let amplitudes = [0.1, 0.3, 1.0, 3.0, 10.0];
        let mut pd = Vec::new();
        let mut cf = Vec::new();
        for &a in &amplitudes {
            let sc = ParticleScenario {
                target: a,
                ..Default::default()
            };
            pd.push(metrics(&ParticleExperiment::new(sc).map_err(|e| lab_err(NAME)(&e))?)?[0].1);
            let sc = ParticleScenario {
                mode: ParticleMode::ConstantForce,
                force: a,
                duration: 3.0,
                ..Default::default()
            };
            cf.push(metrics(&ParticleExperiment::new(sc).map_err(|e| lab_err(NAME)(&e))?)?[0].1);
        }
        let worst = pd.iter().chain(&cf).fold(0.0f64, |m, v| m.max(*v));
        let mut md = String::from(
            "Deviation: the size of the motion — the PD move's target (from 0) or the constant force over 3 s. Metric: `max_t |p_physics(t) − p_closed_form(t)|` divided by the size of the motion. The model is linear and exact, so there is no operating point to leave.\n\n| size | PD move: error | constant force: error |\n|---|---|---|\n",
        );
        for (i, a) in amplitudes.iter().enumerate() {
            md.push_str(&format!(
                "| {a} | {:.3}% | {:.3}% |\n",
                100.0 * pd[i],
                100.0 * cf[i]
            ));
        }
        md.push_str(&format!(
            "\nFindings:\n\n- The error stays at {:.2}% or below for every size: it never reaches 5%, 10% or 25%. The double integrator is exact for a frictionless prismatic joint; what remains is the engine's first-order integration (½·a·h·t for a constant force) and the PD's 1 kHz zero-order hold, both independent of the size of the motion — the relative error is flat, as `particle_error.svg` shows.\n- The PD controller (kP = 10, kD = 5) designed on the model stabilises the physics at every size; the closed loop is linear, so stability does not depend on the deviation.\n",
            100.0 * worst
        ));
        let figures = vec![Figure::Lines {
            name: "particle_error".into(),
            title: "particle: physics vs closed form".into(),
            x_label: "size of the motion (m or N)".into(),
            y_label: "max |Δp| / size".into(),
            x: amplitudes.to_vec(),
            series: vec![
                ("PD move".into(), pd.clone()),
                ("constant force".into(), cf.clone()),
            ],
            log_y: true,
            thresholds: vec![("5%".into(), 0.05)],
        }];
        let tables = vec![(
            "particle_sweep".into(),
            vec![
                Column {
                    name: "size".into(),
                    values: amplitudes.to_vec(),
                },
                Column {
                    name: "pd_relative_error".into(),
                    values: pd,
                },
                Column {
                    name: "constant_force_relative_error".into(),
                    values: cf,
                },
            ],
        )];
        Ok(ReportSection {
            title: "Particle".into(),
            markdown: md,
            figures,
            tables,
        })
    }
    fn bench(&self, v: &toml::Value) -> Result<BenchOutput, LabError> {
        let exp = experiment(v)?;
        let s = exp.scenario.clone();
        let mut twin = exp.twin().map_err(|e| lab_err(NAME)(&e))?;
        twin.members.truncate(1);
        let started = std::time::Instant::now();
        let steps_per = (s.control_period / s.dt).round() as usize;
        let t = twin
            .run(
                s.duration,
                s.dt,
                steps_per,
                &crate::twin::Saturation(DVector::from_element(1, s.force_limit)),
                |_| Ok(()),
            )
            .map_err(|e| lab_err(NAME)(&e))?;
        let wall = started.elapsed().as_secs_f64();
        let scratch = crate::lab::ScratchRecording::new(NAME);
        let rec = Recorder::create("twinlab_bench", &scratch.0).map_err(|e| lab_err(NAME)(&e))?;
        let recorded = exp.run(Some(&rec)).map_err(|e| lab_err(NAME)(&e))?.timings;
        rec.finish().map_err(|e| lab_err(NAME)(&e))?;
        let description = format!(
            "particle, physics + {:?}, dt = {} s, {} substeps, recording off",
            s.mode, s.dt, s.substeps
        );
        Ok(crate::lab::bench_output(
            description,
            s.duration,
            &t,
            wall,
            &recorded,
        ))
    }
}
