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
//! Only the airborne samples count (`vehicle_land_detected.landed` false, every command
//! above idle); the first `1 − holdout` of them are fitted and the rest scored.
//!
//! The parser is `px4-ulog`, the PX4 project's own (one dependency, `byteorder`): ULog
//! topics come back as flattened fields (`control[0]`, `accelerometer_m_s2[2]`).

use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use px4_ulog::full_parser::{read_file, SomeVec};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use twinlab_lab::identify::{stats, Parameter, Report, SignalScore, Trace};

/// Why a flight log cannot be fitted.
#[derive(Debug, thiserror::Error)]
pub enum FlightLogError {
    /// Not a readable ULog.
    #[error("{path}: not a readable ULog: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// A topic or field is missing.
    #[error("{path}: no topic `{topic}`{field} ({why})")]
    Missing {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The field, as ` field `x``, or empty.
        field: String,
        /// What it is for.
        why: String,
    },
    /// No airborne samples, or too few.
    #[error("{path}: {message}")]
    Flight {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// One topic's fields as f64 series, by flattened name.
struct Topic {
    fields: HashMap<String, Vec<f64>>,
}

fn as_f64(v: &SomeVec) -> Vec<f64> {
    match v {
        SomeVec::Int8(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt8(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Int16(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt16(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Int32(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt32(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Int64(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::UInt64(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Float(x) => x.iter().map(|a| *a as f64).collect(),
        SomeVec::Double(x) => x.clone(),
        SomeVec::Bool(x) => x.iter().map(|a| f64::from(u8::from(*a))).collect(),
        SomeVec::Char(x) => x.iter().map(|a| *a as u32 as f64).collect(),
    }
}

struct FlightLog {
    path: PathBuf,
    topics: HashMap<String, Topic>,
}

impl FlightLog {
    fn read(path: &Path) -> Result<Self, FlightLogError> {
        let read = |message: String| FlightLogError::Read {
            path: path.to_path_buf(),
            message,
        };
        let text = path
            .to_str()
            .ok_or_else(|| read("the path is not UTF-8".into()))?;
        let header = std::fs::read(path).map_err(|e| read(e.to_string()))?;
        // "ULog" then 0x01 0x12 0x35: the file magic.
        if header.len() < 16 || &header[..7] != b"ULog\x01\x12\x35" {
            return Err(read(
                "the file does not start with the ULog magic bytes".into(),
            ));
        }
        // The parser panics on some malformed files; a bad log must be an error.
        let parsed = std::panic::catch_unwind(|| read_file(text))
            .map_err(|_| read("the parser failed on a malformed message".into()))?
            .map_err(|e| read(e.to_string()))?;
        let topics = parsed
            .messages
            .into_iter()
            .filter_map(|(name, instances)| {
                // The first instance of each topic (multi-id 0 where there are several).
                let mut ids: Vec<_> = instances.into_iter().collect();
                ids.sort_by_key(|(id, _)| format!("{id:?}"));
                let (_, fields) = ids.into_iter().next()?;
                let fields = fields.iter().map(|(k, v)| (k.clone(), as_f64(v))).collect();
                Some((name, Topic { fields }))
            })
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            topics,
        })
    }

    fn field(&self, topic: &str, field: &str, why: &str) -> Result<&[f64], FlightLogError> {
        let missing = |f: &str| FlightLogError::Missing {
            path: self.path.clone(),
            topic: topic.into(),
            field: f.into(),
            why: why.into(),
        };
        let t = self.topics.get(topic).ok_or_else(|| missing(""))?;
        t.fields
            .get(field)
            .map(|v| v.as_slice())
            .ok_or_else(|| missing(&format!(" field `{field}`")))
    }

    /// A topic's timestamps (s).
    fn times(&self, topic: &str, why: &str) -> Result<Vec<f64>, FlightLogError> {
        Ok(self
            .field(topic, "timestamp", why)?
            .iter()
            .map(|t| t * 1e-6)
            .collect())
    }
}

/// How far above the ground (m) a sample must be to count as airborne: clear of the
/// ground reaction a take-off and a landing add to the specific force.
const AIRBORNE_HEIGHT: f64 = 0.3;

/// Linear interpolation of `(t, v)` at `at` (held at the ends).
fn interpolate(t: &[f64], v: &[f64], at: f64) -> f64 {
    match t.partition_point(|x| *x < at) {
        0 => v[0],
        k if k >= t.len() => v[t.len() - 1],
        k => {
            let w = (at - t[k - 1]) / (t[k] - t[k - 1]);
            v[k - 1] + w * (v[k] - v[k - 1])
        }
    }
}

/// The mean of `(t, v)` over `[a, b)` (the value at the midpoint when no sample falls in).
fn mean_over(t: &[f64], v: &[f64], a: f64, b: f64) -> f64 {
    let (i, j) = (t.partition_point(|x| *x < a), t.partition_point(|x| *x < b));
    if j > i {
        v[i..j].iter().sum::<f64>() / (j - i) as f64
    } else {
        interpolate(t, v, 0.5 * (a + b))
    }
}

/// A linear least-squares fit with its statistics.
struct LinearFit {
    coefficients: DVector<f64>,
    covariance: DMatrix<f64>,
    dof: usize,
    s2: f64,
    singular: Vec<f64>,
}

fn least_squares(x: &DMatrix<f64>, y: &DVector<f64>, scales: &[f64]) -> Option<LinearFit> {
    let (m, p) = x.shape();
    if m <= p {
        return None;
    }
    let svd = x.clone().svd(true, true);
    let c = svd.solve(y, 1e-12).ok()?;
    let r = y - x * &c;
    let dof = m - p;
    let s2 = r.norm_squared() / dof as f64;
    let xtx = x.transpose() * x;
    let tolerance = 1e-14 * xtx.norm().max(1e-300);
    let covariance = xtx.pseudo_inverse(tolerance).ok()? * s2;
    let scaled = DMatrix::from_fn(m, p, |i, j| x[(i, j)] * scales[j]);
    let mut singular: Vec<f64> = scaled
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    singular.sort_by(|a, b| b.total_cmp(a));
    Some(LinearFit {
        coefficients: c,
        covariance,
        dof,
        s2,
        singular,
    })
}

/// What the flight-log fit found, in the shape of an `identify` report, and the latency
/// it writes into the twin's calibrated scenario.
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

/// The samples the fit uses, on the motor topic's clock.
struct Samples {
    t: Vec<f64>,
    /// Commands per rotor, per sample.
    u_t: Vec<f64>,
    u: Vec<Vec<f64>>,
    /// Specific force, body frame (FRD), m/s², averaged over each sample's interval.
    f: Vec<Vector3<f64>>,
    /// Velocity in the body frame (FRD), m/s.
    v: Vec<Vector3<f64>>,
    airborne: Vec<bool>,
}

fn samples(log: &FlightLog) -> Result<(Samples, usize), FlightLogError> {
    let why_u = "the motor commands, 0…1";
    let mt = log.times("actuator_motors", why_u)?;
    let mut rotors = Vec::new();
    for i in 0..16 {
        match log.field("actuator_motors", &format!("control[{i}]"), why_u) {
            Ok(c) if c.iter().any(|v| v.is_finite()) => rotors.push(c.to_vec()),
            _ => break,
        }
    }
    if rotors.is_empty() {
        return Err(FlightLogError::Missing {
            path: log.path.clone(),
            topic: "actuator_motors".into(),
            field: " field `control[0]` with values".into(),
            why: "the motor commands: a log without actuator outputs cannot be fitted".into(),
        });
    }
    let why_a = "the specific force the thrust makes";
    let at = log.times("sensor_combined", why_a)?;
    let acc: Vec<&[f64]> = (0..3)
        .map(|i| {
            log.field(
                "sensor_combined",
                &format!("accelerometer_m_s2[{i}]"),
                why_a,
            )
        })
        .collect::<Result<_, _>>()?;
    let why_q = "the attitude, to turn velocities into the body frame";
    let qt = log.times("vehicle_attitude", why_q)?;
    let q: Vec<&[f64]> = (0..4)
        .map(|i| log.field("vehicle_attitude", &format!("q[{i}]"), why_q))
        .collect::<Result<_, _>>()?;
    let why_v = "the velocity the drag acts on";
    let vt = log.times("vehicle_local_position", why_v)?;
    let vel: Vec<&[f64]> = ["vx", "vy", "vz"]
        .iter()
        .map(|k| log.field("vehicle_local_position", k, why_v))
        .collect::<Result<_, _>>()?;
    let why_l = "which samples are airborne";
    let lt = log.times("vehicle_land_detected", why_l)?;
    let landed = log.field("vehicle_land_detected", "landed", why_l)?;
    let z = log.field("vehicle_local_position", "z", "the height above the ground")?;
    // The ground: the median height while the land detector says landed (NED: z down).
    let mut ground: Vec<f64> = vt
        .iter()
        .zip(z)
        .filter(|(t, _)| match lt.partition_point(|x| *x <= **t) {
            0 => landed[0] > 0.5,
            j => landed[j - 1] > 0.5,
        })
        .map(|(_, z)| *z)
        .collect();
    ground.sort_by(f64::total_cmp);
    let ground = ground.get(ground.len() / 2).copied().unwrap_or(f64::NAN);
    let mut s = Samples {
        t: Vec::new(),
        u_t: mt.clone(),
        u: rotors.clone(),
        f: Vec::new(),
        v: Vec::new(),
        airborne: Vec::new(),
    };
    for k in 1..mt.len() {
        let (a, b) = (mt[k - 1], mt[k]);
        let f = Vector3::new(
            mean_over(&at, acc[0], a, b),
            mean_over(&at, acc[1], a, b),
            mean_over(&at, acc[2], a, b),
        );
        let tm = 0.5 * (a + b);
        let quat = UnitQuaternion::from_quaternion(Quaternion::new(
            interpolate(&qt, q[0], tm),
            interpolate(&qt, q[1], tm),
            interpolate(&qt, q[2], tm),
            interpolate(&qt, q[3], tm),
        ));
        let v_ned = Vector3::new(
            interpolate(&vt, vel[0], tm),
            interpolate(&vt, vel[1], tm),
            interpolate(&vt, vel[2], tm),
        );
        // PX4's attitude turns the body (FRD) frame into NED.
        let v = quat.inverse() * v_ned;
        let last_landed = match lt.partition_point(|x| *x <= tm) {
            0 => landed[0],
            j => landed[j - 1],
        };
        let idle = rotors.iter().any(|c| c[k - 1].is_nan() || c[k - 1] <= 0.05);
        // Clear of the ground: 0.3 m above where it stood (no ground reaction in the
        // specific force).
        let height = interpolate(&vt, z, tm);
        let clear = height.is_nan() || ground.is_nan() || height <= ground - AIRBORNE_HEIGHT;
        s.t.push(tm);
        s.f.push(f);
        s.v.push(v);
        s.airborne.push(last_landed < 0.5 && !idle && clear);
    }
    Ok((s, rotors.len()))
}

/// Σu² and Σu of the commands at time `t − tau`.
fn command_sums(s: &Samples, t: f64, tau: f64) -> (f64, f64) {
    let mut s2 = 0.0;
    let mut s1 = 0.0;
    for c in &s.u {
        let u = interpolate(&s.u_t, c, t - tau);
        s2 += u * u;
        s1 += u;
    }
    (s2, s1)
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
    let fit = least_squares(&x, &y, &scales)?;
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

/// Fits the flight log at `path` (module docs), holding out the last `holdout` of the
/// airborne samples.
pub fn identify(path: &Path, holdout: f64, gravity: f64) -> Result<FlightFit, FlightLogError> {
    let log = FlightLog::read(path)?;
    let (s, rotors) = samples(&log)?;
    let airborne: Vec<usize> = (0..s.t.len()).filter(|&k| s.airborne[k]).collect();
    let flight = |message: String| FlightLogError::Flight {
        path: path.to_path_buf(),
        message,
    };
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
    let t95 = stats::t_quantile(0.975, fit.dof as f64);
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
                "not identifiable from this log: the mean command spans only {u_lo:.3}–{u_hi:.3}, so u² and u move together (correlation {collinearity:.3}); the linear curve's slope is fitted instead"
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
    parameters.push(Parameter {
        key: "hover_command".into(),
        unit: "0…1".into(),
        nominal: airborne_hover,
        first_guess: None,
        fitted: hover,
        std_error: f64::NAN,
        interval: [f64::NAN; 2],
        bounds: [0.0, 1.0],
        identifiable: hover.is_finite(),
        reason: None,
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
        let lf = least_squares(&x, &y, &[1.0]);
        let (value, se, dof) = lf.as_ref().map_or((f64::NAN, f64::NAN, 1), |f| {
            (f.coefficients[0], f.covariance[(0, 0)].sqrt(), f.dof)
        });
        let half = stats::t_quantile(0.975, dof as f64) * se;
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
        noise: Vec::new(),
        samples: [fit_idx.len(), test_idx.len()],
        segments: [1, usize::from(!test_idx.is_empty())],
        iterations: grid.len(),
        evaluations: grid.len(),
        cost: [f64::NAN, fit.s2 * fit.dof as f64],
        holdout: vec![holdout_score],
        traces: vec![trace],
        engine_floor: None,
    };
    Ok(FlightFit {
        report,
        latency: tau,
        rotors,
        hover_command: hover,
    })
}
