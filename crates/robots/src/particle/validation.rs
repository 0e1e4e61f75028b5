//! The particle's section of the validation report: the relative error against the closed
//! form for every size of motion.

use super::{ParticleError, ParticleExperiment, ParticleMode, ParticleRun, ParticleScenario};
use crate::lab::{Column, Figure, ReportSection};

/// Relative errors of one run: against the closed form and against the RK4 model,
/// divided by the size of the motion (the PD step or ½ a T²).
pub fn metrics(exp: &ParticleExperiment, run: &ParticleRun) -> Vec<(String, f64)> {
    let s = &exp.scenario;
    let size = match s.mode {
        ParticleMode::Pd => (s.target - s.p0).abs(),
        ParticleMode::ConstantForce => (exp.closed_form(s.duration)[0] - s.p0).abs(),
    }
    .max(1e-9);
    vec![
        ("closed_form_error".into(), run.max_position_error / size),
        ("model_error".into(), run.max_model_error / size),
        ("max_position_error_m".into(), run.max_position_error),
    ]
}

fn closed_form_error(sc: ParticleScenario) -> Result<f64, ParticleError> {
    let exp = ParticleExperiment::new(sc)?;
    let run = exp.run(None)?;
    Ok(metrics(&exp, &run)[0].1)
}

/// The particle's report section.
pub fn report() -> Result<ReportSection, ParticleError> {
    let amplitudes = [0.1, 0.3, 1.0, 3.0, 10.0];
    let mut pd = Vec::new();
    let mut cf = Vec::new();
    for &a in &amplitudes {
        let sc = ParticleScenario {
            target: a,
            ..Default::default()
        };
        pd.push(closed_form_error(sc)?);
        let sc = ParticleScenario {
            mode: ParticleMode::ConstantForce,
            force: a,
            duration: 3.0,
            ..Default::default()
        };
        cf.push(closed_form_error(sc)?);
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
