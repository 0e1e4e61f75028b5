//! `identify`: scenario keys fitted to a log, with confidence intervals, an identifiability
//! check and a held-out score.
//!
//! The method:
//! - **The residual** is the simulation error of a plant of the robot (`physics`, or an
//!   analytic model with `against = model`) replayed on the log's inputs: the log is cut into
//!   segments of `segment` seconds, each restarted from the logged state
//!   ([`crate::Robot::replay_plant`]; multiple shooting, so that an unstable open-loop
//!   replay does not run away), and every following sample's measured states are compared
//!   with the plant's, each signal divided by its noise level (estimated from the log's
//!   second differences, [`noise_levels`]).
//! - **The fit** is box-bounded Levenberg–Marquardt (`rmpfit`, MINPACK's algorithm with
//!   MPFIT's parameter limits) on the keys' bounds ([`FitKey`]), with a central-difference
//!   Jacobian whose rollouts run in parallel (rayon, every core).
//! - **What it can say**: at the optimum the Jacobian `J` gives the covariance
//!   `s² (JᵀJ)⁻¹` with `s² = RSS / (m − p)`, the 95% intervals `± t₀.₉₇₅(m − p) σ`, the
//!   correlation matrix, and the singular values of `J` with each column scaled by its
//!   key's range. A key the log does not excite (a zero column), or one whose interval is
//!   wider than half its range, is reported as not identifiable from this log, with the
//!   reason, and is not written into the calibrated scenario; so is one the fit leaves at
//!   a bound (the plant cannot match the log through it).
//! - **Held out**: the last `holdout` of the log is not fitted; it is scored before and
//!   after the fit (RMSE and R² per signal).

pub mod log;
pub mod stats;

use crate::error::RobotError;
use crate::robot::Robot;
use crate::twin::Role;
use log::{Log, LogError};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

pub use crate::fit_key::{FitKey, ReplayStart};

/// How to fit.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The keys to fit.
    pub keys: Vec<String>,
    /// The plant replayed: [`Role::Physics`] or a model's role.
    pub against: Role,
    /// The share of the log, at its end, held out of the fit and scored (0 ≤ h < 1).
    pub holdout: f64,
    /// Segment length (s) of the multiple shooting.
    pub segment: f64,
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
    /// Residuals at every `stride`-th sample (0: the stride that keeps them at 50 Hz or
    /// slower; consecutive samples at a fast rate add little but cost the solver).
    pub stride: usize,
    /// Start from the robot's equation-error first guesses where it has them
    /// ([`crate::Robot::first_guess`]); false: from the scenario's values.
    pub first_guess: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            keys: Vec::new(),
            against: Role::Physics,
            holdout: 0.3,
            segment: 1.0,
            max_iterations: 50,
            stride: 0,
            first_guess: true,
        }
    }
}

/// Why a fit cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// The log is unusable.
    #[error(transparent)]
    Log(#[from] LogError),
    /// A key or setting is wrong.
    #[error("{0}")]
    Settings(String),
    /// The robot cannot be built or replayed.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The optimiser failed.
    #[error("the fit failed: {0}")]
    Fit(String),
}

/// One fitted key.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Parameter {
    /// The key.
    pub key: String,
    /// Its unit.
    pub unit: String,
    /// The scenario's value.
    pub nominal: f64,
    /// Where the fit started, if not from `nominal`: the robot's equation-error first guess
    /// ([`crate::Robot::first_guess`]), within the bounds.
    pub first_guess: Option<f64>,
    /// The fitted value.
    pub fitted: f64,
    /// Standard error (NaN where not identifiable).
    pub std_error: f64,
    /// The 95% interval.
    pub interval: [f64; 2],
    /// Its bounds.
    pub bounds: [f64; 2],
    /// Whether the log identifies it.
    pub identifiable: bool,
    /// Why not, if not.
    pub reason: Option<String>,
}

/// A signal's prediction error over a part of the log.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SignalScore {
    /// The state's name.
    pub signal: String,
    /// Its unit.
    pub unit: String,
    /// RMSE with the scenario's values.
    pub rmse_before: f64,
    /// RMSE with the fitted values.
    pub rmse_after: f64,
    /// R² with the scenario's values.
    pub r2_before: f64,
    /// R² with the fitted values.
    pub r2_after: f64,
}

/// Logged and predicted values of one signal over the held-out part, for a figure.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Trace {
    /// The state's name.
    pub signal: String,
    /// Times (s).
    pub t: Vec<f64>,
    /// Logged values.
    pub logged: Vec<f64>,
    /// Predicted with the scenario's values.
    pub before: Vec<f64>,
    /// Predicted with the fitted values.
    pub after: Vec<f64>,
}

/// What a fit found.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// The robot.
    pub robot: String,
    /// The plant replayed.
    pub against: String,
    /// The fitted keys.
    pub parameters: Vec<Parameter>,
    /// Their correlation matrix (rows and columns in the keys' order).
    pub correlation: Vec<Vec<f64>>,
    /// Singular values of the range-scaled Jacobian, largest first.
    pub singular_values: Vec<f64>,
    /// Residuals fitted and their degrees of freedom.
    pub residuals: usize,
    /// m − p.
    pub dof: usize,
    /// The residual variance s² (weighted units).
    pub s2: f64,
    /// Noise level used for each measured state (its unit).
    pub noise: Vec<(String, f64)>,
    /// Samples fitted and held out.
    pub samples: [usize; 2],
    /// Segments fitted and held out.
    pub segments: [usize; 2],
    /// Optimiser iterations and residual evaluations.
    pub iterations: usize,
    /// Residual evaluations (each a replay of every fitted segment).
    pub evaluations: usize,
    /// Weighted cost before and after.
    pub cost: [f64; 2],
    /// Scores over the held-out part.
    pub holdout: Vec<SignalScore>,
    /// Held-out traces.
    pub traces: Vec<Trace>,
    /// The engine's reproducibility floor, for a plant replayed from rest (none otherwise).
    pub engine_floor: Option<EngineFloor>,
}

/// How far replays that differ only by far less than the sensors resolve part from each
/// other, and what that adds to each key's uncertainty: a contact-rich plant's path can
/// depend on rounding (which contacts a step keeps), so no replay reproduces a log closer
/// than this, however right its keys.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EngineFloor {
    /// Replays made, each from the fitted start moved by a thousandth of each state's noise.
    pub replays: usize,
    /// Per measured state, the RMS over the fitted samples of the replays' difference from
    /// the fitted replay (its unit).
    pub spread: Vec<(String, f64)>,
    /// Per key, the standard error the floor alone adds (combined with the noise's in
    /// quadrature in the intervals).
    pub std_error: Vec<f64>,
}

/// A key's central-difference step, as a share of its range.
const KEY_STEP: f64 = 1e-3;
/// The widest step, as a share of its range, of a key of a plant replayed from rest: its
/// replays differ by the engine floor ([`EngineFloor`]) however small the step, so a step
/// is widened by fours from [`KEY_STEP`] until the key's effect stands above the floor
/// (a sliding car's friction needs no widening, a gripping one's does).
const KEY_STEP_WIDEST: f64 = 0.1;

/// The central-difference step a Jacobian took for one key.
#[derive(Clone, Copy, Debug)]
struct KeyStep {
    /// The step (the key's unit).
    step: f64,
    /// The norm of the difference of the two replays (weighted residual units).
    effect: f64,
    /// The norm of one replay's departure from another that starts a thousandth of the
    /// noise away (0 where replays carry no floor).
    floor: f64,
}

impl KeyStep {
    /// Whether the key's effect at this step stands above the engine floor.
    fn above_floor(&self) -> bool {
        self.effect >= 10.0 * self.floor
    }
}

/// The Euclidean norm of `a − b`.
fn norm_of_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Replays of the engine floor ([`EngineFloor`]).
const FLOOR_REPLAYS: usize = 12;

/// Per measured state, a noise level: the robust spread of the log's second differences,
/// `1.4826 · median|Δ²x| / √6` (white noise of σ has second differences of variance 6σ²;
/// a smooth signal adds little at a fast sample rate), at least 1e-9 of the signal's range.
pub fn noise_levels(log: &Log) -> Vec<f64> {
    let n = log.measured.len();
    (0..n)
        .map(|i| {
            if !log.measured[i] || log.len() < 3 {
                return f64::NAN;
            }
            let mut d: Vec<f64> = (2..log.len())
                .map(|k| (log.x[k][i] - 2.0 * log.x[k - 1][i] + log.x[k - 2][i]).abs())
                .collect();
            d.sort_by(f64::total_cmp);
            let median = d[d.len() / 2];
            let (lo, hi) = log
                .x
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x[i]), b.max(x[i]))
                });
            (1.4826 * median / 6f64.sqrt()).max(1e-9 * (hi - lo).max(1e-12))
        })
        .collect()
}

/// The value at dotted `key` of a scenario tree, if it is a number.
fn number_at(tree: &toml::Value, key: &str) -> Option<f64> {
    let (path, index) = match key.strip_suffix(']').and_then(|k| k.split_once('[')) {
        Some((base, i)) => (base, Some(i.trim().parse::<usize>().ok()?)),
        None => (key, None),
    };
    let mut v = tree;
    for part in path.split('.') {
        v = v.get(part)?;
    }
    if let Some(i) = index {
        v = v.get(i)?;
    }
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// The tree with `keys` set to `values`.
pub fn with_values(
    tree: &toml::Value,
    keys: &[String],
    values: &[f64],
) -> Result<toml::Value, IdentifyError> {
    let mut t = tree.clone();
    for (k, v) in keys.iter().zip(values) {
        t = crate::scenario::apply_override_value(&t, &format!("{k}={v:?}"))
            .map_err(|e| IdentifyError::Settings(e.to_string()))?;
    }
    Ok(t)
}

/// A segment of the log: samples `start..end`, replayed from `start`.
#[derive(Clone, Copy, Debug)]
struct Segment {
    start: usize,
    end: usize,
}

fn segments(range: std::ops::Range<usize>, len: usize) -> Vec<Segment> {
    let mut out = Vec::new();
    let mut a = range.start;
    while a + 1 < range.end {
        let b = (a + len).min(range.end);
        out.push(Segment { start: a, end: b });
        a = b;
    }
    out
}

/// A start state's Jacobian column: `(segment, state component, its segment's rows)`.
type StartColumn = (usize, usize, Vec<f64>);

/// The replay of one robot on one log.
struct Problem<'a, R: Robot> {
    base: &'a toml::Value,
    log: &'a Log,
    keys: Vec<String>,
    role: Role,
    sigma: Vec<f64>,
    steps: usize,
    /// Residuals at every `stride`-th sample of a segment.
    stride: usize,
    /// Whether the keys' central-difference steps are widened until their effect stands
    /// above the engine floor ([`EngineFloor`]; plants replayed from rest).
    floor_steps: bool,
    _robot: std::marker::PhantomData<fn() -> R>,
}

/// Largest weighted residual a diverged replay contributes (keeps the optimiser finite).
const RESIDUAL_CAP: f64 = 1e6;

impl<R: Robot> Problem<'_, R> {
    /// The number of global (key) parameters.
    fn globals(&self) -> usize {
        self.keys.len()
    }

    /// The number of state components.
    fn states(&self) -> usize {
        self.log.measured.len()
    }

    fn experiment(&self, values: &[f64]) -> Result<R, IdentifyError> {
        let tree = with_values(self.base, &self.keys, &values[..self.globals()])?;
        let scenario: R::Scenario = tree
            .try_into()
            .map_err(|e: toml::de::Error| IdentifyError::Settings(e.to_string()))?;
        Ok(R::build(scenario)?)
    }

    /// The fitted segments' start states as parameters: the logged states (0 where a state
    /// is not measured).
    fn start_states(&self, segs: &[Segment]) -> Vec<f64> {
        segs.iter()
            .flat_map(|s| {
                self.log.x[s.start]
                    .iter()
                    .map(|v| if v.is_finite() { *v } else { 0.0 })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// The predicted states of a segment's samples after its first, from `x0`.
    fn rollout(
        &self,
        exp: &R,
        seg: Segment,
        x0: &DVector<f64>,
    ) -> Result<Vec<DVector<f64>>, IdentifyError> {
        let log = self.log;
        let history = &log.u[..seg.start];
        let mut plant = exp.replay_plant(self.role, x0, history)?.ok_or_else(|| {
            IdentifyError::Settings(format!(
                "{} has no replay of its `{}` plant",
                R::NAME,
                self.role.label()
            ))
        })?;
        let mut out = Vec::with_capacity(seg.end - seg.start - 1);
        for k in seg.start..seg.end - 1 {
            plant.set_input(&log.u[k]);
            for _ in 0..self.steps {
                plant.step();
            }
            out.push(plant.state());
        }
        Ok(out)
    }

    /// One weighted residual.
    fn weighted(&self, predicted: f64, logged: f64, i: usize) -> f64 {
        let e = (predicted - logged) / self.sigma[i];
        if e.is_finite() {
            e.clamp(-RESIDUAL_CAP, RESIDUAL_CAP)
        } else {
            RESIDUAL_CAP
        }
    }

    /// The residual block of one segment from start state `x0`: with `anchored`, first
    /// the start state against the logged one, then every following sample.
    fn block(
        &self,
        exp: &R,
        seg: Segment,
        x0: &DVector<f64>,
        anchored: bool,
    ) -> Result<Vec<f64>, IdentifyError> {
        let mut r = Vec::new();
        let measured = &self.log.measured;
        if anchored {
            for (i, m) in measured.iter().enumerate() {
                if *m {
                    r.push(self.weighted(x0[i], self.log.x[seg.start][i], i));
                }
            }
        }
        for (j, p) in self.rollout(exp, seg, x0)?.iter().enumerate() {
            if (j + 1) % self.stride != 0 {
                continue;
            }
            let x = &self.log.x[seg.start + 1 + j];
            for (i, m) in measured.iter().enumerate() {
                if *m {
                    r.push(self.weighted(p[i], x[i], i));
                }
            }
        }
        Ok(r)
    }

    /// The start state of fitted segment `s` in `values`.
    fn x0(&self, values: &[f64], s: usize) -> DVector<f64> {
        let (p, n) = (self.globals(), self.states());
        DVector::from_column_slice(&values[p + s * n..p + (s + 1) * n])
    }

    /// Weighted residuals of the fitted segments (start states from `values`), in order.
    fn residuals(&self, values: &[f64], segs: &[Segment]) -> Result<Vec<f64>, IdentifyError> {
        let exp = self.experiment(values)?;
        let parts: Vec<Result<Vec<f64>, IdentifyError>> = segs
            .par_iter()
            .enumerate()
            .map(|(s, &seg)| self.block(&exp, seg, &self.x0(values, s), true))
            .collect();
        let mut all = Vec::new();
        for p in parts {
            all.extend(p?);
        }
        Ok(all)
    }

    /// Rows of each fitted segment's block.
    fn block_rows(&self, segs: &[Segment]) -> Vec<usize> {
        let measured = self.log.measured.iter().filter(|m| **m).count();
        segs.iter()
            .map(|s| (1 + (s.end - s.start - 1) / self.stride) * measured)
            .collect()
    }

    /// Central-difference Jacobian of the residuals, all rollouts in parallel: a key's
    /// column replays every segment, a start state's only its own segment.
    fn jacobian(
        &self,
        values: &[f64],
        segs: &[Segment],
        bounds: &[[f64; 2]],
    ) -> Result<DMatrix<f64>, IdentifyError> {
        Ok(self.jacobian_and_steps(values, segs, bounds)?.0)
    }

    /// The Jacobian ([`Problem::jacobian`]) and, per key, the step it took.
    fn jacobian_and_steps(
        &self,
        values: &[f64],
        segs: &[Segment],
        bounds: &[[f64; 2]],
    ) -> Result<(DMatrix<f64>, Vec<KeyStep>), IdentifyError> {
        let (p, n) = (self.globals(), self.states());
        let rows = self.block_rows(segs);
        let offsets: Vec<usize> = rows
            .iter()
            .scan(0, |acc, r| {
                let o = *acc;
                *acc += r;
                Some(o)
            })
            .collect();
        let m: usize = rows.iter().sum();
        let exp = self.experiment(values)?;
        let base_blocks = segs
            .par_iter()
            .enumerate()
            .map(|(s, &seg)| self.block(&exp, seg, &self.x0(values, s), true))
            .collect::<Result<Vec<_>, _>>()?;
        // Where replays carry an engine floor, the size of one replay's departure from
        // another that differs by far less than the sensors resolve.
        let floor = if self.floor_steps {
            let r0: Vec<f64> = base_blocks.concat();
            let moved = self.residuals(&self.moved_starts(values, segs, 0), segs)?;
            norm_of_difference(&moved, &r0)
        } else {
            0.0
        };
        let globals: Vec<Result<(Vec<f64>, KeyStep), IdentifyError>> = (0..p)
            .into_par_iter()
            .map(|j| {
                let [lo, hi] = bounds[j];
                let mut h = KEY_STEP * (hi - lo);
                loop {
                    let (mut a, mut b) = (values.to_vec(), values.to_vec());
                    a[j] = (values[j] + h).min(hi);
                    b[j] = (values[j] - h).max(lo);
                    let ra = self.residuals(&a, segs)?;
                    let rb = self.residuals(&b, segs)?;
                    // A step whose effect the floor could fake is widened (at most to
                    // KEY_STEP_WIDEST of the range): the difference of two replays holds
                    // two floors, and at ten times their size the key's effect dominates.
                    let step = KeyStep {
                        step: h,
                        effect: norm_of_difference(&ra, &rb),
                        floor,
                    };
                    if step.above_floor() || h * 4.0 > KEY_STEP_WIDEST * (hi - lo) {
                        let span = a[j] - b[j];
                        let column = ra.iter().zip(&rb).map(|(x, y)| (x - y) / span).collect();
                        return Ok((column, step));
                    }
                    h *= 4.0;
                }
            })
            .collect();
        let starts: Vec<Result<StartColumn, IdentifyError>> = (0..segs.len() * n)
            .into_par_iter()
            .map(|c| {
                let (s, i) = (c / n, c % n);
                let x0 = self.x0(values, s);
                let h = (0.1 * self.sigma[i]).max(1e-6 * (1.0 + x0[i].abs()));
                let h = if h.is_finite() {
                    h
                } else {
                    1e-6 * (1.0 + x0[i].abs())
                };
                // One-sided: a start state's column costs one rollout of its segment.
                let mut a = x0.clone();
                a[i] += h;
                let ra = self.block(&exp, segs[s], &a, true)?;
                let r0 = &base_blocks[s];
                Ok((s, i, ra.iter().zip(r0).map(|(x, y)| (x - y) / h).collect()))
            })
            .collect();
        let mut j = DMatrix::zeros(m, p + segs.len() * n);
        let mut steps = Vec::with_capacity(p);
        for (c, col) in globals.into_iter().enumerate() {
            let (col, step) = col?;
            for (r, v) in col.into_iter().enumerate() {
                j[(r, c)] = v;
            }
            steps.push(step);
        }
        for item in starts {
            let (s, i, col) = item?;
            for (r, v) in col.into_iter().enumerate() {
                j[(offsets[s] + r, p + s * n + i)] = v;
            }
        }
        Ok((j, steps))
    }

    /// `values` with every start state moved by a thousandth of each state's noise, in the
    /// `e`-th fixed pattern of signs and sizes: a start no log could tell from the fitted
    /// one.
    fn moved_starts(&self, values: &[f64], segs: &[Segment], e: usize) -> Vec<f64> {
        let (p, n) = (self.globals(), self.states());
        let mut v = values.to_vec();
        for s in 0..segs.len() {
            for i in 0..n {
                let sign = if ((e + 1) >> (i % 4)) & 1 == 1 {
                    1.0
                } else {
                    -1.0
                };
                let size = if self.sigma[i].is_finite() {
                    1e-3 * self.sigma[i]
                } else {
                    1e-9
                };
                v[p + s * n + i] += sign * size * (1.0 + e as f64 / FLOOR_REPLAYS as f64);
            }
        }
        v
    }

    /// The engine floor at the optimum `values`: [`FLOOR_REPLAYS`] replays from start states
    /// moved by a thousandth of each state's noise (far below what a log resolves), and
    /// each one's difference `d` from the fitted replay `r0` carried to the keys as the
    /// least-squares step `−(JᵀJ)⁺ Jᵀ d` would take them (`inverse` is `(JᵀJ)⁺`). Their
    /// covariance, the mean of the steps' outer products, is the floor's share of the keys'
    /// covariance: the log and a replay differ by one such difference, and the steps' mean
    /// is zero by symmetry, so no degree of freedom is spent on it.
    fn engine_floor(
        &self,
        values: &[f64],
        segs: &[Segment],
        j: &DMatrix<f64>,
        inverse: &DMatrix<f64>,
        r0: &[f64],
    ) -> Result<(DMatrix<f64>, EngineFloor), IdentifyError> {
        let (p, n) = (self.globals(), self.states());
        let moved: Vec<Vec<f64>> = (0..FLOOR_REPLAYS)
            .into_par_iter()
            .map(|e| self.residuals(&self.moved_starts(values, segs, e), segs))
            .collect::<Result<Vec<_>, _>>()?;
        let jt = j.transpose();
        let mut cov = DMatrix::zeros(p, p);
        let measured: Vec<usize> = (0..n).filter(|i| self.log.measured[*i]).collect();
        let mut squares = vec![0.0; measured.len()];
        let mut count = 0usize;
        for r in &moved {
            let d = DVector::from_iterator(r0.len(), r.iter().zip(r0).map(|(a, b)| a - b));
            let step = -(inverse * (&jt * &d));
            let keys = step.rows(0, p).into_owned();
            cov += &keys * keys.transpose() / FLOOR_REPLAYS as f64;
            // Rows are the measured states in turn (each segment's anchor row included).
            for (row, v) in d.iter().enumerate() {
                squares[row % measured.len()] += v * v;
            }
            count += d.len() / measured.len().max(1);
        }
        let spread = measured
            .iter()
            .zip(&squares)
            .map(|(i, sq)| {
                (
                    R::STATES[*i].name.to_string(),
                    self.sigma[*i] * (sq / count.max(1) as f64).sqrt(),
                )
            })
            .collect();
        let std_error = (0..p).map(|c| cov[(c, c)].max(0.0).sqrt()).collect();
        Ok((
            cov,
            EngineFloor {
                replays: FLOOR_REPLAYS,
                spread,
                std_error,
            },
        ))
    }

    /// Per sample after each segment's start, the predictions from the logged start
    /// states with the keys `values` (no fitted start states: what a user of the fit gets).
    /// With `scored_from`, a segment's start is estimated from its samples before that one
    /// only, and only the samples from it on are predicted (a replay that continues the
    /// fitted part into the held-out one).
    fn predictions(
        &self,
        values: &[f64],
        segs: &[Segment],
        scored_from: Option<usize>,
    ) -> Result<Vec<(usize, DVector<f64>)>, IdentifyError> {
        let exp = self.experiment(values)?;
        let parts = segs
            .par_iter()
            .map(|&seg| {
                let fitted = Segment {
                    start: seg.start,
                    end: scored_from.unwrap_or(seg.end).clamp(seg.start + 2, seg.end),
                };
                let x0 = self.estimated_start(&exp, fitted)?;
                let pred = self.rollout(&exp, seg, &x0)?;
                let first = scored_from.unwrap_or(0);
                Ok(pred
                    .into_iter()
                    .enumerate()
                    .map(|(j, p)| (seg.start + 1 + j, p))
                    .filter(|(k, _)| *k >= first)
                    .collect::<Vec<_>>())
            })
            .collect::<Result<Vec<_>, IdentifyError>>()?;
        Ok(parts.into_iter().flatten().collect())
    }

    /// A segment's start state estimated from its own samples with the keys held: the
    /// anchored least-squares start (a few Levenberg–Marquardt steps from the logged
    /// state). A prediction from the raw logged state would score the noise of one sample,
    /// amplified along the segment, instead of the twin.
    fn estimated_start(&self, exp: &R, seg: Segment) -> Result<DVector<f64>, IdentifyError> {
        let logged: Vec<f64> = self.log.x[seg.start]
            .iter()
            .map(|v| if v.is_finite() { *v } else { 0.0 })
            .collect();
        let mut fit = StartFit {
            problem: self,
            exp,
            seg,
            points: self.block_rows(&[seg])[0],
            // Steps far above Rapier's f32 rounding: a tenth of each state's noise.
            pars: logged
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    let mut p = rmpfit::MPPar::new();
                    let h = (0.1 * self.sigma[i]).max(1e-6 * (1.0 + x.abs()));
                    p.step = if h.is_finite() {
                        h
                    } else {
                        1e-6 * (1.0 + x.abs())
                    };
                    p.side = rmpfit::MPSide::Right;
                    p
                })
                .collect(),
            config: {
                let mut c = rmpfit::MPConfig::new();
                c.max_iter = 10;
                c
            },
            error: None,
        };
        let mut x = logged.clone();
        let ok = rmpfit::MPFitter::mpfit(&mut fit, &mut x).is_ok();
        if let Some(e) = fit.error {
            return Err(e);
        }
        Ok(DVector::from_vec(if ok { x } else { logged }))
    }
}

/// One segment's start state as a least-squares problem of its own (keys held).
struct StartFit<'a, 'b, R: Robot> {
    problem: &'a Problem<'b, R>,
    exp: &'a R,
    seg: Segment,
    points: usize,
    pars: Vec<rmpfit::MPPar>,
    config: rmpfit::MPConfig,
    error: Option<IdentifyError>,
}

impl<R: Robot> rmpfit::MPFitter for StartFit<'_, '_, R> {
    fn eval(&mut self, params: &[f64], deviates: &mut [f64]) -> rmpfit::MPResult<()> {
        let x0 = DVector::from_column_slice(params);
        let r = self.problem.block(self.exp, self.seg, &x0, true);
        hand_over(r, deviates, &mut self.error).map(|_| ())
    }
    fn number_of_points(&self) -> usize {
        self.points
    }
    fn config(&self) -> &rmpfit::MPConfig {
        &self.config
    }
    fn parameters(&self) -> &[rmpfit::MPPar] {
        &self.pars
    }
}

/// Residuals handed to the optimiser: copied into `deviates` (their sum of squares
/// returned), or the error kept in `error` for the caller and the optimiser stopped.
fn hand_over(
    residuals: Result<Vec<f64>, IdentifyError>,
    deviates: &mut [f64],
    error: &mut Option<IdentifyError>,
) -> rmpfit::MPResult<f64> {
    match residuals {
        Ok(r) if r.len() == deviates.len() => {
            deviates.copy_from_slice(&r);
            Ok(r.iter().map(|e| e * e).sum())
        }
        Ok(_) => Err(rmpfit::MPError::Eval),
        Err(e) => {
            *error = Some(e);
            Err(rmpfit::MPError::Eval)
        }
    }
}

/// The optimiser's view of a [`Problem`].
struct Lm<'a, 'b, R: Robot> {
    problem: &'a Problem<'b, R>,
    segs: &'a [Segment],
    bounds: Vec<[f64; 2]>,
    pars: Vec<rmpfit::MPPar>,
    points: usize,
    config: rmpfit::MPConfig,
    evaluations: usize,
    error: Option<IdentifyError>,
    progress: &'a mut dyn FnMut(&str),
}

impl<R: Robot> rmpfit::MPFitter for Lm<'_, '_, R> {
    fn eval(&mut self, params: &[f64], deviates: &mut [f64]) -> rmpfit::MPResult<()> {
        self.evaluations += 1;
        let r = self.problem.residuals(params, self.segs);
        let cost = hand_over(r, deviates, &mut self.error)?;
        (self.progress)(&format!(
            "identify: evaluation {}, cost {cost:.6e}, {}",
            self.evaluations,
            params
                .iter()
                .map(|p| format!("{p:.6}"))
                .collect::<Vec<_>>()
                .join(" ")
        ));
        Ok(())
    }
    fn number_of_points(&self) -> usize {
        self.points
    }
    fn config(&self) -> &rmpfit::MPConfig {
        &self.config
    }
    fn parameters(&self) -> &[rmpfit::MPPar] {
        &self.pars
    }
    fn jacobian(
        &mut self,
        params: &[f64],
        deviates: &mut [f64],
        derivs: &mut [Option<Vec<f64>>],
    ) -> rmpfit::MPResult<()> {
        self.eval(params, deviates)?;
        let j = match self.problem.jacobian(params, self.segs, &self.bounds) {
            Ok(j) => j,
            Err(e) => {
                self.error = Some(e);
                return Err(rmpfit::MPError::Eval);
            }
        };
        for (c, d) in derivs.iter_mut().enumerate() {
            if let Some(col) = d {
                for (i, v) in col.iter_mut().enumerate() {
                    *v = j[(i, c)];
                }
            }
        }
        Ok(())
    }
}

fn scores<R: Robot>(
    problem: &Problem<'_, R>,
    held_out: &HeldOut,
    before: &[f64],
    after: &[f64],
) -> Result<(Vec<SignalScore>, Vec<Trace>), IdentifyError> {
    let pb = problem.predictions(before, &held_out.segments, held_out.scored_from)?;
    let pa = problem.predictions(after, &held_out.segments, held_out.scored_from)?;
    let log = problem.log;
    let mut out = Vec::new();
    let mut traces = Vec::new();
    for (i, s) in R::STATES.iter().enumerate() {
        if !log.measured[i] {
            continue;
        }
        let logged: Vec<f64> = pb.iter().map(|(k, _)| log.x[*k][i]).collect();
        let mean = logged.iter().sum::<f64>() / logged.len().max(1) as f64;
        let sst: f64 = logged.iter().map(|v| (v - mean).powi(2)).sum();
        let sse = |p: &[(usize, DVector<f64>)]| -> f64 {
            p.iter().map(|(k, x)| (x[i] - log.x[*k][i]).powi(2)).sum()
        };
        let n = logged.len().max(1) as f64;
        let (eb, ea) = (sse(&pb), sse(&pa));
        out.push(SignalScore {
            signal: s.name.into(),
            unit: s.unit.into(),
            rmse_before: (eb / n).sqrt(),
            rmse_after: (ea / n).sqrt(),
            r2_before: 1.0 - eb / sst,
            r2_after: 1.0 - ea / sst,
        });
        traces.push(Trace {
            signal: s.name.into(),
            t: pb.iter().map(|(k, _)| log.t[*k]).collect(),
            logged,
            before: pb.iter().map(|(_, x)| x[i]).collect(),
            after: pa.iter().map(|(_, x)| x[i]).collect(),
        });
    }
    Ok((out, traces))
}

/// Grid points per key of [`grid_start`], by the number of keys (none beyond three).
fn grid_points(keys: usize) -> usize {
    match keys {
        1 => 16,
        2 => 8,
        3 => 5,
        _ => 0,
    }
}

/// Levels of [`grid_start`]'s search, each a grid of a quarter of the last one's span
/// about its best point.
const GRID_LEVELS: usize = 4;

/// The keys' values whose replay of `segs` (from the start states in `values`) costs
/// least on a coarse-to-fine grid search: a grid over the keys' bounds (geometric where
/// both are positive), then [`GRID_LEVELS`]` − 1` grids, each a quarter of the span of
/// the last about its best point. `values`' own keys are kept where no grid point beats
/// them. Returns the keys and the replays made. A search of costs alone, not of slopes:
/// it is not misled by a cost that is rough at the engine floor, and a narrow valley
/// (a sliding car's friction) is found by the zoom.
fn grid_start<R: Robot>(
    problem: &Problem<'_, R>,
    segs: &[Segment],
    bounds: &[[f64; 2]],
    values: &[f64],
) -> Result<(Vec<f64>, usize), IdentifyError> {
    let p = bounds.len();
    let g = grid_points(p);
    if g == 0 {
        return Ok((values[..p].to_vec(), 0));
    }
    // Each key's search runs on a coordinate u in [0, 1]: logarithmic where both bounds
    // are positive, linear otherwise.
    let to_value = |[lo, hi]: [f64; 2], u: f64| {
        if lo > 0.0 {
            lo * (hi / lo).powf(u)
        } else {
            lo + (hi - lo) * u
        }
    };
    let cost_of = |v: &[f64]| -> Result<f64, IdentifyError> {
        Ok(problem.residuals(v, segs)?.iter().map(|e| e * e).sum())
    };
    let mut best_values = values.to_vec();
    let mut best_cost = cost_of(values)?;
    let mut replays = 1;
    let mut centre = vec![0.5; p];
    let mut span = 1.0;
    for _ in 0..GRID_LEVELS {
        let points: Vec<(Vec<f64>, Vec<f64>)> = (0..g.pow(p as u32))
            .map(|mut c| {
                let mut v = best_values.clone();
                let mut u = vec![0.0; p];
                for j in 0..p {
                    let f = (c % g) as f64 / (g - 1) as f64 - 0.5;
                    u[j] = (centre[j] + span * f).clamp(0.0, 1.0);
                    v[j] = to_value(bounds[j], u[j]);
                    c /= g;
                }
                (u, v)
            })
            .collect();
        let costs = points
            .par_iter()
            .map(|(_, v)| cost_of(v))
            .collect::<Result<Vec<f64>, IdentifyError>>()?;
        replays += points.len();
        if let Some((i, c)) = costs.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)) {
            centre = points[i].0.clone();
            if *c < best_cost {
                best_cost = *c;
                best_values = points[i].1.clone();
            }
        }
        span /= 4.0;
    }
    Ok((best_values[..p].to_vec(), replays))
}

/// Levenberg–Marquardt on the residuals of `segs` from `values` (updated in place), the
/// keys within `bounds`: the iterations and residual evaluations it took.
fn minimise<R: Robot>(
    problem: &Problem<'_, R>,
    segs: &[Segment],
    bounds: &[[f64; 2]],
    values: &mut [f64],
    max_iterations: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<(usize, usize), IdentifyError> {
    let mut pars: Vec<rmpfit::MPPar> = bounds
        .iter()
        .map(|[lo, hi]| {
            let mut par = rmpfit::MPPar::new();
            par.limited_low = true;
            par.limited_up = true;
            par.limit_low = *lo;
            par.limit_up = *hi;
            par.side = rmpfit::MPSide::User;
            par
        })
        .collect();
    for _ in 0..segs.len() * problem.states() {
        let mut par = rmpfit::MPPar::new();
        par.side = rmpfit::MPSide::User;
        pars.push(par);
    }
    let mut config = rmpfit::MPConfig::new();
    config.max_iter = max_iterations;
    config.ftol = 1e-8;
    config.xtol = 1e-8;
    let mut lm = Lm {
        problem,
        segs,
        bounds: bounds.to_vec(),
        pars,
        points: problem.block_rows(segs).iter().sum(),
        config,
        evaluations: 0,
        error: None,
        progress,
    };
    let status = rmpfit::MPFitter::mpfit(&mut lm, values);
    if let Some(e) = lm.error.take() {
        return Err(e);
    }
    let status = status.map_err(|e| IdentifyError::Fit(e.to_string()))?;
    Ok((status.n_iter, lm.evaluations))
}

/// The held-out part of a log as replays: its own segments (multiple shooting), or the
/// whole log replayed from its start and scored from `scored_from` on.
struct HeldOut {
    segments: Vec<Segment>,
    scored_from: Option<usize>,
}

/// The fitted and held-out segments of a log of `n` samples whose first `n_train` are
/// fitted: segments of `seg_len` from `warm_up` on, or, for a plant that replays only from
/// rest, one fitted segment from the log's start and its continuation held out.
fn split(
    start: ReplayStart,
    n: usize,
    n_train: usize,
    warm_up: usize,
    seg_len: usize,
) -> (Vec<Segment>, HeldOut) {
    match start {
        ReplayStart::AnyLoggedState => (
            segments(warm_up..n_train, seg_len),
            HeldOut {
                segments: segments(n_train..n, seg_len),
                scored_from: None,
            },
        ),
        ReplayStart::Rest { .. } => (
            segments(0..n_train, n_train.max(2)),
            HeldOut {
                segments: if n_train < n {
                    vec![Segment { start: 0, end: n }]
                } else {
                    Vec::new()
                },
                scored_from: Some(n_train),
            },
        ),
    }
}

/// Refuses a log that does not start at rest for a plant that replays only from rest.
fn check_start<R: Robot>(start: ReplayStart, log: &Log) -> Result<(), IdentifyError> {
    if let ReplayStart::Rest { still_input, why } = start {
        let value = log.u.first().map_or(0.0, |u| u[still_input]);
        if value.abs() > 1e-9 {
            return Err(IdentifyError::Log(LogError::NotAtRest {
                path: log.source.clone(),
                time: log.t.first().copied().unwrap_or(0.0),
                column: R::INPUTS[still_input].name.to_string(),
                value,
                why: why.to_string(),
            }));
        }
    }
    Ok(())
}

/// Fits `settings.keys` of robot `R`'s scenario `base` to `log` (module docs); `progress`
/// hears every residual evaluation.
pub fn identify<R: Robot>(
    base: &toml::Value,
    log: &Log,
    settings: &Settings,
    progress: &mut dyn FnMut(&str),
) -> Result<Report, IdentifyError> {
    let bad = |m: String| IdentifyError::Settings(m);
    if settings.keys.is_empty() {
        return Err(bad(
            "--fit: no keys; fittable keys: ".to_string() + &fittable::<R>()
        ));
    }
    let mut keys = Vec::new();
    let mut bounds = Vec::new();
    let mut units = Vec::new();
    let mut nominal = Vec::new();
    for k in &settings.keys {
        let Some(fk) = R::FIT_KEYS.iter().find(|f| f.key == k) else {
            return Err(bad(format!(
                "--fit: `{k}` is not a fittable key of {}; fittable keys: {}",
                R::NAME,
                fittable::<R>()
            )));
        };
        if settings.against != Role::Physics && !fk.in_models {
            return Err(bad(format!(
                "--fit: `{k}` is a parameter of the physics only; {}'s `{}` plant has none to fit",
                R::NAME,
                settings.against.label()
            )));
        }
        if keys.contains(k) {
            return Err(bad(format!("--fit: `{k}` is given twice")));
        }
        let v = number_at(base, k)
            .ok_or_else(|| bad(format!("--fit: `{k}` is not a number in the scenario")))?;
        keys.push(k.clone());
        bounds.push([fk.lower, fk.upper]);
        units.push(fk.unit.to_string());
        nominal.push(v.clamp(fk.lower, fk.upper));
    }
    if !(0.0..1.0).contains(&settings.holdout) {
        return Err(bad(format!(
            "--holdout {}: expected 0 ≤ fraction < 1",
            settings.holdout
        )));
    }
    if !(settings.segment > 0.0 && settings.segment.is_finite()) {
        return Err(bad(format!(
            "--segment {}: expected a positive duration",
            settings.segment
        )));
    }
    let scenario: R::Scenario = base
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| bad(e.to_string()))?;
    let exp = R::build(scenario)?;
    // Only the states the replayed plant predicts are compared with the log.
    let kept = log.keeping(&exp.replayed_states(settings.against));
    let log = &kept;
    if !log.measured.iter().any(|m| *m) {
        return Err(bad(format!(
            "{}: the log measures none of the states {}'s `{}` plant predicts",
            log.source.display(),
            R::NAME,
            settings.against.label()
        )));
    }
    let timing = exp.timing();
    log.check_period(timing.control_dt())?;
    let seg_len = ((settings.segment / timing.control_dt()).round() as usize).max(2);
    let n = log.len();
    let n_train = ((n as f64) * (1.0 - settings.holdout)).round() as usize;
    let measured = log.measured.iter().filter(|m| **m).count();
    let warm_up = ((exp.replay_warm_up() / timing.control_dt()).ceil() as usize).min(n);
    if warm_up >= n_train {
        return Err(IdentifyError::Log(LogError::TooShort {
            path: log.source.clone(),
            rows: n,
            why: format!(
                "{} needs {:.3} s of input history before a replay, which leaves nothing of the fitted part",
                R::NAME,
                exp.replay_warm_up()
            ),
        }));
    }
    // Equation-error first guesses, from the fitted part of the log only.
    let key_names: Vec<&str> = keys.iter().map(String::as_str).collect();
    let guesses = if settings.first_guess {
        exp.first_guess(&log.slice(0..n_train), &key_names)
    } else {
        Vec::new()
    };
    let first_guess: Vec<Option<f64>> = keys
        .iter()
        .zip(&bounds)
        .map(|(k, [lo, hi])| {
            guesses
                .iter()
                .find(|(g, v)| g == k && v.is_finite())
                .map(|(_, v)| v.clamp(*lo, *hi))
        })
        .collect();
    let start = exp.replay_start(settings.against);
    check_start::<R>(start, log)?;
    let (train, test) = split(start, n, n_train, warm_up, seg_len);
    let stride = if settings.stride > 0 {
        settings.stride
    } else {
        ((0.02 / timing.control_dt()).round() as usize).max(1)
    };
    let m: usize = train
        .iter()
        .map(|s| (1 + (s.end - s.start - 1) / stride) * measured)
        .sum();
    let unknowns = keys.len() + train.len() * log.measured.len();
    if m <= unknowns + 1 {
        return Err(IdentifyError::Log(LogError::TooShort {
            path: log.source.clone(),
            rows: n,
            why: format!(
                "{m} residuals in the fitted part for {} keys and {} segment start states; the fit needs more residuals than unknowns (a longer log, or a longer --segment)",
                keys.len(),
                unknowns - keys.len()
            ),
        }));
    }
    let problem = Problem::<R> {
        base,
        log,
        keys: keys.clone(),
        role: settings.against,
        sigma: noise_levels(&log.slice(0..n_train.max(3).min(n))),
        steps: timing.physics_steps_per_control(),
        stride,
        floor_steps: matches!(start, ReplayStart::Rest { .. }),
        _robot: std::marker::PhantomData,
    };
    let p = keys.len();
    let mut values: Vec<f64> = nominal
        .iter()
        .zip(&first_guess)
        .map(|(n, g)| g.unwrap_or(*n))
        .chain(problem.start_states(&train))
        .collect();
    let cost_before: f64 = problem
        .residuals(&values, &train)?
        .iter()
        .map(|e| e * e)
        .sum();
    // A plant replayed from rest is fitted over growing horizons (each twice the last, from
    // one segment's length): a single long replay's cost has local minima where a wrong
    // key has turned the path a lap away, and each shorter fit starts the next one near
    // its optimum. Its first horizon is searched on a grid of the keys first (its cost can
    // have local minima even a second in: a sliding car's path is steep in its friction).
    // A fit that ends far above the noise (s² > 4, a local minimum) is made again from a
    // first horizon twice as long, up to twice, and the one of least cost is kept.
    let attempts: Vec<Option<usize>> = match start {
        ReplayStart::Rest { .. } => [seg_len, 2 * seg_len, 4 * seg_len]
            .into_iter()
            .filter(|h| *h < n_train)
            .map(Some)
            .collect(),
        ReplayStart::AnyLoggedState => vec![None],
    };
    let mut evaluations = 0;
    let mut iterations = 0;
    let start_values = values.clone();
    let mut best: Option<(f64, Vec<f64>, usize)> = None;
    for &first in &attempts {
        let mut v = start_values.clone();
        let mut horizons = Vec::new();
        if let Some(first) = first {
            let (keys_best, tried) = grid_start(
                &problem,
                &[Segment {
                    start: 0,
                    end: first,
                }],
                &bounds,
                &v,
            )?;
            v[..p].copy_from_slice(&keys_best);
            evaluations += tried;
            let mut h = first;
            while h < n_train {
                horizons.push(vec![Segment { start: 0, end: h }]);
                h *= 2;
            }
        }
        horizons.push(train.clone());
        let mut its = 0;
        for segs in &horizons {
            let (i, evals) = minimise(
                &problem,
                segs,
                &bounds,
                &mut v,
                settings.max_iterations,
                progress,
            )?;
            its = i;
            evaluations += evals;
        }
        let cost: f64 = problem.residuals(&v, &train)?.iter().map(|e| e * e).sum();
        if best.as_ref().is_none_or(|(c, _, _)| cost < *c) {
            best = Some((cost, v, its));
        }
        if best
            .as_ref()
            .is_some_and(|(c, _, _)| c / (m - unknowns) as f64 <= 4.0)
        {
            break;
        }
    }
    if let Some((_, v, its)) = best {
        values = v;
        iterations = its;
    }
    // The statistics at the optimum, from a Jacobian of our own: the keys' covariance is
    // their block of s² (JᵀJ)⁻¹ over keys and start states together (the start states'
    // uncertainty included), and their information the inverse of that block.
    let r = problem.residuals(&values, &train)?;
    let rss: f64 = r.iter().map(|e| e * e).sum();
    let dof = m - unknowns;
    let s2 = rss / dof as f64;
    let (j, steps) = problem.jacobian_and_steps(&values, &train, &bounds)?;
    let jtj = j.transpose() * &j;
    let full = jtj
        .clone()
        .pseudo_inverse(1e-13 * jtj.norm().max(1e-300))
        .map_err(|e| IdentifyError::Fit(e.to_string()))?;
    let mut cov = full.view((0, 0), (p, p)).into_owned() * s2;
    let engine_floor = match start {
        ReplayStart::Rest { .. } => {
            let (floor_cov, floor) = problem.engine_floor(&values, &train, &j, &full, &r)?;
            cov += floor_cov;
            Some(floor)
        }
        ReplayStart::AnyLoggedState => None,
    };
    let widths = DVector::from_iterator(p, bounds.iter().map(|[lo, hi]| hi - lo));
    let w = DMatrix::from_diagonal(&widths);
    // Information about the keys (start states eliminated), each scaled by its range. The
    // cut-off is relative: a noise-free log's covariance can lie far below any absolute one.
    let key_block = full.view((0, 0), (p, p)).into_owned();
    let cut = 1e-13 * key_block.norm().max(1e-300);
    let information = key_block
        .pseudo_inverse(cut)
        .map_err(|e| IdentifyError::Fit(e.to_string()))?;
    let scaled_information = &w * &information * &w;
    let mut singular: Vec<f64> = scaled_information
        .clone()
        .symmetric_eigenvalues()
        .iter()
        .map(|e| e.max(0.0).sqrt())
        .collect();
    singular.sort_by(|a, b| b.total_cmp(a));
    // The floor's covariance is estimated from a few replays: its t quantile is theirs.
    let t = match &engine_floor {
        Some(f) => stats::t_quantile(0.975, dof.min(f.replays) as f64),
        None => stats::t_quantile(0.975, dof as f64),
    };
    let largest = (0..p)
        .map(|c| scaled_information[(c, c)].max(0.0).sqrt())
        .fold(0.0, f64::max);
    let mut parameters = Vec::new();
    for (c, k) in keys.iter().enumerate() {
        let se = cov[(c, c)].max(0.0).sqrt();
        let half = t * se;
        let width = widths[c];
        let column = scaled_information[(c, c)].max(0.0).sqrt();
        let reason = if !steps[c].above_floor() {
            Some(format!(
                "not identifiable from this log: at a step of ±{:.3e}, its effect on the replay ({:.3e}) does not stand above the engine floor ({:.3e}, a replay's departure from one that starts a thousandth of the noise away)",
                steps[c].step, steps[c].effect, steps[c].floor
            ))
        } else if column <= 1e-6 * largest.max(1e-300) || column == 0.0 {
            Some(format!(
                "not identifiable from this log: the log does not excite it (its information is {:.1e} of the largest key's)",
                column / largest.max(1e-300)
            ))
        } else if let Some(side) = [(bounds[c][0], "lower"), (bounds[c][1], "upper")]
            .into_iter()
            .find(|(b, _)| (values[c] - b).abs() <= 1e-6 * width)
        {
            Some(format!(
                "not identified: the fit stops at its {} bound {}; the log asks for a value outside the key's range, so this plant cannot match it through this key",
                side.1, side.0
            ))
        } else if half.is_nan() || half > 0.5 * width {
            Some(format!(
                "not identifiable from this log: its 95% interval, ±{half:.3e}, is wider than half its range {}–{}",
                bounds[c][0], bounds[c][1]
            ))
        } else {
            None
        };
        parameters.push(Parameter {
            key: k.clone(),
            unit: units[c].clone(),
            nominal: nominal[c],
            first_guess: first_guess[c],
            fitted: values[c],
            std_error: se,
            interval: [values[c] - half, values[c] + half],
            bounds: bounds[c],
            identifiable: reason.is_none(),
            reason,
        });
    }
    let correlation = (0..keys.len())
        .map(|a| {
            (0..keys.len())
                .map(|b| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt())
                .collect()
        })
        .collect();
    let (holdout, traces) = if test.segments.is_empty() {
        (Vec::new(), Vec::new())
    } else {
        scores(&problem, &test, &nominal, &values[..p])?
    };
    Ok(Report {
        robot: R::NAME.into(),
        against: settings.against.label().into(),
        parameters,
        correlation,
        singular_values: singular,
        residuals: m,
        dof,
        s2,
        noise: R::STATES
            .iter()
            .zip(&problem.sigma)
            .filter(|(_, s)| s.is_finite())
            .map(|(st, s)| (st.name.to_string(), *s))
            .collect(),
        samples: [n_train, n - n_train],
        segments: [train.len(), test.segments.len()],
        iterations,
        evaluations,
        cost: [cost_before, rss],
        holdout,
        traces,
        engine_floor,
    })
}

/// The robot's fittable keys with their bounds, for messages.
pub fn fittable<R: Robot>() -> String {
    if R::FIT_KEYS.is_empty() {
        return "none (this robot declares no fittable keys)".into();
    }
    R::FIT_KEYS
        .iter()
        .map(|k| format!("{} [{}, {}]", k.key, k.lower, k.upper))
        .collect::<Vec<_>>()
        .join(", ")
}
