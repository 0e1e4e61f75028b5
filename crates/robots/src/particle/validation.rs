//! The particle's section of the validation report: the relative error against the closed
//! form for every size of motion.

use super::experiment::{position_errors, ParticleExperiment};
use super::scenario::{ParticleMode, ParticleScenario};
use twinlab_lab::outputs::{Column, Figure, ReportSection};
use twinlab_lab::Robot as _;
use twinlab_lab::{RobotError, Run, Summary};

/// The smallest size of motion the relative errors divide by (m): a motion of nothing (a
/// PD move to where the mass already is) gives the error over 1 mm instead of over zero.
pub const SIZE_FLOOR: f64 = 1e-3;

/// Relative errors of one run: against the closed form and against the RK4 model,
/// divided by the size of the motion (the PD step or ½ a T²), at least [`SIZE_FLOOR`].
pub fn metrics(exp: &ParticleExperiment, run: &Run) -> Vec<(String, f64)> {
    let (max_position_error, max_model_error) = position_errors(run);
    let s = &exp.scenario;
    let size = match s.mode {
        ParticleMode::Pd => (s.target - s.p0).abs(),
        ParticleMode::None => (exp.closed_form(s.duration)[0] - s.p0).abs(),
        ParticleMode::ConstantForce => (exp.closed_form(s.duration)[0] - s.p0).abs(),
    }
    .max(SIZE_FLOOR);
    vec![
        ("closed_form_error".into(), max_position_error / size),
        ("model_error".into(), max_model_error / size),
        ("max_position_error_m".into(), max_position_error),
    ]
}

fn closed_form_error(sc: ParticleScenario) -> Result<f64, RobotError> {
    let exp = ParticleExperiment::build(sc)?;
    let run = twinlab_lab::runner::run(&exp, None)?;
    Ok(metrics(&exp, &run)[0].1)
}

/// The particle's report section.
pub fn report() -> Result<ReportSection, RobotError> {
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
    // The slider's travel (the URDF's joint limit): the double integrator has no rail ends,
    // so a motion that reaches one leaves the model by construction.
    let exp = ParticleExperiment::build(ParticleScenario::default())?;
    let rail = exp.rail_limit();
    let travel = |mode: ParticleMode, a: f64| match mode {
        ParticleMode::Pd | ParticleMode::None => a,
        ParticleMode::ConstantForce => 0.5 * a / exp.model.mass * 3.0 * 3.0,
    };
    let on_rail = |mode: ParticleMode, i: usize| travel(mode, amplitudes[i]) < rail;
    let worst = (0..amplitudes.len())
        .flat_map(|i| {
            [
                on_rail(ParticleMode::Pd, i).then_some(pd[i]),
                on_rail(ParticleMode::ConstantForce, i).then_some(cf[i]),
            ]
        })
        .flatten()
        .fold(0.0f64, f64::max);
    let off_rail: Vec<String> = (0..amplitudes.len())
        .filter(|&i| !on_rail(ParticleMode::ConstantForce, i))
        .map(|i| {
            format!(
                "{} N (the closed form travels {:.0} m, past the rail's end at {rail} m: error {:.1}%)",
                amplitudes[i],
                travel(ParticleMode::ConstantForce, amplitudes[i]),
                100.0 * cf[i]
            )
        })
        .collect();
    let mut md = String::from(include_str!("templates/validation_report.md"));
    for (i, a) in amplitudes.iter().enumerate() {
        md.push_str(&format!(
            "| {a} | {:.3}% | {:.3}% |\n",
            100.0 * pd[i],
            100.0 * cf[i]
        ));
    }
    md.push_str(&format!(
        include_str!("templates/validation_report_2.md"),
        100.0 * worst,
        if off_rail.is_empty() {
            "no motion of the sweep gets there".to_string()
        } else {
            off_rail.join("; ")
        }
    ));
    let (robust_md, robust_table) =
        super::robustness::robustness_section(&ParticleScenario::default())?;
    md.push_str(&robust_md);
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
    let tables = vec![
        ("particle_robustness".into(), robust_table),
        (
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
        ),
    ];
    Ok(ReportSection {
        title: "Particle".into(),
        markdown: md,
        figures,
        tables,
    })
}

/// The run's summary: Markdown and JSON.
pub fn summary(exp: &ParticleExperiment, run: &Run) -> Result<Summary, RobotError> {
    let s = &exp.scenario;
    let (max_position_error, max_model_error) = position_errors(run);
    let markdown = format!(
        include_str!("templates/validation_summary.md"),
        s.mode,
        exp.model.mass,
        s.urdf.display(),
        max_position_error,
        max_model_error,
        run.physics().x.last().map(|x| x[0]).unwrap_or(f64::NAN)
    );
    let json = serde_json::json!({
        "robot": "particle",
        "scenario": serde_json::to_value(s)?,
        "mass": exp.model.mass,
        "max_position_error_vs_closed_form": max_position_error,
        "max_position_error_vs_model": max_model_error,
    });
    Ok(Summary { markdown, json })
}
