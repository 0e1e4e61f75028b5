//! The vehicle's section of the validation report: where the kinematic bicycle's no-slip
//! assumption stops holding, as a function of the lateral acceleration.

use super::experiment::{VehicleExperiment, VehicleMetrics};
use super::scenario::VehicleScenario;
use twinlab_lab::metrics::largest;
use twinlab_lab::outputs::{Column, Figure, ReportSection};
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;

/// The validation grid: speeds × steering angles.
pub const SPEEDS: [f64; 6] = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0];
/// Steering angles of the grid (rad).
pub const STEERS: [f64; 4] = [0.1, 0.2, 0.35, 0.5];

/// The vehicle's report section.
pub fn report() -> Result<ReportSection, RobotError> {
    let base = VehicleScenario::default();
    let mut grid = Vec::new();
    for &steer in &STEERS {
        for &speed in &SPEEDS {
            let sc = VehicleScenario {
                speed,
                steer,
                ..base.clone()
            };
            let metrics = VehicleExperiment::build(sc)?.run_metrics()?;
            grid.push((speed, steer, metrics));
        }
    }
    let mut by_lat: Vec<&(f64, f64, VehicleMetrics)> = grid.iter().collect();
    by_lat.sort_by(|a, b| {
        a.2.predicted_lateral_acceleration
            .total_cmp(&b.2.predicted_lateral_acceleration)
    });
    let first = |t: f64| {
        by_lat
            .iter()
            .find(|g| g.2.curvature_error > t)
            .map(|g| g.2.predicted_lateral_acceleration)
    };
    let below = |t: f64| {
        by_lat
            .iter()
            .filter(|g| g.2.curvature_error <= t)
            .map(|g| g.2.predicted_lateral_acceleration)
            .fold(0.0, f64::max)
    };
    let acc = |v: Option<f64>| {
        v.map(|a| format!("{a:.2} m/s²"))
            .unwrap_or_else(|| "not reached".into())
    };
    let mu_g = base.friction * 9.81;
    let mut md = format!(
        include_str!("templates/validation_report.md"),
        base.friction,
        SPEEDS = SPEEDS,
        STEERS = STEERS,
        mu_g = mu_g,
    );
    for t in [0.05, 0.10, 0.25] {
        md.push_str(&format!(
            "| {:.0}% | {} | {:.2} m/s² |\n",
            100.0 * t,
            acc(first(t)),
            below(t)
        ));
    }
    md.push_str("\n| v (m/s) | φ (rad) | predicted a (m/s²) | reached a (m/s²) | speed reached (m/s) | curvature error |\n|---|---|---|---|---|---|\n");
    for g in &by_lat {
        md.push_str(&format!(
            "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2}% |\n",
            g.0,
            g.1,
            g.2.predicted_lateral_acceleration,
            g.2.lateral_acceleration,
            g.2.physics_speed,
            100.0 * g.2.curvature_error
        ));
    }
    // Below half the friction limit, the worst error at each steering angle.
    let per_steer: Vec<String> = STEERS
        .iter()
        .map(|&phi| {
            let worst = largest(
                grid.iter()
                    .filter(|g| g.1 == phi && g.2.predicted_lateral_acceleration < 0.5 * mu_g)
                    .map(|g| g.2.curvature_error),
            );
            format!("{:.2}% at φ = {phi}", 100.0 * worst)
        })
        .collect();
    // Refine where the 10% line is crossed at φ = 0.35 rad: bisection on the speed.
    let phi = 0.35;
    let pass = grid
        .iter()
        .filter(|g| g.1 == phi && g.2.curvature_error <= 0.10)
        .map(|g| g.0)
        .fold(f64::NAN, f64::max);
    let fail = grid
        .iter()
        .filter(|g| g.1 == phi && g.2.curvature_error > 0.10)
        .map(|g| g.0)
        .fold(f64::NAN, f64::min);
    let crossing = if pass.is_finite() && fail.is_finite() && pass < fail {
        let (mut lo, mut hi) = (pass, fail);
        for _ in 0..6 {
            let mid = 0.5 * (lo + hi);
            let sc = VehicleScenario {
                speed: mid,
                steer: phi,
                ..base.clone()
            };
            let m = VehicleExperiment::build(sc).and_then(|e| e.run_metrics())?;
            if m.curvature_error > 0.10 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let v = 0.5 * (lo + hi);
        Some((
            v,
            v * v * phi.tan() / VehicleExperiment::build(base.clone())?.geometry.wheelbase,
        ))
    } else {
        None
    };
    let crossing_text = match crossing {
            Some((v, a)) => format!("at φ = {phi} rad the 10% line is crossed at v ≈ {v:.2} m/s, a ≈ {a:.2} m/s² = {:.2} μg (bisection to {:.3} m/s)", a / mu_g, (fail - pass) / 64.0),
            None => "the 10% line is not crossed at φ = 0.35 rad in this grid".into(),
        };
    md.push_str(&format!(
        include_str!("templates/validation_report_2.md"),
        per_steer.join(", "),
        crossing_text = crossing_text,
    ));
    let mut series = Vec::new();
    for &steer in &STEERS {
        let pts: Vec<&(f64, f64, VehicleMetrics)> = grid.iter().filter(|g| g.1 == steer).collect();
        series.push((
            format!("φ = {steer} rad"),
            pts.iter()
                .map(|g| (g.2.predicted_lateral_acceleration, g.2.curvature_error))
                .collect::<Vec<_>>(),
        ));
    }
    // One x axis shared by all series: predicted lateral acceleration, sorted.
    let xs: Vec<f64> = by_lat
        .iter()
        .map(|g| g.2.predicted_lateral_acceleration)
        .collect();
    let lines: Vec<(String, Vec<f64>)> = series
        .into_iter()
        .map(|(label, pts)| {
            let y = xs
                .iter()
                .map(|x| {
                    pts.iter()
                        .find(|p| p.0 == *x)
                        .map(|p| p.1)
                        .unwrap_or(f64::NAN)
                })
                .collect();
            (label, y)
        })
        .collect();
    let figures = vec![Figure::Lines {
        name: "vehicle_error".into(),
        title: "vehicle: kinematic-model curvature error vs lateral acceleration".into(),
        x_label: "predicted lateral acceleration v² tan φ / L (m/s²)".into(),
        y_label: "|Δκ| / κ".into(),
        x: xs,
        series: lines,
        log_y: true,
        thresholds: vec![
            ("5%".into(), 0.05),
            ("10%".into(), 0.10),
            ("25%".into(), 0.25),
        ],
    }];
    let col = |f: &dyn Fn(&(f64, f64, VehicleMetrics)) -> f64, n: &str| Column {
        name: n.into(),
        values: grid.iter().map(f).collect(),
    };
    let table = vec![
        col(&|g| g.0, "speed"),
        col(&|g| g.1, "steer"),
        col(
            &|g| g.2.predicted_lateral_acceleration,
            "predicted_lateral_acceleration",
        ),
        col(&|g| g.2.lateral_acceleration, "lateral_acceleration"),
        col(&|g| g.2.physics_speed, "physics_speed"),
        col(&|g| g.2.physics_curvature, "physics_curvature"),
        col(&|g| g.2.model_curvature, "model_curvature"),
        col(&|g| g.2.curvature_error, "curvature_error"),
    ];
    let (robust_md, robust_table) = super::robustness::robustness_section(&base)?;
    Ok(ReportSection {
        title: "Vehicle".into(),
        markdown: md + &robust_md,
        figures,
        tables: vec![
            ("vehicle_sweep".into(), table),
            ("vehicle_robustness".into(), robust_table),
        ],
    })
}
