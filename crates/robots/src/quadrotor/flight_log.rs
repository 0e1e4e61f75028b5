//! A real multirotor's PX4 flight log (ULog) against the quadrotor's rotor model.
//!
//! A flight log has no replayable twin of its vehicle (any rotor count, unknown airframe),
//! so it is fitted by equation error on what does not depend on the count or the frame:
//! - the thrust curve per rotor over mass, from the body-z specific force the accelerometer
//!   measures, `f = α Σ u_i² + β Σ u_i + d_z w` (m/s²), with `u_i` the motor commands
//!   (`actuator_motors`, 0…1) and `w` the body-z velocity (`vehicle_local_position` turned
//!   into the body frame by `vehicle_attitude`), each command taken `τ` earlier;
//! - the vertical drag per unit mass `d_z` (1/s), in the same fit;
//! - the command latency `τ`: the commands cross-correlated with the specific force for a
//!   first guess, then the `τ` on a 5 ms grid whose linear fit leaves the least residual;
//! - the hover command, where the curve meets `g / n`;
//! - the horizontal drag per unit mass `d_x`, `d_y`, from the body-x and body-y specific
//!   force against the body velocity.
//!
//! Each linear fit reports its intervals `s² (XᵀX)⁻¹` with the t quantile, its correlation
//! and the singular values of its range-scaled regressors; a coefficient whose regressor
//! the flight barely moves (horizontal drag in a hover) is not identifiable from this log.
//! Only the airborne samples count ([`super::flight_samples`]); the first `1 − holdout` of
//! them are fitted and the rest scored. The log is read by the lab's ULog format.

use super::experiment::QuadrotorExperiment;
use super::flight_samples::{command_sums, samples, Samples, AIRBORNE_HEIGHT};
use nalgebra::{DMatrix, DVector};
use twinlab_lab::identify::covariance::{linear_fit, t_quantile, LinearFit};
use twinlab_lab::identify::formats::{LogFit, LogFormat, Topics, Ulog};
use twinlab_lab::identify::log::LogError;
use twinlab_lab::identify::{
    with_values, EquationErrorFit, IdentifyError, Method, Parameter, Report, Settings, SignalScore,
    Trace,
};

/// What the flight-log fit found, and the latency it writes into the twin's calibrated
/// scenario.
pub struct FlightFit {
    /// The report.
    pub report: Report,
    /// The command latency (s), the one figure that maps onto the twin.
    pub latency: f64,
    /// The rotor count the log flies with.
    pub rotors: usize,
    /// The hover command.
    pub hover_command: f64,
}

/// The vertical fit at latency `tau`: with `curved`, `f = α Σu² + β Σu + d_z w`; without,
/// `f = β Σu + d_z w` (α = 0), its coefficients and covariance laid out as the curved
/// fit's (α's row and column NaN).
fn vertical_fit(s: &Samples, idx: &[usize], tau: f64, curved: bool) -> Option<LinearFit> {
    let cols: &[usize] = if curved { &[0, 1, 2] } else { &[1, 2] };
    let x = DMatrix::from_fn(idx.len(), cols.len(), |r, c| {
        let k = idx[r];
        let (s2, s1) = command_sums(s, s.t[k], tau);
        [s2, s1, s.v[k].z][cols[c]]
    });
    // Specific force upward: the accelerometer's −z in FRD.
    let y = DVector::from_iterator(idx.len(), idx.iter().map(|&k| -s.f[k].z));
    let n = s.u.len() as f64;
    let scales: Vec<f64> = cols.iter().map(|c| [n, n, 1.0][*c]).collect();
    let fit = linear_fit(&x, &y, &scales)?;
    if curved {
        return Some(fit);
    }
    let mut c = DVector::zeros(3);
    let mut cov = DMatrix::from_element(3, 3, f64::NAN);
    for (i, a) in cols.iter().enumerate() {
        c[*a] = fit.coefficients[i];
        for (j, b) in cols.iter().enumerate() {
            cov[(*a, *b)] = fit.covariance[(i, j)];
        }
    }
    Some(LinearFit {
        coefficients: c,
        covariance: cov,
        ..fit
    })
}

/// Fits the flight log `log` (module docs), holding out the last `holdout` of the
/// airborne samples.
pub fn identify(log: &Topics, holdout: f64, gravity: f64) -> Result<FlightFit, LogError> {
    let (s, rotors) = samples(log)?;
    let airborne: Vec<usize> = (0..s.t.len()).filter(|&k| s.airborne[k]).collect();
    let flight = |message: String| log.unusable(message);
    if airborne.is_empty() {
        return Err(flight(
            format!("no airborne segment: no sample has `vehicle_land_detected` landed = false, every motor above idle and the vehicle {AIRBORNE_HEIGHT} m above the ground"),
        ));
    }
    let n_fit = ((airborne.len() as f64) * (1.0 - holdout)).round() as usize;
    if n_fit < 12 {
        return Err(flight(format!(
            "{} airborne samples ({} to fit): too few for the thrust curve, drag and latency",
            airborne.len(),
            n_fit
        )));
    }
    let (fit_idx, test_idx) = airborne.split_at(n_fit);
    // Latency: the cross-correlation of Σu with the specific force for a first look, then
    // the grid of 5 ms whose fit leaves the least residual.
    let grid: Vec<f64> = (0..=60).map(|k| 0.005 * k as f64).collect();
    let correlation_at = |tau: f64| {
        let a: Vec<f64> = fit_idx
            .iter()
            .map(|&k| command_sums(&s, s.t[k], tau).1)
            .collect();
        let b: Vec<f64> = fit_idx.iter().map(|&k| -s.f[k].z).collect();
        let (ma, mb) = (
            a.iter().sum::<f64>() / a.len() as f64,
            b.iter().sum::<f64>() / b.len() as f64,
        );
        let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    };
    let cross = grid
        .iter()
        .copied()
        .max_by(|a, b| correlation_at(*a).total_cmp(&correlation_at(*b)))
        .unwrap_or(0.0);
    // The curve's two terms apart only where the flight spans enough commands: where they
    // move together (|correlation| > 0.95) the linear curve is fitted, its slope being
    // what the log gives.
    let trial = vertical_fit(&s, fit_idx, cross, true)
        .ok_or_else(|| flight("the vertical fit has no solution".into()))?;
    let collinearity =
        trial.covariance[(0, 1)] / (trial.covariance[(0, 0)] * trial.covariance[(1, 1)]).sqrt();
    let curved = collinearity.is_nan() || collinearity.abs() <= 0.95;
    let rss_at = |tau: f64| vertical_fit(&s, fit_idx, tau, curved).map_or(f64::INFINITY, |f| f.s2);
    let tau = grid
        .iter()
        .copied()
        .min_by(|a, b| rss_at(*a).total_cmp(&rss_at(*b)))
        .unwrap_or(cross);
    let fit = vertical_fit(&s, fit_idx, tau, curved)
        .ok_or_else(|| flight("the vertical fit has no solution".into()))?;
    let t95 = t_quantile(0.975, fit.dof as f64);
    let n = rotors as f64;
    // Which directions the flight excites: singular values of the regressors scaled to
    // a command and a speed of 1.
    let s_max = fit.singular.first().copied().unwrap_or(0.0);
    let commands: Vec<f64> = fit_idx
        .iter()
        .map(|&k| command_sums(&s, s.t[k], tau).1 / n)
        .collect();
    let (u_lo, u_hi) = commands
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), u| {
            (a.min(*u), b.max(*u))
        });
    let names = [
        ("thrust_curve.quadratic_over_mass", "m/s² per rotor"),
        ("thrust_curve.linear_over_mass", "m/s² per rotor"),
        ("drag.vertical_per_mass", "1/s"),
    ];
    let mut parameters = Vec::new();
    for (c, (name, unit)) in names.iter().enumerate() {
        let value = fit.coefficients[c];
        let se = fit.covariance[(c, c)].max(0.0).sqrt();
        let weak = fit.singular.get(c).is_some_and(|sv| *sv < 1e-3 * s_max);
        let reason = if c == 0 && !curved {
            Some(format!(
                "not identifiable from this log: the mean command spans only {u_lo:.3}–{u_hi:.3}, {}",
                format_args!(
                    "so u² and u move together (correlation {collinearity:.3}); the linear curve's slope is fitted instead"
                )
            ))
        } else if c < 2 && (weak || (t95 * se).is_nan() || t95 * se >= value.abs()) {
            Some(format!(
                "not identifiable from this log: its 95% interval ±{:.3} is not narrower than the value",
                t95 * se
            ))
        } else if c == 2 && value + t95 * se < 0.0 {
            Some(format!(
                "not identified: {value:.3} 1/s, negative beyond its interval, is no drag; the vertical motion in this log is driven by something the rotor model leaves out"
            ))
        } else if c == 2 && t95 * se > value.abs().max(0.05) {
            Some(format!(
                "not identifiable from this log: its 95% interval ±{:.3} 1/s is wider than the value",
                t95 * se
            ))
        } else {
            None
        };
        parameters.push(Parameter {
            key: (*name).into(),
            unit: (*unit).into(),
            nominal: f64::NAN,
            first_guess: None,
            fitted: value,
            std_error: se,
            interval: [value - t95 * se, value + t95 * se],
            bounds: [f64::NEG_INFINITY, f64::INFINITY],
            identifiable: reason.is_none(),
            reason,
        });
    }
    // The hover command: n (α u² + β u) = g.
    let (a, b) = (fit.coefficients[0], fit.coefficients[1]);
    let hover = if a.abs() > 1e-12 {
        (-b + (b * b + 4.0 * a * gravity / n).sqrt()) / (2.0 * a)
    } else {
        gravity / (n * b)
    };
    let airborne_hover: f64 = fit_idx
        .iter()
        .map(|&k| command_sums(&s, s.t[k], tau).1 / n)
        .sum::<f64>()
        / fit_idx.len() as f64;
    // Its standard error by the delta method: from `F(h) = n (α h² + β h) − g = 0`,
    // dh/dα = −h² / F'(h) and dh/dβ = −h / F'(h) with F'(h) = n (2 α h + β) (α's share only
    // where the curve's two terms were fitted apart).
    let slope = n * (2.0 * a * hover + b);
    let gradient = [-n * hover * hover / slope, -n * hover / slope];
    let terms: &[usize] = if curved { &[0, 1] } else { &[1] };
    let variance: f64 = terms
        .iter()
        .flat_map(|&i| terms.iter().map(move |&j| (i, j)))
        .map(|(i, j)| gradient[i] * gradient[j] * fit.covariance[(i, j)])
        .sum();
    let hover_se = variance.max(0.0).sqrt();
    let hover_half = t95 * hover_se;
    let hover_reason = (!(hover.is_finite() && hover_half < hover.abs() && hover_half < 0.5)).then(|| {
        format!("not identifiable from this log: its 95% interval ±{hover_half:.3} is not narrower than the value")
    });
    parameters.push(Parameter {
        key: "hover_command".into(),
        unit: "0…1".into(),
        nominal: airborne_hover,
        first_guess: None,
        fitted: hover,
        std_error: hover_se,
        interval: [hover - hover_half, hover + hover_half],
        bounds: [0.0, 1.0],
        identifiable: hover_reason.is_none(),
        reason: hover_reason,
    });
    parameters.push(Parameter {
        key: "latency".into(),
        unit: "s".into(),
        nominal: cross,
        first_guess: None,
        fitted: tau,
        std_error: f64::NAN,
        interval: [tau - 0.005, tau + 0.005],
        bounds: [0.0, 0.3],
        identifiable: tau > 0.0 && tau < 0.3,
        reason: (!(tau > 0.0 && tau < 0.3)).then(|| {
            "not identifiable from this log: the best latency is at the end of the 0–0.3 s grid"
                .into()
        }),
    });
    // Horizontal drag per unit mass: body-x and body-y specific force against velocity.
    for (axis, name) in [(0usize, "drag.x_per_mass"), (1, "drag.y_per_mass")] {
        let x = DMatrix::from_fn(fit_idx.len(), 1, |r, _| -s.v[fit_idx[r]][axis]);
        let y = DVector::from_iterator(fit_idx.len(), fit_idx.iter().map(|&k| s.f[k][axis]));
        let speeds: Vec<f64> = fit_idx.iter().map(|&k| s.v[k][axis].abs()).collect();
        let top = speeds.iter().copied().fold(0.0, f64::max);
        let lf = linear_fit(&x, &y, &[1.0]);
        let (value, se, dof) = lf.as_ref().map_or((f64::NAN, f64::NAN, 1), |f| {
            (f.coefficients[0], f.covariance[(0, 0)].sqrt(), f.dof)
        });
        let half = t_quantile(0.975, dof as f64) * se;
        let reason = (top < 1.0 || half.is_nan() || half >= value.abs()).then(|| {
            format!(
                "not identifiable from this log: the body moved at most {top:.2} m/s along this axis, and the 95% interval ±{half:.3} 1/s is not narrower than the value"
            )
        });
        parameters.push(Parameter {
            key: name.into(),
            unit: "1/s".into(),
            nominal: f64::NAN,
            first_guess: None,
            fitted: value,
            std_error: se,
            interval: [value - half, value + half],
            bounds: [f64::NEG_INFINITY, f64::INFINITY],
            identifiable: reason.is_none(),
            reason,
        });
    }
    // Held out: the specific force predicted by the fit against a hover model (f = g).
    let predict = |k: usize| {
        let (s2, s1) = command_sums(&s, s.t[k], tau);
        a * s2 + b * s1 + fit.coefficients[2] * s.v[k].z
    };
    let score = |idx: &[usize]| -> (SignalScore, Trace) {
        let logged: Vec<f64> = idx.iter().map(|&k| -s.f[k].z).collect();
        let after: Vec<f64> = idx.iter().map(|&k| predict(k)).collect();
        let before = vec![gravity; idx.len()];
        let mean = logged.iter().sum::<f64>() / logged.len().max(1) as f64;
        let sst: f64 = logged.iter().map(|v| (v - mean).powi(2)).sum();
        let sse = |p: &[f64]| {
            p.iter()
                .zip(&logged)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        };
        let m = logged.len().max(1) as f64;
        (
            SignalScore {
                signal: "specific_force_z".into(),
                unit: "m/s²".into(),
                rmse_before: (sse(&before) / m).sqrt(),
                rmse_after: (sse(&after) / m).sqrt(),
                r2_before: 1.0 - sse(&before) / sst,
                r2_after: 1.0 - sse(&after) / sst,
            },
            Trace {
                signal: "specific_force_z".into(),
                t: idx.iter().map(|&k| s.t[k] - s.t[0]).collect(),
                logged,
                before,
                after,
            },
        )
    };
    let (holdout_score, trace) = if test_idx.is_empty() {
        score(fit_idx)
    } else {
        score(test_idx)
    };
    let p = 3;
    let correlation = (0..p)
        .map(|i| {
            (0..p)
                .map(|j| {
                    fit.covariance[(i, j)]
                        / (fit.covariance[(i, i)] * fit.covariance[(j, j)]).sqrt()
                })
                .collect()
        })
        .collect();
    let report = Report {
        robot: "quadrotor".into(),
        against: format!("a PX4 flight log ({rotors} rotors): equation error of the rotor model"),
        parameters,
        correlation,
        singular_values: fit.singular.clone(),
        residuals: fit_idx.len(),
        dof: fit.dof,
        s2: fit.s2,
        samples: [fit_idx.len(), test_idx.len()],
        method: Method::EquationError(EquationErrorFit {
            description: format!(
                include_str!("templates/flight_log_description.md"),
                fitted = fit_idx.len(),
                held = test_idx.len(),
                grid = grid.len(),
                dof = fit.dof,
            ),
            singular_values_of: "Singular values of the vertical fit's regressors, scaled to one unit of command per rotor and 1 m/s".into(),
            held_out: "Held out (not fitted): the body-z specific force, a hover model (f = g) before and the fit after".into(),
        }),
        holdout: vec![holdout_score],
        traces: vec![trace],
    };
    Ok(FlightFit {
        report,
        latency: tau,
        rotors,
        hover_command: hover,
    })
}

/// The quadrotor's fit of a PX4 flight log: the rotor model's equation error (module docs),
/// of which only the latency maps onto the twin (a flight log's rotor count, mass and
/// thrust curve are its own vehicle's, not this one's).
pub struct Px4FlightFit<'a> {
    /// The experiment whose scenario is calibrated.
    pub experiment: &'a QuadrotorExperiment,
}

impl LogFit for Px4FlightFit<'_> {
    fn format(&self) -> &dyn LogFormat {
        &Ulog
    }
    fn fit(
        &self,
        topics: &Topics,
        scenario: &toml::Value,
        settings: &Settings,
    ) -> Result<(Report, toml::Value), IdentifyError> {
        if !settings.keys.is_empty() {
            return Err(IdentifyError::Settings(
                "--fit: a PX4 flight log fits its own set (thrust curve over mass, hover command, drag per mass, latency); leave --fit out".into(),
            ));
        }
        let gravity = self.experiment.scenario.gravity;
        let fit = identify(topics, settings.holdout, gravity)?;
        let latency_known = fit
            .report
            .parameters
            .iter()
            .any(|p| p.key == "latency" && p.identifiable);
        let calibrated = if latency_known {
            with_values(scenario, &["latency".to_string()], &[fit.latency])?
        } else {
            scenario.clone()
        };
        Ok((fit.report, calibrated))
    }
}
