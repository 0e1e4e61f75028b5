//! The quadrotor's equation-error first guess for the keys that enter its translational
//! dynamics linearly: the physics' thrust scale and its rotor-drag scales (`d` and `k_h`).
//!
//! In the body frame the specific force is (eqs. 8, 13 of the rotor-drag model)
//!
//! `Rᵀ (a + g e_z) = e_z (s T / m + k_h v_h²) − D Rᵀ v`,
//!
//! with `T` the rotors' summed thrust as the drive produces it (the logged commands through
//! the latency, the first-order motors and the battery's ratio at the logged voltage), `s`
//! the thrust scale, `m` the physics' mass and `D = diag(d_x, d_y, d_z)`. Over one control
//! period `[t_k, t_{k+1}]` the mean acceleration is exactly `(v_{k+1} − v_k) / Δ` and the
//! drive's mean thrust is computed at the physics step, so the per-axis regressions
//!
//! - body z: `f_z − k_h v_h² = (s / m) T − d_z v_z` (with `k_h` among the keys asked,
//!   `f_z = (s / m) T − d_z v_z + k_h v_h²`),
//! - body x: `f_x = −d_x v_x`, body y: `f_y = −d_y v_y`,
//!
//! are linear in `s / m`, `d_x`, `d_y`, `d_z`, `k_h` (attitude and velocity taken at the period's
//! middle). Least squares on them gives the thrust scale at the scenario's mass and each
//! drag scale (and `k_h`'s) against the configuration's coefficient. The replay fit then refines all the
//! keys together; this only sets where it starts.

use super::experiment::QuadrotorExperiment;
use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use twinlab_lab::identify::log::Log;

/// The thrust-scale and drag-scale keys the guess can give.
const THRUST: &str = "physics.thrust_scale";
const KH: &str = "physics.kh_scale";
const DRAG: [&str; 3] = [
    "physics.drag_scale[0]",
    "physics.drag_scale[1]",
    "physics.drag_scale[2]",
];

/// The rotors' summed thrust (N) the drive produces, averaged over each control period of
/// the log: the commands delayed by the latency, through the motors' first-order lag at the
/// physics step, divided by the battery's ratio at the logged voltage.
fn mean_thrusts(exp: &QuadrotorExperiment, log: &Log, steps: usize) -> Vec<f64> {
    let s = &exp.scenario;
    let cfg = exp.physics_config();
    let lag = 1.0 - (-s.dt / cfg.motor.time_constant).exp();
    let delay = (s.latency / s.dt).round() as usize;
    let command = |step: usize| -> f64 {
        let k = (step.saturating_sub(delay) / steps).min(log.len() - 1);
        log.u[k].iter().sum()
    };
    let mut thrust = command(0);
    (0..log.len() - 1)
        .map(|k| {
            let ratio = cfg.battery.ratio_at(log.x[k][13]);
            let mut sum = 0.0;
            for j in 0..steps {
                thrust += (command(k * steps + j) - thrust) * lag;
                sum += thrust / ratio;
            }
            sum / steps as f64
        })
        .collect()
}

/// Least squares `X c ≈ y`: each coefficient that the log determines to within a tenth of
/// itself (its standard error `√(s² (XᵀX)⁻¹)` below `0.1 |c|`), else none for it. A
/// regressor the log hardly moves (sideways speed in a hover) gives no guess, and the fit
/// starts that key from the scenario's value, where the identifiability check finds it.
fn solve(x: DMatrix<f64>, y: DVector<f64>) -> Vec<Option<f64>> {
    let (n, p) = x.shape();
    let none = vec![None; p];
    if n <= p {
        return none;
    }
    let xtx = x.transpose() * &x;
    let Some(inverse) = xtx.try_inverse() else {
        return none;
    };
    let c = &inverse * x.transpose() * &y;
    let residual = &y - &x * &c;
    let s2 = residual.norm_squared() / (n - p) as f64;
    (0..p)
        .map(|i| {
            let se = (s2 * inverse[(i, i)]).max(0.0).sqrt();
            (c[i].is_finite() && se < 0.1 * c[i].abs()).then_some(c[i])
        })
        .collect()
}

/// First guesses for those of `keys` the regressions above give (module docs), for a log
/// sampled every `steps` physics steps; none when the log lacks a velocity, attitude or
/// voltage.
pub fn first_guess(
    exp: &QuadrotorExperiment,
    log: &Log,
    steps: usize,
    keys: &[&str],
) -> Vec<(String, f64)> {
    let wanted = |k: &str| keys.contains(&k);
    if !(wanted(THRUST) || wanted(KH) || DRAG.iter().any(|k| wanted(k))) || log.len() < 10 {
        return Vec::new();
    }
    // Velocity (3–5), attitude (6–9) and voltage (13) must all be measured.
    if !(3..=9)
        .chain([13])
        .all(|i| log.measured.get(i) == Some(&true))
    {
        return Vec::new();
    }
    let Ok((mass, _, _)) = super::params::composite_body(&exp.physics_urdf, super::plants::BASE)
    else {
        return Vec::new();
    };
    let cfg = exp.physics_config();
    let g = exp.scenario.gravity;
    let thrusts = mean_thrusts(exp, log, steps.max(1));
    let n = thrusts.len();
    let quat =
        |x: &DVector<f64>| UnitQuaternion::from_quaternion(Quaternion::new(x[6], x[7], x[8], x[9]));
    let velocity = |x: &DVector<f64>| Vector3::new(x[3], x[4], x[5]);
    // With `k_h` asked, its term is a third regressor; otherwise the scenario's is taken off.
    let fit_kh = wanted(KH);
    let (mut fz, mut xz) = (
        DVector::zeros(n),
        DMatrix::zeros(n, 2 + usize::from(fit_kh)),
    );
    let (mut fx, mut vx) = (DVector::zeros(n), DMatrix::zeros(n, 1));
    let (mut fy, mut vy) = (DVector::zeros(n), DMatrix::zeros(n, 1));
    for k in 0..n {
        let dt = log.t[k + 1] - log.t[k];
        let (a, b) = (&log.x[k], &log.x[k + 1]);
        let accel = (velocity(b) - velocity(a)) / dt;
        let q = quat(a).nlerp(&quat(b), 0.5);
        let v_body = q.inverse() * ((velocity(a) + velocity(b)) / 2.0);
        let f = q.inverse() * (accel + Vector3::new(0.0, 0.0, g));
        let vh = v_body.x + v_body.y;
        xz[(k, 0)] = thrusts[k];
        xz[(k, 1)] = -v_body.z;
        if fit_kh {
            fz[k] = f.z;
            xz[(k, 2)] = vh * vh;
        } else {
            fz[k] = f.z - cfg.drag.kh * vh * vh;
        }
        fx[k] = f.x;
        vx[(k, 0)] = -v_body.x;
        fy[k] = f.y;
        vy[(k, 0)] = -v_body.y;
    }
    let mut out = Vec::new();
    let vertical = solve(xz, fz);
    if let (true, Some(thrust_over_mass)) = (wanted(THRUST), vertical[0]) {
        out.push((THRUST.to_string(), thrust_over_mass * mass));
    }
    if let (true, Some(kh), true) = (
        fit_kh,
        vertical.get(2).copied().flatten(),
        exp.config.drag.kh > 0.0,
    ) {
        out.push((KH.to_string(), kh / exp.config.drag.kh));
    }
    let drags = [solve(vx, fx)[0], solve(vy, fy)[0], vertical[1]];
    for ((key, d), nominal) in DRAG.iter().zip(drags).zip(exp.config.drag.d) {
        if let (true, Some(d), true) = (wanted(key), d, nominal > 0.0) {
            out.push((key.to_string(), d / nominal));
        }
    }
    out
}
