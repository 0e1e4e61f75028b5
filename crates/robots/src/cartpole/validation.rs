//! The cart-pole's section of the validation report: where the upright linearisation stops
//! holding, how far the LQR recovers the physics, and the linearisations side by side.

use super::experiment::CartPoleExperiment;
use super::plants::physics_cartpole;
use super::scenario::CartPoleScenario;
use super::sweeps::{
    first_angle_exceeding, linearisation_sweep, recoverable_angle, sweep_table, SweepRow,
    SweepSettings,
};
use nalgebra::DMatrix;
use twinlab_lab::linearize::physics_jacobians;
use twinlab_lab::metrics::largest;
use twinlab_lab::outputs::{Column, Figure, ReportSection};
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;
use twinlab_models::cartpole::{seed_accelerations, CartPole};
use twinlab_models::Linearization;

/// The upright linearisation of the seed's own equation (5.8, corrected), by central
/// differences in the seed's coordinates mapped to ours (`θ = π/2 − q2`).
pub fn seed_linearization(exp: &CartPoleExperiment) -> Linearization {
    let p = exp.params;
    let f = |x: &[f64; 4], u: f64| {
        let [q1dd, q2dd] =
            seed_accelerations(&p, std::f64::consts::FRAC_PI_2 - x[1], -x[3], u, 0.0);
        [x[2], x[3], q1dd, -q2dd]
    };
    let h = 1e-6;
    let mut a = DMatrix::zeros(4, 4);
    let mut b = DMatrix::zeros(4, 1);
    for j in 0..4 {
        let (mut xp, mut xm) = ([0.0; 4], [0.0; 4]);
        xp[j] = h;
        xm[j] = -h;
        let (fp, fm) = (f(&xp, 0.0), f(&xm, 0.0));
        for i in 0..4 {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let (fp, fm) = (f(&[0.0; 4], h), f(&[0.0; 4], -h));
    for i in 0..4 {
        b[(i, 0)] = (fp[i] - fm[i]) / (2.0 * h);
    }
    Linearization { a, b }
}

/// The Rapier plant's upright linearisation.
pub fn physics_linearization(exp: &CartPoleExperiment) -> Result<Linearization, RobotError> {
    let (x0, u0) = CartPole::upright();
    let plant = physics_cartpole(exp.physics_urdf.clone(), exp.world_options(), &x0)?;
    Ok(physics_jacobians(&plant, &x0, &u0, 1e-2, 1e-1))
}

/// Least-squares slope of log(y) against log(x).
fn log_log_slope(x: &[f64], y: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| **a > 0.0 && **b > 0.0)
        .map(|(a, b)| (a.ln(), b.ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The cart-pole's report section (deterministic: the same every run).
pub fn report() -> Result<ReportSection, RobotError> {
    let sc = CartPoleScenario::default();
    let s = SweepSettings::default();
    let angles: Vec<f64> = (1..=50).map(|a| a as f64).collect();
    let sweep = linearisation_sweep(&sc, &angles, &s)?;
    let strong = CartPoleScenario {
        force_limit: 2.0 * sc.force_limit,
        ..sc.clone()
    };
    let rec_weak = recoverable_angle(&sc, &s, 1.0, 89.0, 0.1)?;
    let rec_strong = recoverable_angle(&strong, &s, 1.0, 89.0, 0.1)?;
    let exp = CartPoleExperiment::build(sc.clone())?;
    let phys = physics_linearization(&exp)?;
    let seed = seed_linearization(&exp);
    let da = (&phys.a - &exp.linear.a).amax();
    let db = (&phys.b - &exp.linear.b).amax();
    let dseed = (&seed.a - &exp.linear.a)
        .amax()
        .max((&seed.b - &exp.linear.b).amax());
    // Fit where the linearisation error dominates the engine's integration floor (the
    // nonlinear model's error, ~0.03%) and the closed loop is far from its limit.
    let small: Vec<&SweepRow> = sweep
        .iter()
        .filter(|r| (10.0..=25.0).contains(&r.angle_deg))
        .collect();
    let slope = log_log_slope(
        &small.iter().map(|r| r.angle_deg).collect::<Vec<_>>(),
        &small.iter().map(|r| r.linear_error).collect::<Vec<_>>(),
    );
    let deg = |v: Option<f64>| {
        v.map(|a| format!("{a:.1}°"))
            .unwrap_or_else(|| "beyond the sweep".into())
    };
    let yn = |b: bool| if b { "yes" } else { "no" };
    let mut md = String::new();
    md.push_str(&format!(
        include_str!("templates/validation_report.md"),
        s.horizon, sc.lqr.q, sc.lqr.r, sc.control_period, sc.force_limit, s.recovery_time
    ));
    md.push_str("| model | error > 5% from | > 10% from | > 25% from | LQR still stabilises the physics at the 10% angle |\n|---|---|---|---|---|\n");
    for (label, pick) in [
        ("linear (upright linearisation)", 0usize),
        ("nonlinear (the course notes §5.2)", 1),
    ] {
        let first = |t: f64| {
            sweep
                .iter()
                .find(|r| {
                    (if pick == 0 {
                        r.linear_error
                    } else {
                        r.model_error
                    }) > t
                })
                .map(|r| r.angle_deg)
        };
        let at10 = first(0.10)
            .and_then(|a| sweep.iter().find(|r| r.angle_deg == a))
            .map(|r| yn(r.physics_recovered))
            .unwrap_or("—");
        md.push_str(&format!(
            "| {label} | {} | {} | {} | {at10} |\n",
            deg(first(0.05)),
            deg(first(0.10)),
            deg(first(0.25))
        ));
    }
    md.push_str(&format!(
            "\nLargest initial angle from which the LQR recovers the physics: {} at {} N, {} at {} N.\n\n",
            deg(rec_weak),
            sc.force_limit,
            deg(rec_strong),
            strong.force_limit
        ));
    md.push_str("Findings:\n\n");
    md.push_str(&format!(
        include_str!("templates/validation_report_2.md"),
        deg(first_angle_exceeding(&sweep, 0.10)),
        slope = slope,
    ));
    let worst_model = largest(
        sweep
            .iter()
            .filter(|r| r.physics_recovered)
            .map(|r| r.model_error),
    );
    md.push_str(&format!(
        include_str!("templates/validation_report_3.md"),
        100.0 * worst_model
    ));
    md.push_str(&format!(
        include_str!("templates/validation_report_4.md"),
        deg(rec_weak),
        sc.force_limit,
        deg(rec_strong)
    ));
    md.push_str(&format!(
        include_str!("templates/validation_report_5.md"),
        da = da,
        db = db,
        dseed = dseed,
    ));
    md.push_str(&sweep_table(&sweep));
    let (robust_md, robust_table) = super::robustness::robustness_section(&sc)?;
    md.push_str(&robust_md);
    let x: Vec<f64> = sweep.iter().map(|r| r.angle_deg).collect();
    let figures = vec![
        Figure::Lines {
            name: "cartpole_error".into(),
            title: "cart-pole: model prediction error vs initial angle".into(),
            x_label: "initial pole angle θ0 (deg)".into(),
            y_label: "max |Δθ| / θ0".into(),
            x: x.clone(),
            series: vec![
                (
                    "linear model".into(),
                    sweep.iter().map(|r| r.linear_error).collect(),
                ),
                (
                    "nonlinear model".into(),
                    sweep.iter().map(|r| r.model_error).collect(),
                ),
            ],
            log_y: true,
            thresholds: vec![
                ("5%".into(), 0.05),
                ("10%".into(), 0.10),
                ("25%".into(), 0.25),
            ],
        },
        Figure::Lines {
            name: "cartpole_recovery".into(),
            title: "cart-pole: recovered under LQR (1 = yes)".into(),
            x_label: "initial pole angle θ0 (deg)".into(),
            y_label: "recovered".into(),
            x: x.clone(),
            series: vec![
                (
                    "physics".into(),
                    sweep
                        .iter()
                        .map(|r| f64::from(u8::from(r.physics_recovered)))
                        .collect(),
                ),
                (
                    "nonlinear model".into(),
                    sweep
                        .iter()
                        .map(|r| 0.97 * f64::from(u8::from(r.model_recovered)))
                        .collect(),
                ),
                (
                    "linear model".into(),
                    sweep
                        .iter()
                        .map(|r| 0.94 * f64::from(u8::from(r.linear_recovered)))
                        .collect(),
                ),
            ],
            log_y: false,
            thresholds: vec![],
        },
    ];
    let cols = |f: &dyn Fn(&SweepRow) -> f64, name: &str| Column {
        name: name.into(),
        values: sweep.iter().map(f).collect(),
    };
    let table = vec![
        cols(&|r| r.angle_deg, "theta0_deg"),
        cols(&|r| r.linear_error, "linear_error"),
        cols(&|r| r.model_error, "model_error"),
        cols(
            &|r| f64::from(u8::from(r.physics_recovered)),
            "physics_recovered",
        ),
        cols(
            &|r| f64::from(u8::from(r.model_recovered)),
            "model_recovered",
        ),
        cols(
            &|r| f64::from(u8::from(r.linear_recovered)),
            "linear_recovered",
        ),
    ];
    Ok(ReportSection {
        title: "Cart-pole".into(),
        markdown: md,
        figures,
        tables: vec![
            ("cartpole_sweep".into(), table),
            ("cartpole_robustness".into(), robust_table),
        ],
    })
}
