//! The ballbot in the `twinlab` lab: run, evaluate, linearise, validate, bench.

use super::controller::{design, kinematic_linearization};
use super::experiment::{BallbotExperiment, BallbotScenario};
use super::plant::STATES;
use super::validation;
use crate::lab::{
    lab_err, rows, trajectory_columns, typed, untyped, BenchOutput, Column, LabError, LabRobot,
    LinearizationOutput, LinearizationSource, ReportSection, RunOutput,
};
use nalgebra::DVector;
use std::path::Path;
use twinlab_models::ballbot::PlanarBallbot;
use twinlab_models::linearize::jacobians;

const NAME: &str = "ballbot";
const INPUTS: [&str; 5] = [
    "wheel_1_ref",
    "wheel_2_ref",
    "wheel_3_ref",
    "a1_ref",
    "a2_ref",
];

/// The ballbot's lab entry.
pub struct BallbotLab;

fn experiment(v: &toml::Value) -> Result<BallbotExperiment, LabError> {
    let s: BallbotScenario = typed(NAME, v)?;
    BallbotExperiment::new(s).map_err(|e| lab_err(NAME)(&e))
}

/// The designs a summary lists: name, model, linearisation, gain.
fn designs(exp: &BallbotExperiment) -> Result<serde_json::Value, LabError> {
    let s = &exp.scenario;
    let mut out = serde_json::Map::new();
    for (name, lin) in [
        ("thesis", PlanarBallbot::thesis().upright_linearization()),
        ("urdf", exp.planar.upright_linearization()),
        (
            "kinematic",
            kinematic_linearization(exp.planar.length, s.gravity),
        ),
    ] {
        let d = design(&lin, s.q, s.r).map_err(|e| lab_err(NAME)(&e))?;
        out.insert(
            name.into(),
            serde_json::json!({
                "a": rows(&lin.a), "b": rows(&lin.b), "k": rows(&d.k),
                "closed_loop_poles": d.closed_loop_eigenvalues.iter().map(|c| [c.re, c.im]).collect::<Vec<_>>(),
            }),
        );
    }
    Ok(serde_json::Value::Object(out))
}

impl LabRobot for BallbotLab {
    fn name(&self) -> &'static str {
        NAME
    }
    fn describe(&self) -> &'static str {
        "ballbot (seed 001): body on a ball, three omniwheels with jointed rollers in Rapier; LQ balance over PID-driven DC motors"
    }
    fn default_scenario(&self) -> toml::Value {
        untyped(NAME, &BallbotScenario::default()).unwrap_or(toml::Value::Table(Default::default()))
    }
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError> {
        crate::scenario::parse_value::<BallbotScenario>(text, source_name)
            .map_err(|e| lab_err(NAME)(&e))
    }
    fn check_scenario(&self, v: &toml::Value) -> Result<(), LabError> {
        experiment(v).map(|_| ())
    }
    fn run(&self, v: &toml::Value, rrd: Option<&Path>) -> Result<RunOutput, LabError> {
        let exp = experiment(v)?;
        let run = crate::lab::record_run(NAME, "twinlab_ballbot", rrd, |rec| exp.run(rec))?;
        let m = &run.metrics;
        let k = &exp.lq.k;
        let markdown = format!(
            "# ballbot: {:?} design, {:?} reference, from lean ({}, {}) rad\n\nplanar parameters from the URDF: body {:.3} kg, ball {:.3} kg, L = {:.3} m\n\nLQ gain per plane [θ, θ̇, x, ẋ] (thesis sign of θ): [{:.3}, {:.3}, {:.3}, {:.3}]\n\n| quantity | value |\n|---|---|\n| settled (total tilt < 0.01 rad) at | {} |\n| largest tilt | {:.4} rad |\n| ball drift before the path | {:.4} m |\n| path RMS / largest error | {:.4} / {:.4} m |\n| after the push: largest tilt, excursion | {:.4} rad, {:.4} m |\n| final tilt, distance from reference | {:.4} rad, {:.4} m |\n| largest heading error | {:.4} rad |\n| largest motor voltage, time at the supply limit | {:.2} V, {:.2}% |\n| lean model ({:?}) − physics, first 3 s | {:.4} rad |\n",
            exp.scenario.design, exp.scenario.mode, exp.scenario.initial.lean_x, exp.scenario.initial.lean_y,
            exp.planar.body_mass, exp.planar.ball_mass, exp.planar.length,
            k[(0, 0)], k[(0, 1)], k[(0, 2)], k[(0, 3)],
            m.settle_time.map(|t| format!("{t:.2} s")).unwrap_or_else(|| "never".into()),
            m.max_tilt, m.drift_before_path, m.path_rms_error, m.path_max_error,
            m.push_max_tilt, m.push_excursion, m.final_tilt, m.final_error, m.max_heading_error,
            m.max_voltage, 100.0 * m.saturated_fraction, exp.scenario.model, m.model_vs_physics_tilt,
        );
        let mut series = trajectory_columns("physics", &run.physics, &STATES, &INPUTS, true);
        series.extend(trajectory_columns(
            "model", &run.model, &STATES, &INPUTS, false,
        ));
        for (i, name) in [
            "voltage_1",
            "voltage_2",
            "voltage_3",
            "current_1",
            "current_2",
            "current_3",
        ]
        .iter()
        .enumerate()
        {
            series.push(Column {
                name: format!("physics.{name}"),
                values: run.motors.iter().map(|m| m[i]).collect(),
            });
        }
        for (i, axis) in ["x", "y"].iter().enumerate() {
            series.push(Column {
                name: format!("reference.{axis}"),
                values: run.reference.iter().map(|r| r.position[i]).collect(),
            });
        }
        let json = serde_json::json!({
            "robot": NAME,
            "scenario": serde_json::to_value(&exp.scenario).map_err(|e| lab_err(NAME)(&e))?,
            "planar_parameters": {"body_mass": exp.planar.body_mass, "ball_mass": exp.planar.ball_mass, "length": exp.planar.length},
            "design_in_use": {"a": rows(&exp.design_model.1.a), "b": rows(&exp.design_model.1.b), "k": rows(&exp.lq.k)},
            "designs": designs(&exp)?,
            "metrics": serde_json::to_value(m).map_err(|e| lab_err(NAME)(&e))?,
        });
        Ok(RunOutput {
            markdown,
            json,
            series,
        })
    }
    fn evaluate(&self, v: &toml::Value) -> Result<Vec<(String, f64)>, LabError> {
        let m = experiment(v)?
            .run(None)
            .map_err(|e| lab_err(NAME)(&e))?
            .metrics;
        Ok(vec![
            ("max_tilt".into(), m.max_tilt),
            ("final_tilt".into(), m.final_tilt),
            ("path_rms_error".into(), m.path_rms_error),
            ("push_excursion".into(), m.push_excursion),
        ])
    }
    fn linearize(
        &self,
        v: &toml::Value,
        source: LinearizationSource,
    ) -> Result<LinearizationOutput, LabError> {
        let exp = experiment(v)?;
        let s = &exp.scenario;
        let (name, lin, states, inputs) = match source {
            LinearizationSource::Analytic => (
                "analytic",
                jacobians::<_, 5>(&exp.planar, &DVector::zeros(4), &DVector::zeros(1))
                    .map_err(|e| lab_err(NAME)(&e))?,
                vec!["theta", "theta_dot", "x", "x_dot"],
                vec!["a_ref"],
            ),
            LinearizationSource::Seed => (
                "seed",
                PlanarBallbot::thesis().upright_linearization(),
                vec!["theta", "theta_dot", "x", "x_dot"],
                vec!["a_ref"],
            ),
            LinearizationSource::Physics => (
                "physics",
                validation::physics_linearization(&exp, 1e-3)
                    .map_err(|e| lab_err(NAME)(&e))?
                    .physics,
                vec!["theta", "theta_dot", "x", "x_dot"],
                vec!["torque"],
            ),
        };
        let d = (source != LinearizationSource::Physics)
            .then(|| design(&lin, s.q, s.r))
            .transpose()
            .map_err(|e| lab_err(NAME)(&e))?;
        Ok(LinearizationOutput {
            source: name,
            states: states.into_iter().map(String::from).collect(),
            inputs: inputs.into_iter().map(String::from).collect(),
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: d.as_ref().map(|d| rows(&d.k)),
            closed_loop_poles: d.map(|d| {
                d.closed_loop_eigenvalues
                    .iter()
                    .map(|c| [c.re, c.im])
                    .collect()
            }),
        })
    }
    fn validate(&self) -> Result<ReportSection, LabError> {
        validation::report().map_err(|e| lab_err(NAME)(&e))
    }
    fn bench(&self, v: &toml::Value) -> Result<BenchOutput, LabError> {
        let exp = experiment(v)?;
        let s = &exp.scenario;
        let twin = crate::twin::Twin {
            members: vec![crate::twin::Member {
                label: "physics".into(),
                plant: Box::new(exp.physics().map_err(|e| lab_err(NAME)(&e))?),
                controller: Box::new(exp.controller()),
                trajectory: Default::default(),
            }],
            state_names: STATES.iter().map(|s| s.to_string()).collect(),
            divergence_bound: 1e3,
            keep_history: true,
        };
        let w = &exp.params.wheel;
        let description = format!(
            "ballbot, {} rollers per wheel ({} x {}), physics {} Hz, balance {} Hz, speed loop every step, recording off",
            w.rows * w.rollers_per_row,
            w.rows,
            w.rollers_per_row,
            (1.0 / s.dt).round(),
            (1.0 / s.balance_period).round()
        );
        let limits = crate::twin::Saturation(DVector::from_element(5, f64::INFINITY));
        crate::lab::bench_twin(
            NAME,
            description,
            twin,
            exp.duration(),
            s.dt,
            1,
            &limits,
            |rec| exp.run(Some(rec)).map(|r| r.timings),
        )
    }
}
