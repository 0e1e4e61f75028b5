//! Where the quadrotor's linearisations stop holding: open-loop runs of the Rapier plant at
//! hover thrust from perturbed states, beside the 12-state hover linearisation and the
//! planar drone of the course notes (both its nonlinear equations and its hover A, B).
//!
//! Error metric (stated once, used everywhere): over a horizon `T`, the largest distance
//! between the model's and the physics' positions divided by the largest displacement of
//! the physics from its start, `e_p = max‖p_model − p_phys‖ / max‖p_phys − p_phys(0)‖`, and
//! the same for the Euler angles, `e_att`; the model "holds" while `max(e_p, e_att) ≤ 10%`.

use super::experiment::QuadrotorExperiment;
use super::linear::{closed_form, hover_state, hover_thrust, physics_at};
use super::params::{DragSection, QuadrotorConfig};
use super::scenario::{MissionKind, QuadInitial, QuadrotorScenario};
use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use serde::Serialize;
use twinlab_control::lqr::zoh;
use twinlab_lab::metrics::largest;
use twinlab_lab::outputs::{Column, Figure, ReportSection};
use twinlab_lab::twin::Plant;
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;
use twinlab_models::drone2d::PlanarDrone;
use twinlab_models::integrate::rk4_step;

/// One sweep point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The swept value.
    pub value: f64,
    /// Relative position error `e_p`.
    pub position_error: f64,
    /// Relative attitude error `e_att`.
    pub attitude_error: f64,
}

impl SweepPoint {
    /// `max(e_p, e_att)`.
    pub fn error(&self) -> f64 {
        self.position_error.max(self.attitude_error)
    }
}

/// The first swept value where the error exceeds `threshold`, interpolated linearly
/// between grid points; `None` if it never does.
pub fn crossing(points: &[SweepPoint], threshold: f64) -> Option<f64> {
    let i = points.iter().position(|p| p.error() > threshold)?;
    if i == 0 {
        return Some(points[0].value);
    }
    let (a, b) = (points[i - 1], points[i]);
    let s = (threshold - a.error()) / (b.error() - a.error());
    Some(a.value + s * (b.value - a.value))
}

/// Displacements below this (0.1 mm, 0.1 mrad) are not counted as motion: the denominator
/// of the relative error never falls under it, so f32 noise on a quantity that does not
/// move does not read as a 100% error.
const MOTION_FLOOR: f64 = 1e-4;

fn relative(model: &[Vector3<f64>], phys: &[Vector3<f64>]) -> f64 {
    let start = phys[0];
    let scale = phys.iter().map(|p| (p - start).norm()).fold(0.0, f64::max);
    let err = largest(model.iter().zip(phys).map(|(a, b)| (a - b).norm()));
    err / scale.max(MOTION_FLOOR)
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// Open loop at hover thrust for `horizon` seconds from the 12-state `x0` (physics step
/// `dt`): the physics against the 12-state hover linearisation (exact discretisation).
pub fn hover_linearisation_error(
    exp: &QuadrotorExperiment,
    x0: &DVector<f64>,
    dt: f64,
    horizon: f64,
) -> Result<SweepPoint, RobotError> {
    let mixer = exp.mixer();
    let lin = closed_form(&exp.body, &mixer);
    let (ad, _) = zoh(&lin.a, &lin.b, dt);
    let f0 = [hover_thrust(&exp.body); 4];
    let mut plant = physics_at(exp, x0, f0, dt, &exp.config)?;
    let mut x_lin = hover_state(&plant.state());
    let n = (horizon / dt).round() as usize;
    let (mut pm, mut pp, mut am, mut ap) = (vec![], vec![], vec![], vec![]);
    for k in 0..=n {
        if k > 0 {
            plant.step();
            x_lin = &ad * x_lin;
        }
        let xp = hover_state(&plant.state());
        pm.push(Vector3::new(x_lin[0], x_lin[1], x_lin[2]));
        pp.push(Vector3::new(xp[0], xp[1], xp[2]));
        am.push(Vector3::new(x_lin[6], x_lin[7], x_lin[8]));
        // Unwrap the physics' angles next to the linear model's (no ±π jumps).
        let near = |a: f64, r: f64| r + wrap(a - r);
        ap.push(Vector3::new(
            near(xp[6], x_lin[6]),
            near(xp[7], x_lin[7]),
            near(xp[8], x_lin[8]),
        ));
    }
    Ok(SweepPoint {
        value: 0.0,
        position_error: relative(&pm, &pp),
        attitude_error: relative(&am, &ap),
    })
}

/// A named sweep of the 12-state hover linearisation.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// What is swept, with its unit.
    pub name: String,
    /// The points.
    pub points: Vec<SweepPoint>,
    /// Where `max(e_p, e_att)` first exceeds 10%.
    pub crossing_10: Option<f64>,
}

/// The four sweeps of validation 2 (horizon 1 s): roll tilt, tilt in both planes, speed
/// along x at a 0.05 rad roll, and roll-plus-yaw rate — physics step 1 ms — plus the
/// physics step size at a 0.02 rad roll with 0.02 rad/s roll and yaw rates.
pub fn hover_sweeps(exp: &QuadrotorExperiment) -> Result<Vec<Sweep>, RobotError> {
    let base = || {
        // At the origin (no ground here) f32 positions are finest.
        DVector::zeros(12)
    };
    let grid = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
            .collect()
    };
    type Setter = fn(&mut DVector<f64>, f64);
    let cases: [(&str, Vec<f64>, Setter); 4] = [
        ("roll tilt (rad)", grid(0.01, 1.2, 16), |x, v| x[6] = v),
        ("roll = pitch tilt (rad)", grid(0.01, 1.0, 16), |x, v| {
            x[6] = v;
            x[7] = v
        }),
        (
            "speed along x at 0.05 rad roll (m/s)",
            grid(0.1, 20.0, 12),
            |x, v| {
                x[3] = v;
                x[6] = 0.05
            },
        ),
        (
            "roll rate = yaw rate (rad/s)",
            grid(0.05, 10.0, 16),
            |x, v| {
                x[9] = v;
                x[11] = v
            },
        ),
    ];
    // One sweep: the error at each value, from the start state and physics step it sets.
    let sweep = |name: &str,
                 values: Vec<f64>,
                 start: &dyn Fn(f64) -> (DVector<f64>, f64)|
     -> Result<Sweep, RobotError> {
        let mut points = Vec::new();
        for v in values {
            let (x, dt) = start(v);
            let p = hover_linearisation_error(exp, &x, dt, 1.0)?;
            points.push(SweepPoint { value: v, ..p });
        }
        Ok(Sweep {
            name: name.into(),
            crossing_10: crossing(&points, 0.1),
            points,
        })
    };
    let mut out = Vec::new();
    for (name, values, set) in cases {
        out.push(sweep(name, values, &|v| {
            let mut x = base();
            set(&mut x, v);
            (x, 1e-3)
        })?);
    }
    out.push(sweep(
        "physics step (s) at 0.02 rad roll, 0.02 rad/s roll and yaw rates",
        vec![2.5e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2],
        &|dt| {
            let mut x = base();
            x[6] = 0.02;
            x[9] = 0.02;
            x[11] = 0.02;
            (x, dt)
        },
    )?);
    Ok(out)
}

/// The sidecar with every rotor-drag effect off (D, k_h, A, B): the seed's planar drone has
/// none.
pub fn without_rotor_drag(config: &QuadrotorConfig) -> QuadrotorConfig {
    let mut c = config.clone();
    c.drag = DragSection {
        d: [0.0; 3],
        kh: 0.0,
        torque_a: [0.0; 2],
        torque_b: [0.0; 3],
    };
    c
}

/// The planar drone of the course notes with the quadrotor's parameters, in the x–z plane: mass,
/// `I = Jy`, arm = the rotors' x offset; `F2` = the front pair (rotors 1, 2, +x),
/// `F1` = the back pair (rotors 3, 4).
pub fn planar_drone(exp: &QuadrotorExperiment) -> PlanarDrone {
    PlanarDrone {
        mass: exp.body.mass,
        inertia: exp.body.inertia[1],
        arm: std::f64::consts::FRAC_1_SQRT_2 * exp.mixer().arm,
        gravity: exp.body.gravity,
    }
}

/// The planar state `[x, y = z, θ = −pitch, ẋ, ż, −ω_y]` of a 12-state vector.
pub fn planar_state(x12: &DVector<f64>) -> DVector<f64> {
    DVector::from_vec(vec![x12[0], x12[2], -x12[7], x12[3], x12[5], -x12[10]])
}

/// Rotor thrusts for planar inputs `[u1, u2]`: each pair shares its side's thrust.
pub fn rotor_thrusts(drone: &PlanarDrone, u: [f64; 2]) -> [f64; 4] {
    let f2 = 0.5 * (u[0] + u[1] / drone.arm);
    let f1 = 0.5 * (u[0] - u[1] / drone.arm);
    [f2 / 2.0, f2 / 2.0, f1 / 2.0, f1 / 2.0]
}

/// The physics in the plane against the planar model.
#[derive(Clone, Debug, Serialize)]
pub struct PlanarComparison {
    /// Largest |Δx|, |Δz| (m) and |Δθ| (rad) between the planar equations (RK4) and the
    /// physics.
    pub max_error: [f64; 3],
    /// Largest out-of-plane excursion of the physics: |y| (m), |roll|, |yaw| (rad).
    pub out_of_plane: [f64; 3],
}

/// Flies the physics (rotor drag off: the seed's drone has none) and the planar equations
/// (5.18–5.30, RK4 at the same step) under the same planar input history `u(t)` for
/// `horizon` seconds from `x0` (12 states in the plane).
pub fn planar_replay(
    exp: &QuadrotorExperiment,
    x0: &DVector<f64>,
    u: impl Fn(f64) -> [f64; 2],
    dt: f64,
    horizon: f64,
) -> Result<PlanarComparison, RobotError> {
    let drone = planar_drone(exp);
    let cfg = without_rotor_drag(&exp.config);
    let mut plant = physics_at(exp, x0, rotor_thrusts(&drone, u(0.0)), dt, &cfg)?;
    let mut xm = planar_state(&hover_state(&plant.state()));
    let n = (horizon / dt).round() as usize;
    let mut out = PlanarComparison {
        max_error: [0.0; 3],
        out_of_plane: [0.0; 3],
    };
    for k in 0..n {
        let uk = u(k as f64 * dt);
        plant.set_motor_thrusts(rotor_thrusts(&drone, uk));
        plant.step();
        xm = rk4_step(&drone, &xm, &DVector::from_vec(uk.to_vec()), dt)?;
        let x12 = hover_state(&plant.state());
        let xp = planar_state(&x12);
        for (i, j) in [0, 1, 2].into_iter().enumerate() {
            out.max_error[i] = out.max_error[i].max((xm[j] - xp[j]).abs());
        }
        for (i, j) in [1, 6, 8].into_iter().enumerate() {
            out.out_of_plane[i] = out.out_of_plane[i].max((x12[j] - x0[j]).abs());
        }
    }
    Ok(out)
}

/// Tilt sweep of the planar drone's hover linearisation (5.47–5.48) against the planar
/// physics (rotor drag off) at hover thrust, horizon 1 s: the metric of this module on
/// `(x, z)` and θ.
pub fn planar_tilt_sweep(exp: &QuadrotorExperiment) -> Result<Sweep, RobotError> {
    let drone = planar_drone(exp);
    let lin = drone.hover_linearization();
    let dt = 1e-3;
    let (ad, _) = zoh(&lin.a, &lin.b, dt);
    let cfg = without_rotor_drag(&exp.config);
    let hover = [drone.mass * drone.gravity, 0.0];
    let mut points = Vec::new();
    for k in 0..16 {
        let tilt = 0.01 * 120f64.powf(k as f64 / 15.0);
        let mut x0 = DVector::zeros(12);
        x0[7] = -tilt;
        let mut plant = physics_at(exp, &x0, rotor_thrusts(&drone, hover), dt, &cfg)?;
        let mut xl = planar_state(&hover_state(&plant.state()));
        let (mut pm, mut pp, mut am, mut ap) = (vec![], vec![], vec![], vec![]);
        for step in 0..=1000 {
            if step > 0 {
                plant.step();
                xl = &ad * xl;
            }
            let xp = planar_state(&hover_state(&plant.state()));
            pm.push(Vector3::new(xl[0], xl[1], 0.0));
            pp.push(Vector3::new(xp[0], xp[1], 0.0));
            am.push(Vector3::new(xl[2], 0.0, 0.0));
            ap.push(Vector3::new(xp[2], 0.0, 0.0));
        }
        points.push(SweepPoint {
            value: tilt,
            position_error: relative(&pm, &pp),
            attitude_error: relative(&am, &ap),
        });
    }
    Ok(Sweep {
        name: "planar drone: tilt θ (rad)".into(),
        crossing_10: crossing(&points, 0.1),
        points,
    })
}

// ---- the report section ----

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
    let mut md = String::from(include_str!("templates/validation_sweep_markdown.md"));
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

/// The seed of the report's random initial states when none is given.
pub const RECOVERY_SEED: u64 = 2026;

/// The quadrotor's report section; `seed` replaces both of its seeds (the sensor noise's,
/// the random initial states').
pub fn report(seed: Option<u64>) -> Result<ReportSection, RobotError> {
    let mut base = QuadrotorScenario::default();
    if let Some(s) = seed {
        base.seed = s;
    }
    let recovery_seed = seed.unwrap_or(RECOVERY_SEED);
    let with = QuadrotorExperiment::build(base.clone())?.run_metrics()?.1;
    let without = QuadrotorExperiment::build(QuadrotorScenario {
        drag_compensation: false,
        ..base.clone()
    })?
    .run_metrics()?
    .1;
    // A hover of `duration` seconds from the base scenario as `edit` changes it.
    let hover = |duration: f64, edit: &dyn Fn(&mut QuadrotorScenario)| {
        let mut sc = QuadrotorScenario {
            mission: MissionKind::Hover,
            duration,
            ..base.clone()
        };
        edit(&mut sc);
        let exp = QuadrotorExperiment::build(sc)?;
        let (run, metrics) = exp.run_metrics()?;
        Ok::<_, RobotError>((exp, run, metrics))
    };
    let tail = |comp: bool| -> Result<f64, RobotError> {
        let (exp, run, _) = hover(60.0, &|sc| sc.battery_compensation = comp)?;
        Ok(exp.late_altitude_rms(&run))
    };
    let (bat_with, bat_without) = (tail(true)?, tail(false)?);
    let starts = random_initial_states(10, recovery_seed);
    let mut finals = Vec::new();
    for init in &starts {
        let (exp, run, _) = hover(8.0, &|sc| sc.initial = init.clone())?;
        let physics = run.physics();
        let x = physics
            .x
            .last()
            .cloned()
            .unwrap_or_else(|| DVector::zeros(13));
        let r = physics
            .t
            .last()
            .map(|&t| exp.mission.sample(t).p)
            .unwrap_or_default();
        finals.push((nalgebra::Vector3::new(x[0], x[1], x[2]) - r).norm());
    }
    let worst = largest(finals.iter().copied());
    let exp = QuadrotorExperiment::build(base.clone())?;
    let mut sweeps = hover_sweeps(&exp)?;
    sweeps.push(planar_tilt_sweep(&exp)?);
    let mut md = sweep_markdown(&sweeps);
    let noise = |on: bool| hover(10.0, &|sc| sc.sensor_noise = on).map(|r| r.2.rms_position_error);
    let s = &exp.config.sensor;
    md.push_str(&format!(
            "\nSensor ({} m, {} m/s, {} rad, {} rad/s, seed {}): 10 s hover RMS position error {:.2e} m with noise, {:.2e} m on the true state.\n",
            s.position, s.velocity, s.attitude, s.rate, base.seed, noise(true)?, noise(false)?
        ));
    let wp = QuadrotorExperiment::build(QuadrotorScenario {
        mission: MissionKind::Waypoints,
        ..base.clone()
    })?;
    let wp_run = wp.run_metrics()?.1;
    let f = &wp_run.feasibility;
    md.push_str(&format!(
        include_str!("templates/validation_report.md"),
        wp.scenario.waypoints.len(),
        wp.scenario.waypoint_speed,
        f.max_speed,
        f.thrust_range[0],
        f.thrust_range[1],
        wp.feasibility_limits().thrust[0],
        wp.feasibility_limits().thrust[1],
        f.max_roll_pitch_rate,
        wp.scenario.max_roll_pitch_rate,
        match f.first_violation {
            None => "feasible".to_string(),
            Some((t, w)) => format!("infeasible from t = {t:.2} s ({w})"),
        },
        wp_run.rms_position_error
    ));
    md.push_str(&format!(
        include_str!("templates/validation_report_2.md"),
        with.max_reference_speed,
        QuadrotorExperiment::build(base.clone())?.config.drag.d,
        with.rms_position_error,
        without.rms_position_error,
        bat_with,
        bat_without,
        worst,
        if with.rms_position_error < without.rms_position_error {
            "reduces"
        } else {
            "does not reduce"
        },
        recovery_seed = recovery_seed,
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
    let (robust_md, robust_table) = super::robustness::robustness_section(&base)?;
    let md = md + &robust_md;
    Ok(ReportSection {
        title: "Quadrotor".into(),
        markdown: md,
        figures,
        tables: {
            let mut t = vec![
                ("quadrotor_robustness".into(), robust_table),
                (
                    "quadrotor_recovery".into(),
                    vec![Column {
                        name: "final_position_error".into(),
                        values: finals,
                    }],
                ),
            ];
            for (i, s) in sweeps.iter().enumerate() {
                t.push((
                    format!("quadrotor_sweep_{i}"),
                    Column::table(
                        &s.points,
                        &[
                            ("value", &|p| p.value),
                            ("position_error", &|p| p.position_error),
                            ("attitude_error", &|p| p.attitude_error),
                        ],
                    ),
                ));
            }
            t
        },
    })
}
