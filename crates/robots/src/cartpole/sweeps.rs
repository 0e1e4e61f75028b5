//! Where the linearisation stops holding: a sweep of the initial pole angle.
//!
//! For each initial angle θ0 the physics, the nonlinear model and the linear model each
//! run closed-loop under the same LQR and the same force limit. The prediction error of a
//! model is `max_t |θ_model(t) − θ_physics(t)| / max(|θ0|, 0.01 rad)` over the first
//! `horizon` seconds: the largest pole-angle difference relative to the initial deviation
//! (with a floor, so that θ0 = 0 gives a finite number). A plant
//! "recovers" when, by the end of `recovery_time`, |θ| < 0.01 rad and |p| < 0.05 m, having
//! never tipped past |θ| = π/2 nor left the rail.

use super::experiment::CartPoleExperiment;
use super::scenario::{CartPoleScenario, ControllerKind};
use serde::Serialize;
use twinlab_lab::metrics::{max_abs_difference, peak_abs};
use twinlab_lab::twin::{Role, Trajectory, TwinError};
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;

/// How the sweep is run.
#[derive(Clone, Debug, Serialize)]
pub struct SweepSettings {
    /// Window over which model errors are measured (s).
    pub horizon: f64,
    /// Run length for the recovery verdict (s).
    pub recovery_time: f64,
    /// Half-length of the usable rail (m).
    pub rail_limit: f64,
}

impl Default for SweepSettings {
    fn default() -> Self {
        Self {
            horizon: 3.0,
            recovery_time: 10.0,
            rail_limit: 4.8,
        }
    }
}

/// One initial angle of the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// Initial pole angle (degrees).
    pub angle_deg: f64,
    /// Linear model's relative pole-angle error against the physics.
    pub linear_error: f64,
    /// Nonlinear model's relative pole-angle error against the physics.
    pub model_error: f64,
    /// The physics recovered.
    pub physics_recovered: bool,
    /// The nonlinear model recovered.
    pub model_recovered: bool,
    /// The linear model recovered.
    pub linear_recovered: bool,
}

impl SweepRow {
    /// The row as named figures of merit (recovery as 1 or 0), the columns of a sweep.
    pub fn metrics(&self) -> Vec<(String, f64)> {
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        vec![
            ("physics_recovered".into(), b(self.physics_recovered)),
            ("model_recovered".into(), b(self.model_recovered)),
            ("linear_recovered".into(), b(self.linear_recovered)),
            ("linear_error".into(), self.linear_error),
            ("model_error".into(), self.model_error),
        ]
    }
}

fn run_one(exp: &CartPoleExperiment, which: Role) -> Result<(Trajectory, bool), RobotError> {
    let mut twin = exp.twin_of(&[which])?;
    let diverged = match exp.run_twin(&mut twin) {
        Ok(_) => false,
        Err(TwinError::Diverged { .. }) => true,
        Err(e) => return Err(e.into()),
    };
    let traj = twin.members.pop().map(|m| m.trajectory).unwrap_or_default();
    Ok((traj, diverged))
}

fn recovered(t: &Trajectory, diverged: bool, s: &SweepSettings) -> bool {
    let (Some(last), false) = (t.x.last(), diverged) else {
        return false;
    };
    last[1].abs() < 0.01
        && last[0].abs() < 0.05
        && peak_abs(&t.component(1)) < std::f64::consts::FRAC_PI_2
        && peak_abs(&t.component(0)) < s.rail_limit
}

fn scenario_at(base: &CartPoleScenario, angle_deg: f64, s: &SweepSettings) -> CartPoleScenario {
    let mut sc = base.clone();
    sc.controller = ControllerKind::Lqr;
    sc.initial.theta = angle_deg.to_radians();
    sc.duration = s.recovery_time;
    sc
}

/// The smallest initial angle the relative error divides by (rad, 0.57°): below it the
/// error is the largest pole-angle difference over 0.01 rad, so a sweep through θ0 = 0
/// (e.g. over initial rates) gives finite, comparable numbers.
pub const ANGLE_FLOOR: f64 = 0.01;

fn relative_error(
    model: &Trajectory,
    diverged: bool,
    physics: &Trajectory,
    n: usize,
    theta0: f64,
) -> f64 {
    if diverged && model.t.len() < n {
        // The model left every bound before the horizon: its prediction error has no
        // finite value (the metric's note says so in a sweep's manifest).
        return f64::NAN;
    }
    let n = n.min(model.t.len()).min(physics.t.len());
    max_abs_difference(&model.component(1)[..n], &physics.component(1)[..n])
        / theta0.abs().max(ANGLE_FLOOR)
}

/// Runs the three plants from the scenario's initial state, each for `recovery_time`
/// under the scenario's controller, and compares them over `horizon`. The relative error
/// divides by |θ0|, or by [`ANGLE_FLOOR`] when |θ0| is smaller.
pub fn evaluate(sc: &CartPoleScenario, s: &SweepSettings) -> Result<SweepRow, RobotError> {
    let mut sc = sc.clone();
    sc.duration = s.recovery_time;
    let exp = CartPoleExperiment::build(sc)?;
    let (phys, phys_div) = run_one(&exp, Role::Physics)?;
    let (model, model_div) = run_one(&exp, super::experiment::MODEL)?;
    let (lin, lin_div) = run_one(&exp, Role::Linear)?;
    let n = (s.horizon / exp.scenario.control_period).round() as usize + 1;
    let theta0 = exp.scenario.initial.theta;
    Ok(SweepRow {
        angle_deg: exp.scenario.initial.theta.to_degrees(),
        linear_error: relative_error(&lin, lin_div, &phys, n, theta0),
        model_error: relative_error(&model, model_div, &phys, n, theta0),
        physics_recovered: recovered(&phys, phys_div, s),
        model_recovered: recovered(&model, model_div, s),
        linear_recovered: recovered(&lin, lin_div, s),
    })
}

/// Runs the three plants under the LQR from each initial angle.
pub fn linearisation_sweep(
    base: &CartPoleScenario,
    angles_deg: &[f64],
    s: &SweepSettings,
) -> Result<Vec<SweepRow>, RobotError> {
    angles_deg
        .iter()
        .map(|&angle| evaluate(&scenario_at(base, angle, s), s))
        .collect()
}

/// Whether the LQR brings the physics back from `angle_deg`.
pub fn physics_recovers(
    base: &CartPoleScenario,
    angle_deg: f64,
    s: &SweepSettings,
) -> Result<bool, RobotError> {
    let exp = CartPoleExperiment::build(scenario_at(base, angle_deg, s))?;
    let (t, d) = run_one(&exp, Role::Physics)?;
    Ok(recovered(&t, d, s))
}

/// The largest initial angle (degrees) from which the physics recovers, with every smaller
/// angle on a `step_deg` grid recovering too, refined by bisection to `resolution_deg`.
/// `None` if even `step_deg` fails; `Some(max_deg)` if nothing up to `max_deg` fails.
pub fn recoverable_angle(
    base: &CartPoleScenario,
    s: &SweepSettings,
    step_deg: f64,
    max_deg: f64,
    resolution_deg: f64,
) -> Result<Option<f64>, RobotError> {
    let mut good = 0.0;
    let mut angle = step_deg;
    while angle <= max_deg + 1e-9 {
        if !physics_recovers(base, angle, s)? {
            break;
        }
        good = angle;
        angle += step_deg;
    }
    if good == 0.0 {
        return Ok(None);
    }
    if angle > max_deg + 1e-9 {
        return Ok(Some(good));
    }
    let (mut lo, mut hi) = (good, angle);
    while hi - lo > resolution_deg {
        let mid = 0.5 * (lo + hi);
        if physics_recovers(base, mid, s)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(lo))
}

/// The sweep as a Markdown table.
pub fn sweep_table(rows: &[SweepRow]) -> String {
    let mut out = String::from("| θ0 (deg) | linear-model error | nonlinear-model error | physics recovers | model recovers | linear recovers |\n|---|---|---|---|---|---|\n");
    let yn = |b: bool| if b { "yes" } else { "no" };
    for r in rows {
        out.push_str(&format!(
            "| {:.1} | {:.2}% | {:.2}% | {} | {} | {} |\n",
            r.angle_deg,
            100.0 * r.linear_error,
            100.0 * r.model_error,
            yn(r.physics_recovered),
            yn(r.model_recovered),
            yn(r.linear_recovered)
        ));
    }
    out
}

/// The first angle of the sweep whose linear-model error exceeds `threshold` (a fraction).
pub fn first_angle_exceeding(rows: &[SweepRow], threshold: f64) -> Option<f64> {
    rows.iter()
        .find(|r| r.linear_error > threshold)
        .map(|r| r.angle_deg)
}
