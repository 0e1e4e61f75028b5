//! The quadrotor in the `twinlab` lab (partial: run, evaluate, analytic linearisation,
//! tracking and recovery report, bench).

use super::experiment::{MissionKind, QuadInitial, QuadrotorExperiment, QuadrotorScenario, STATES};
use super::linear::{HOVER_STATES, ROTOR_INPUTS};
use super::validation::{hover_sweeps, planar_tilt_sweep, Sweep};
use crate::lab::{
    lab_err, rows, trajectory_columns, typed, untyped, BenchOutput, Column, Figure, LabError,
    LabRobot, LinearizationOutput, LinearizationSource, ReportSection, RunOutput,
};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use std::path::Path;

const NAME: &str = "quadrotor";
const INPUTS: [&str; 4] = ["thrust_1", "thrust_2", "thrust_3", "thrust_4"];

/// The quadrotor's lab entry.
pub struct QuadrotorLab;

fn scenario(v: &toml::Value) -> Result<QuadrotorScenario, LabError> {
    typed(NAME, v)
}

fn experiment(v: &toml::Value) -> Result<QuadrotorExperiment, LabError> {
    QuadrotorExperiment::new(scenario(v)?).map_err(|e| lab_err(NAME)(&e))
}

/// The seeded random initial states of the recovery check: tilt up to 60°, speed up to
/// 3 m/s, body rates up to 1 rad/s.
pub fn random_initial_states(n: usize, seed: u64) -> Vec<QuadInitial> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let tilt = rng.random_range(0.0..60f64.to_radians());
            let dir = rng.random_range(0.0..std::f64::consts::TAU);
            let speed = rng.random_range(0.0..3.0);
            let (a, b) = (
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(-1.0f64..1.0).acos(),
            );
            QuadInitial {
                offset: [0.0; 3],
                rpy: [
                    tilt * dir.cos(),
                    tilt * dir.sin(),
                    rng.random_range(-1.0..1.0),
                ],
                velocity: [
                    speed * b.sin() * a.cos(),
                    speed * b.sin() * a.sin(),
                    speed * b.cos(),
                ],
                body_rates: [
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ],
            }
        })
        .collect()
}

/// The sweeps as a markdown table: where each linearisation passes 10%.
fn sweep_markdown(sweeps: &[Sweep]) -> String {
    let mut md = String::from(
        "Where the linearisations stop holding (open loop at hover thrust, 1 s; error = largest model − physics distance over the largest physics displacement, positions and Euler angles; figures `quadrotor_sweep_*`):\n\n| sweep | error at the smallest value | 10% crossed at |\n|---|---|---|\n",
    );
    for s in sweeps {
        let first = s.points.first().map(|p| p.error()).unwrap_or(f64::NAN);
        let crossing = s
            .crossing_10
            .map(|c| format!("{c:.3}"))
            .unwrap_or_else(|| "not within the sweep".into());
        md.push_str(&format!(
            "| {} | {:.2}% | {} |\n",
            s.name,
            100.0 * first,
            crossing
        ));
    }
    md
}

impl LabRobot for QuadrotorLab {
    fn name(&self) -> &'static str {
        NAME
    }
    fn describe(&self) -> &'static str {
        "quadrotor (seed 002): the RPG cascade on a Rapier rigid body with motor dynamics, κ(f) and rotor drag "
    }
    fn default_scenario(&self) -> toml::Value {
        untyped(NAME, &QuadrotorScenario::default())
            .unwrap_or(toml::Value::Table(Default::default()))
    }
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError> {
        crate::scenario::parse_value::<QuadrotorScenario>(text, source_name)
            .map_err(|e| lab_err(NAME)(&e))
    }
    fn check_scenario(&self, v: &toml::Value) -> Result<(), LabError> {
        experiment(v).map(|_| ())
    }
    fn run(&self, v: &toml::Value, rrd: Option<&Path>) -> Result<RunOutput, LabError> {
        let exp = experiment(v)?;
        let run = crate::lab::record_run(NAME, "twinlab_quadrotor", rrd, |rec| exp.run(rec))?;
        let m = &run.metrics;
        let markdown = format!(
            "# quadrotor: {:?}, drag compensation {}\n\n| quantity | value |\n|---|---|\n| largest reference speed | {:.2} m/s |\n| RMS position error (physics) | {:.4} m |\n| largest position error | {:.4} m |\n| RMS model − physics position | {:.4} m |\n| ticks with yaw given up / thrust shifted / clipped | {} / {} / {} |\n\nreference feasibility (eqs. 67–84): speed ≤ {:.2} m/s, collective thrust {:.2}–{:.2} m/s², roll/pitch rate ≤ {:.2} rad/s: {}\n\nbody-rate LQR gain (from the CARE on eq. 60): {:?}\n",
            exp.scenario.mission, exp.scenario.drag_compensation, m.max_reference_speed, m.rms_position_error, m.max_position_error, m.rms_model_vs_physics,
            m.saturation_counts[0], m.saturation_counts[1], m.saturation_counts[2],
            m.feasibility.max_speed, m.feasibility.thrust_range[0], m.feasibility.thrust_range[1], m.feasibility.max_roll_pitch_rate,
            match m.feasibility.first_violation { None => "feasible".to_string(), Some((t, w)) => format!("infeasible from t = {t:.2} s ({w})") },
            m.body_rate_gain.iter().map(|r| r.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>()).collect::<Vec<_>>()
        );
        let mut series = trajectory_columns("physics", &run.physics, &STATES, &INPUTS, true);
        series.extend(trajectory_columns(
            "model", &run.model, &STATES, &INPUTS, false,
        ));
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            series.push(Column {
                name: format!("reference.{axis}"),
                values: run.reference.iter().map(|r| r[i]).collect(),
            });
        }
        let json = serde_json::json!({
            "robot": NAME,
            "scenario": serde_json::to_value(&exp.scenario).map_err(|e| lab_err(NAME)(&e))?,
            "mass": exp.body.mass, "inertia": exp.body.inertia,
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
            ("rms_position_error".into(), m.rms_position_error),
            ("max_position_error".into(), m.max_position_error),
            ("rms_model_vs_physics".into(), m.rms_model_vs_physics),
        ])
    }
    fn linearize(
        &self,
        v: &toml::Value,
        source: LinearizationSource,
    ) -> Result<LinearizationOutput, LabError> {
        let exp = experiment(v)?;
        let mixer = exp.mixer();
        let (name, lin) = match source {
            LinearizationSource::Analytic => (
                "analytic",
                super::linear::analytic(&exp.body, &mixer).map_err(|e| lab_err(NAME)(&e))?,
            ),
            LinearizationSource::Seed => ("seed", super::linear::closed_form(&exp.body, &mixer)),
            LinearizationSource::Physics => (
                "physics",
                super::linear::physics(&exp, exp.scenario.dt, 1e-3, 1e-2)
                    .map_err(|e| lab_err(NAME)(&e))?,
            ),
        };
        Ok(LinearizationOutput {
            source: name,
            states: HOVER_STATES.iter().map(|s| s.to_string()).collect(),
            inputs: ROTOR_INPUTS.iter().map(|s| s.to_string()).collect(),
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: None,
            closed_loop_poles: None,
        })
    }
    fn validate(&self) -> Result<ReportSection, LabError> {
        let base = QuadrotorScenario::default();
        let with = QuadrotorExperiment::new(base.clone())
            .and_then(|e| e.run(None))
            .map_err(|e| lab_err(NAME)(&e))?
            .metrics;
        let without = QuadrotorExperiment::new(QuadrotorScenario {
            drag_compensation: false,
            ..base.clone()
        })
        .and_then(|e| e.run(None))
        .map_err(|e| lab_err(NAME)(&e))?
        .metrics;
        let tail = |comp: bool| -> Result<f64, LabError> {
            let sc = QuadrotorScenario {
                mission: MissionKind::Hover,
                duration: 60.0,
                battery_compensation: comp,
                ..base.clone()
            };
            let r = QuadrotorExperiment::new(sc)
                .and_then(|e| e.run(None))
                .map_err(|e| lab_err(NAME)(&e))?;
            let n = r.physics.x.len();
            let e: Vec<f64> = r.physics.x[n / 2..]
                .iter()
                .zip(&r.reference[n / 2..])
                .map(|(x, p)| x[2] - p.z)
                .collect();
            Ok((e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt())
        };
        let (bat_with, bat_without) = (tail(true)?, tail(false)?);
        let starts = random_initial_states(10, 2026);
        let mut finals = Vec::new();
        for init in &starts {
            let sc = QuadrotorScenario {
                mission: MissionKind::Hover,
                duration: 8.0,
                initial: init.clone(),
                ..base.clone()
            };
            let run = QuadrotorExperiment::new(sc)
                .and_then(|e| e.run(None))
                .map_err(|e| lab_err(NAME)(&e))?;
            let x = run
                .physics
                .x
                .last()
                .cloned()
                .unwrap_or_else(|| DVector::zeros(13));
            let r = run.reference.last().copied().unwrap_or_default();
            finals.push((nalgebra::Vector3::new(x[0], x[1], x[2]) - r).norm());
        }
        let worst = finals.iter().copied().fold(0.0, f64::max);
        let exp = QuadrotorExperiment::new(base.clone()).map_err(|e| lab_err(NAME)(&e))?;
        let mut sweeps = hover_sweeps(&exp).map_err(|e| lab_err(NAME)(&e))?;
        sweeps.push(planar_tilt_sweep(&exp).map_err(|e| lab_err(NAME)(&e))?);
        let mut md = sweep_markdown(&sweeps);
        let noise = |on: bool| -> Result<f64, LabError> {
            let sc = QuadrotorScenario {
                mission: MissionKind::Hover,
                duration: 10.0,
                sensor_noise: on,
                ..base.clone()
            };
            QuadrotorExperiment::new(sc)
                .and_then(|e| e.run(None))
                .map(|r| r.metrics.rms_position_error)
                .map_err(|e| lab_err(NAME)(&e))
        };
        let s = &exp.config.sensor;
        md.push_str(&format!(
            "\nSensor ({} m, {} m/s, {} rad, {} rad/s, seed {}): 10 s hover RMS position error {:.2e} m with noise, {:.2e} m on the true state.\n",
            s.position, s.velocity, s.attitude, s.rate, s.seed, noise(true)?, noise(false)?
        ));
        let wp = QuadrotorExperiment::new(QuadrotorScenario {
            mission: MissionKind::Waypoints,
            ..base.clone()
        })
        .map_err(|e| lab_err(NAME)(&e))?;
        let wp_run = wp.run(None).map_err(|e| lab_err(NAME)(&e))?.metrics;
        let f = &wp_run.feasibility;
        md.push_str(&format!(
            "\nMinimum-snap path through {} waypoints at {} m/s mean: largest speed {:.2} m/s, collective thrust {:.2}–{:.2} m/s² (limits {:.2}–{:.2}), roll/pitch rate up to {:.2} rad/s (eq. 84; limit {}), {}; RMS position error {:.3} m.\n\n",
            wp.scenario.waypoints.len(), wp.scenario.waypoint_speed, f.max_speed, f.thrust_range[0], f.thrust_range[1],
            wp.feasibility_limits().thrust[0], wp.feasibility_limits().thrust[1], f.max_roll_pitch_rate,
            wp.scenario.max_roll_pitch_rate,
            match f.first_violation { None => "feasible".to_string(), Some((t, w)) => format!("infeasible from t = {t:.2} s ({w})") },
            wp_run.rms_position_error
        ));
        md.push_str(&format!(
            "Figure-eight (largest reference speed {:.1} m/s, rotor drag D = diag{:?}): RMS position error {:.3} m with rotor-drag compensation, {:.3} m without.\n\n60 s hover with the battery sagging from 12.6 V to 11.1 V: altitude RMS error over the last 30 s {:.1e} m with battery compensation (eq. 65), {:.1e} m without.\n\nRecovery to hover from 10 seeded random states (tilt ≤ 60°, speed ≤ 3 m/s, rates ≤ 1 rad/s, seed 2026): largest final position error after 8 s {:.2e} m.\n\nFindings:\n\n- Compensating rotor drag in the reference inputs and the thrust (eqs. 14–46, 49, 54) {} the tracking error on the fast figure-eight: the uncompensated cascade treats the drag −R D Rᵀ v as an unknown disturbance its PD feedback must reject.\n",
            with.max_reference_speed, QuadrotorExperiment::new(base.clone()).map_err(|e| lab_err(NAME)(&e))?.config.drag.d, with.rms_position_error, without.rms_position_error, bat_with, bat_without, worst,
            if with.rms_position_error < without.rms_position_error { "reduces" } else { "does not reduce" }
        ));
        let mut figures: Vec<Figure> = sweeps
            .iter()
            .enumerate()
            .map(|(i, s)| Figure::Lines {
                name: format!("quadrotor_sweep_{i}"),
                title: format!("quadrotor linearisation error vs {}", s.name),
                x_label: s.name.clone(),
                y_label: "relative error over 1 s".into(),
                x: s.points.iter().map(|p| p.value).collect(),
                series: vec![
                    (
                        "position e_p".into(),
                        s.points.iter().map(|p| p.position_error).collect(),
                    ),
                    (
                        "attitude e_att".into(),
                        s.points.iter().map(|p| p.attitude_error).collect(),
                    ),
                ],
                log_y: true,
                thresholds: vec![("10%".into(), 0.1)],
            })
            .collect();
        figures.push(Figure::Lines {
            name: "quadrotor_recovery".into(),
            title: "quadrotor: final position error after recovery".into(),
            x_label: "random initial state".into(),
            y_label: "|p − p_ref| at 8 s (m)".into(),
            x: (1..=finals.len()).map(|k| k as f64).collect(),
            series: vec![("physics".into(), finals.clone())],
            log_y: true,
            thresholds: vec![],
        });
        Ok(ReportSection {
            title: "Quadrotor".into(),
            markdown: md,
            figures,
            tables: {
                let mut t = vec![(
                    "quadrotor_recovery".into(),
                    vec![Column {
                        name: "final_position_error".into(),
                        values: finals,
                    }],
                )];
                for (i, s) in sweeps.iter().enumerate() {
                    t.push((
                        format!("quadrotor_sweep_{i}"),
                        vec![
                            Column {
                                name: "value".into(),
                                values: s.points.iter().map(|p| p.value).collect(),
                            },
                            Column {
                                name: "position_error".into(),
                                values: s.points.iter().map(|p| p.position_error).collect(),
                            },
                            Column {
                                name: "attitude_error".into(),
                                values: s.points.iter().map(|p| p.attitude_error).collect(),
                            },
                        ],
                    ));
                }
                t
            },
        })
    }
    fn bench(&self, v: &toml::Value) -> Result<BenchOutput, LabError> {
        let exp = experiment(v)?;
        let s = &exp.scenario;
        let twin = crate::twin::Twin {
            members: vec![crate::twin::Member {
                label: "physics".into(),
                plant: Box::new(exp.physics().map_err(|e| lab_err(NAME)(&e))?),
                controller: exp.controller().map_err(|e| lab_err(NAME)(&e))?,
                trajectory: Default::default(),
            }],
            state_names: STATES.iter().map(|s| s.to_string()).collect(),
            divergence_bound: 1e4,
            keep_history: true,
        };
        let limits =
            crate::twin::Saturation(DVector::from_element(4, exp.config.rotor.thrust_limits[1]));
        let description = format!(
            "quadrotor, physics {} Hz + RPG cascade {} Hz, recording off",
            (1.0 / s.dt).round(),
            (1.0 / s.control_period).round()
        );
        crate::lab::bench_twin(
            NAME,
            description,
            twin,
            exp.duration(),
            s.dt,
            (s.control_period / s.dt).round() as usize,
            &limits,
            |rec| exp.run(Some(rec)).map(|r| r.timings),
        )
    }
}
