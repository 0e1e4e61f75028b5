//! The ballbot run's summary: the figures of merit, the planar parameters, the design in
//! use and every design the scenario could choose, as JSON and as Markdown.

use super::controller::{design, kinematic_linearization};
use super::experiment::{BallbotExperiment, BallbotMetrics};
use twinlab_lab::outputs::rows;
use twinlab_lab::{RobotError, Run, Summary};

/// The run's summary as Markdown (printed by `run` and stored in the recording).
pub fn summary_markdown(exp: &BallbotExperiment, m: &BallbotMetrics) -> String {
    let k = &exp.lq.k;
    format!(
        include_str!("templates/summary_markdown.md"),
        exp.scenario.design,
        exp.scenario.mode,
        exp.scenario.initial.lean_x,
        exp.scenario.initial.lean_y,
        exp.planar.body_mass,
        exp.planar.ball_mass,
        exp.planar.length,
        k[(0, 0)],
        k[(0, 1)],
        k[(0, 2)],
        k[(0, 3)],
        m.settle_time
            .map(|t| format!("{t:.2} s"))
            .unwrap_or_else(|| "never".into()),
        m.max_tilt,
        m.drift_before_path,
        m.path_rms_error,
        m.path_max_error,
        m.push_max_tilt,
        m.push_excursion,
        m.final_tilt,
        m.final_error,
        m.max_heading_error,
        m.max_voltage,
        100.0 * m.saturated_fraction,
        exp.scenario.model,
        m.model_vs_physics_tilt,
    )
}

/// The run's summary: Markdown and JSON.
pub fn summary(exp: &BallbotExperiment, run: &Run) -> Result<Summary, RobotError> {
    let metrics = exp.ballbot_metrics(run);
    let json = serde_json::json!({
        "robot": "ballbot",
        "scenario": serde_json::to_value(&exp.scenario)?,
        "planar_parameters": {"body_mass": exp.planar.body_mass, "ball_mass": exp.planar.ball_mass, "length": exp.planar.length},
        "design_in_use": {"a": rows(&exp.design_model.1.a), "b": rows(&exp.design_model.1.b), "k": rows(&exp.lq.k)},
        "designs": design_table(exp)?,
        "metrics": serde_json::to_value(&metrics)?,
    });
    Ok(Summary {
        markdown: summary_markdown(exp, &metrics),
        json,
    })
}

/// The designs a summary lists: name, model, linearisation, gain.
pub fn design_table(exp: &BallbotExperiment) -> Result<serde_json::Value, RobotError> {
    let s = &exp.scenario;
    let mut out = serde_json::Map::new();
    for (name, lin) in [
        (
            "thesis",
            twinlab_models::ballbot::PlanarBallbot::thesis().upright_linearization(),
        ),
        ("urdf", exp.planar.upright_linearization()),
        (
            "kinematic",
            kinematic_linearization(exp.planar.length, s.gravity),
        ),
    ] {
        let d = design(&lin, s.q, s.r)?;
        let poles: Vec<[f64; 2]> = d
            .closed_loop_eigenvalues
            .iter()
            .map(|c| [c.re, c.im])
            .collect();
        out.insert(
            name.into(),
            serde_json::json!({ "a": rows(&lin.a), "b": rows(&lin.b), "k": rows(&d.k), "closed_loop_poles": poles }),
        );
    }
    Ok(serde_json::Value::Object(out))
}
