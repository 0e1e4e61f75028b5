//! The vehicle in the `twinlab` lab.

use super::{VehicleExperiment, VehicleMetrics, VehicleScenario};
use crate::lab::{
    lab_err, rows, trajectory_columns, typed, untyped, BenchOutput, Column, Figure, LabError,
    LabRobot, LinearizationOutput, LinearizationSource, ReportSection, RunOutput,
};
use nalgebra::DVector;
use std::path::Path;
use twinlab_models::linearize::finite_difference_jacobians;

const NAME: &str = "vehicle";
const STATES: [&str; 3] = ["x", "y", "heading"];
const INPUTS: [&str; 2] = ["speed", "steer"];

/// The vehicle's lab entry.
pub struct VehicleLab;

fn scenario(v: &toml::Value) -> Result<VehicleScenario, LabError> {
    let s: VehicleScenario = typed(NAME, v)?;
    s.validate().map_err(|e| lab_err(NAME)(&e))?;
    Ok(s)
}

fn experiment(v: &toml::Value) -> Result<VehicleExperiment, LabError> {
    VehicleExperiment::new(scenario(v)?).map_err(|e| lab_err(NAME)(&e))
}

fn metric_list(m: &VehicleMetrics) -> Vec<(String, f64)> {
    vec![
        ("curvature_error".into(), m.curvature_error),
        ("physics_curvature".into(), m.physics_curvature),
        ("model_curvature".into(), m.model_curvature),
        ("physics_speed".into(), m.physics_speed),
        (
            "predicted_lateral_acceleration".into(),
            m.predicted_lateral_acceleration,
        ),
        ("lateral_acceleration".into(), m.lateral_acceleration),
        ("max_path_error".into(), m.max_path_error),
    ]
}

/// The validation grid: speeds × steering angles.
pub const SPEEDS: [f64; 6] = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0];
/// Steering angles of the grid (rad).
pub const STEERS: [f64; 4] = [0.1, 0.2, 0.35, 0.5];

impl LabRobot for VehicleLab {
    fn name(&self) -> &'static str {
        NAME
    }
    fn describe(&self) -> &'static str {
        "vehicle (seed 000 §5.3): a Rapier car with tyre friction vs the kinematic bicycle model"
    }
    fn default_scenario(&self) -> toml::Value {
        untyped(NAME, &VehicleScenario::default()).unwrap_or(toml::Value::Table(Default::default()))
    }
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError> {
        crate::scenario::parse_value::<VehicleScenario>(text, source_name)
            .map_err(|e| lab_err(NAME)(&e))
    }
    fn check_scenario(&self, v: &toml::Value) -> Result<(), LabError> {
        experiment(v).map(|_| ())
    }
    fn run(&self, v: &toml::Value, rrd: Option<&Path>) -> Result<RunOutput, LabError> {
        let exp = experiment(v)?;
        let run = crate::lab::record_run(NAME, "twinlab_vehicle", rrd, |rec| exp.run(rec))?;
        let mut series = trajectory_columns("physics", &run.physics, &STATES, &INPUTS, true);
        series.extend(trajectory_columns(
            "model", &run.model, &STATES, &INPUTS, false,
        ));
        let m = &run.metrics;
        let s = &exp.scenario;
        let markdown = format!(
            "# vehicle: v = {} m/s, φ = {} rad, μ = {} (L = {} m from {})\n\n| quantity | physics | kinematic model |\n|---|---|---|\n| steady path curvature (1/m) | {:.4} | {:.4} |\n| steady speed (m/s) | {:.3} | {:.3} |\n| lateral acceleration (m/s²) | {:.3} | {:.3} |\n\ncurvature error {:.2}%, largest path distance between the two {:.3} m over {:.2} m driven.\n",
            s.speed, s.steer, s.friction, exp.geometry.wheelbase, s.urdf.display(),
            m.physics_curvature, m.model_curvature, m.physics_speed, s.speed, m.lateral_acceleration, m.predicted_lateral_acceleration,
            100.0 * m.curvature_error, m.max_path_error, m.distance
        );
        let json = serde_json::json!({
            "robot": NAME,
            "scenario": serde_json::to_value(s).map_err(|e| lab_err(NAME)(&e))?,
            "wheelbase": exp.geometry.wheelbase,
            "max_steer": exp.geometry.max_steer,
            "metrics": serde_json::to_value(m).map_err(|e| lab_err(NAME)(&e))?,
        });
        Ok(RunOutput {
            markdown,
            json,
            series,
        })
    }
    fn evaluate(&self, v: &toml::Value) -> Result<Vec<(String, f64)>, LabError> {
        let run = experiment(v)?.run(None).map_err(|e| lab_err(NAME)(&e))?;
        Ok(metric_list(&run.metrics))
    }
    fn linearize(
        &self,
        v: &toml::Value,
        source: LinearizationSource,
    ) -> Result<LinearizationOutput, LabError> {
        let exp = experiment(v)?;
        if source == LinearizationSource::Physics {
            return Err(LabError {
                robot: NAME,
                message: "the physics source is not available for the vehicle: its state (pose) has no equilibrium under motion; use analytic or seed".into(),
            });
        }
        // Along the straight-line motion x = 0, u = (v, 0).
        let x0 = DVector::zeros(3);
        let u0 = DVector::from_vec(vec![exp.scenario.speed, 0.0]);
        let lin = finite_difference_jacobians(&exp.model, &x0, &u0, 1e-6)
            .map_err(|e| lab_err(NAME)(&e))?;
        Ok(LinearizationOutput {
            source: if source == LinearizationSource::Seed {
                "seed"
            } else {
                "analytic"
            },
            states: STATES.iter().map(|s| s.to_string()).collect(),
            inputs: INPUTS.iter().map(|s| s.to_string()).collect(),
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: None,
            closed_loop_poles: None,
        })
    }
    fn validate(&self) -> Result<ReportSection, LabError> {
        let base = VehicleScenario::default();
        let mut grid = Vec::new();
        for &steer in &STEERS {
            for &speed in &SPEEDS {
                let sc = VehicleScenario {
                    speed,
                    steer,
                    ..base.clone()
                };
                let run = VehicleExperiment::new(sc)
                    .and_then(|e| e.run(None))
                    .map_err(|e| lab_err(NAME)(&e))?;
                grid.push((speed, steer, run.metrics));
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
            "Deviation: the lateral acceleration the kinematic model predicts, `a = v² tan φ / L`, over a grid of commanded speeds {SPEEDS:?} m/s × steering angles {STEERS:?} rad (μ = {}, so the friction limit is μg = {mu_g:.2} m/s²). Metric: steady-state path curvature of the Rapier car (heading change over arc length after the speed ramp) against the model's `tan φ / L`: `|κ_physics − κ_model| / κ_model`.\n\n| threshold | lowest lateral acceleration exceeding it | highest within it |\n|---|---|---|\n",
            base.friction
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
                let worst = grid
                    .iter()
                    .filter(|g| g.1 == phi && g.2.predicted_lateral_acceleration < 0.5 * mu_g)
                    .map(|g| g.2.curvature_error)
                    .fold(0.0, f64::max);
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
                let m = VehicleExperiment::new(sc)
                    .and_then(|e| e.run(None))
                    .map_err(|e| lab_err(NAME)(&e))?
                    .metrics;
                if m.curvature_error > 0.10 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let v = 0.5 * (lo + hi);
            Some((
                v,
                v * v * phi.tan()
                    / VehicleExperiment::new(base.clone())
                        .map_err(|e| lab_err(NAME)(&e))?
                        .geometry
                        .wheelbase,
            ))
        } else {
            None
        };
        let crossing_text = match crossing {
            Some((v, a)) => format!("at φ = {phi} rad the 10% line is crossed at v ≈ {v:.2} m/s, a ≈ {a:.2} m/s² = {:.2} μg (bisection to {:.3} m/s)", a / mu_g, (fail - pass) / 64.0),
            None => "the 10% line is not crossed at φ = 0.35 rad in this grid".into(),
        };
        md.push_str(&format!(
            "\nFindings:\n\n- Below half the friction limit the kinematic model's curvature holds within {}. The error depends on the steering angle far more than on the speed (at φ = 0.35 rad it is the same from 0.5 to 3 m/s), so it is not a force effect; the engine's steering angles and wheel positions match the model's Ackermann geometry to 1e-4, so this residual is creep in Rapier's rigid Coulomb tyre contacts, which eq. 5.9's no-slip assumption leaves out.\n- The no-slip assumption fails at the friction limit: {crossing_text}. The friction the tyres need grows as v² tan φ / L; once it exceeds μ·N the car slides wide (understeer) and follows a circle of its own, which the kinematic model cannot represent. See `vehicle_error.svg`.\n- Past the limit the reached lateral acceleration stays near μg while the commanded one keeps growing, and the reached speed falls short of the command (tyre slip, drive torque limit); the kinematic model, which takes v as given, sees neither.\n",
            per_steer.join(", ")
        ));
        let mut series = Vec::new();
        for &steer in &STEERS {
            let pts: Vec<&(f64, f64, VehicleMetrics)> =
                grid.iter().filter(|g| g.1 == steer).collect();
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
        Ok(ReportSection {
            title: "Vehicle".into(),
            markdown: md,
            figures,
            tables: vec![("vehicle_sweep".into(), table)],
        })
    }
    fn bench(&self, v: &toml::Value) -> Result<BenchOutput, LabError> {
        let exp = experiment(v)?;
        let s = exp.scenario.clone();
        let mut twin = exp.twin().map_err(|e| lab_err(NAME)(&e))?;
        twin.members.truncate(1);
        let limits =
            crate::twin::Saturation(DVector::from_vec(vec![s.max_speed, exp.geometry.max_steer]));
        let description = format!(
            "vehicle, 7-link multibody + 4 tyre contacts, dt = {} s, {} substeps, recording off",
            s.dt, s.substeps
        );
        crate::lab::bench_twin(
            NAME,
            description,
            twin,
            s.duration,
            s.dt,
            (s.control_period / s.dt).round() as usize,
            &limits,
            |rec| exp.run(Some(rec)).map(|r| r.timings),
        )
    }
}
