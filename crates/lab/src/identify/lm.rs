//! Levenberg–Marquardt on a least-squares problem in blocks ([`BlockProblem`]), the keys
//! kept within their bounds, every step solved through the block elimination of
//! [`super::normal`]; and how it ended ([`Ended`]), which the report states.
//!
//! The damping is Marquardt's (λ times the diagonal of `JᵀJ`) and it is updated as Nielsen
//! does: after a step whose gain ratio `ρ` (actual over predicted reduction) is positive,
//! `λ ← λ · max(1/3, 1 − (2ρ − 1)³)`; after a rejected one `λ ← λ ν`, `ν ← 2ν`. A step
//! that would take a key past a bound stops the key at it. It ends:
//! - converged on the cost: an accepted step whose actual and predicted reductions are both
//!   below [`CHI2_TOL`] of the residual variance `s² = cost / dof`: what is left to gain
//!   would move no estimate by more than a tenth of its standard error;
//! - converged on the step: a step shorter than `xtol` of the unknowns (both scaled by the
//!   diagonal of `JᵀJ`);
//! - converged on the gradient: every column of the Jacobian at least as orthogonal to the
//!   residuals as `gtol` (MINPACK's `gnorm`);
//! - at the iteration limit;
//! - without progress: no damping up to `λ = 1e16` gives a step that lowers the cost, and
//!   some step promised more than the cost tolerance (when none did, the cost has converged
//!   and rounding hid the rest).

use super::normal::{Normal, Step};
use super::settings::IdentifyError;

/// Cost reduction, as a share of the residual variance `s²`, below which a fit has
/// converged: a change of `δ` in an estimate changes the cost by `(δ / σ)² s²`, so this
/// share is a change of a tenth of the estimate's standard error `σ`.
pub const CHI2_TOL: f64 = 1e-2;
/// Relative step length below which a fit has converged.
pub const XTOL: f64 = 1e-8;
/// Largest cosine between the residuals and a Jacobian column at a converged fit.
pub const GTOL: f64 = 1e-10;
/// Damping beyond which no step is tried any more.
const LAMBDA_MAX: f64 = 1e16;

/// A least-squares problem in blocks: `p` keys shared by every block, within bounds, and
/// `n` local unknowns per block. Its unknowns are one vector: the keys, then each block's.
pub trait BlockProblem {
    /// The keys' bounds (their number is `p`).
    fn bounds(&self) -> &[[f64; 2]];
    /// Each block's residuals at `values`.
    fn residuals(&self, values: &[f64]) -> Result<Vec<Vec<f64>>, IdentifyError>;
    /// The normal equations at `values`, whose residuals are `residuals`.
    fn normal(&self, values: &[f64], residuals: &[Vec<f64>]) -> Result<Normal, IdentifyError>;
    /// The degrees of freedom of the residuals (their number less the unknowns').
    fn dof(&self) -> usize;
    /// Hears every accepted step (its cost), for progress reports.
    fn progress(&self, _iteration: usize, _cost: f64, _values: &[f64]) {}
}

/// The sum of squares of every block's residuals.
pub fn cost_of(residuals: &[Vec<f64>]) -> f64 {
    residuals.iter().flatten().map(|e| e * e).sum()
}

/// What a converged fit met.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// The cost reduction fell below [`CHI2_TOL`] of the residual variance.
    Cost,
    /// The relative step fell below [`XTOL`].
    Step,
    /// The gradient's cosine fell below [`GTOL`].
    Gradient,
}

/// How a fit ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "ended", content = "on", rename_all = "snake_case")]
pub enum Ended {
    /// It converged, on this criterion.
    Converged(Criterion),
    /// It stopped at the iteration limit.
    IterationLimit,
    /// No step lowered the cost any more.
    NoProgress,
}

impl Ended {
    /// Whether the fit converged.
    pub fn converged(&self) -> bool {
        matches!(self, Ended::Converged(_))
    }

    /// What happened, in a few words (`stopped at the iteration limit`).
    pub fn describe_briefly(&self) -> &'static str {
        match self {
            Ended::Converged(Criterion::Cost) => "converged on the cost",
            Ended::Converged(Criterion::Step) => "converged on the step",
            Ended::Converged(Criterion::Gradient) => "converged on the gradient",
            Ended::IterationLimit => "stopped at the iteration limit",
            Ended::NoProgress => "stopped when no step lowered the cost",
        }
    }

    /// One line for people.
    pub fn describe(&self, iterations: usize) -> String {
        let n = match iterations {
            1 => "1 iteration".to_string(),
            n => format!("{n} iterations"),
        };
        match self {
            Ended::Converged(Criterion::Cost) => format!(
                "converged in {n}: the cost changed by less than {CHI2_TOL} of the residual variance"
            ),
            Ended::Converged(Criterion::Step) => {
                format!("converged in {n}: the step fell below {XTOL:e} of the unknowns")
            }
            Ended::Converged(Criterion::Gradient) => {
                format!("converged in {n}: the gradient vanished (cosine below {GTOL:e})")
            }
            Ended::IterationLimit => {
                format!("did not converge: it stopped at the iteration limit, after {n}")
            }
            Ended::NoProgress => {
                format!("did not converge: after {n} no step lowered the cost any more")
            }
        }
    }
}

/// Where a minimisation ended.
#[derive(Clone, Debug)]
pub struct Minimum {
    /// The unknowns.
    pub values: Vec<f64>,
    /// Each block's residuals there.
    pub residuals: Vec<Vec<f64>>,
    /// Their sum of squares.
    pub cost: f64,
    /// Iterations (Jacobians).
    pub iterations: usize,
    /// Cost evaluations (each a replay of every block).
    pub evaluations: usize,
    /// How it ended.
    pub ended: Ended,
}

/// `values` moved by `step`, each key stopped at its bounds.
fn moved(values: &[f64], step: &Step, bounds: &[[f64; 2]]) -> Vec<f64> {
    let p = bounds.len();
    let mut v = values.to_vec();
    for (i, [lo, hi]) in bounds.iter().enumerate() {
        v[i] = (v[i] + step.keys[i]).clamp(*lo, *hi);
    }
    let mut at = p;
    for d in &step.blocks {
        for x in d.iter() {
            v[at] += x;
            at += 1;
        }
    }
    v
}

/// The step actually taken from `from` to `to`, in [`Step`]'s blocks.
fn taken(from: &[f64], to: &[f64], like: &Step) -> Step {
    let p = like.keys.len();
    let keys = nalgebra::DVector::from_iterator(p, (0..p).map(|i| to[i] - from[i]));
    let mut at = p;
    let blocks = like
        .blocks
        .iter()
        .map(|d| {
            let b = nalgebra::DVector::from_iterator(
                d.len(),
                (at..at + d.len()).map(|i| to[i] - from[i]),
            );
            at += d.len();
            b
        })
        .collect();
    Step { keys, blocks }
}

/// Levenberg–Marquardt from `start`, at most `max_iterations` Jacobians (module docs).
pub fn minimise(
    problem: &dyn BlockProblem,
    start: &[f64],
    max_iterations: usize,
) -> Result<Minimum, IdentifyError> {
    let bounds = problem.bounds();
    let mut values: Vec<f64> = start.to_vec();
    for (v, [lo, hi]) in values.iter_mut().zip(bounds) {
        *v = v.clamp(*lo, *hi);
    }
    let mut residuals = problem.residuals(&values)?;
    let mut cost = cost_of(&residuals);
    let mut evaluations = 1;
    let (mut lambda, mut nu) = (1e-3, 2.0);
    let mut iterations = 0;
    let ended = loop {
        if iterations >= max_iterations {
            break Ended::IterationLimit;
        }
        let normal = problem.normal(&values, &residuals)?;
        evaluations += 1;
        iterations += 1;
        if cost == 0.0 || normal.gradient_cosine(cost) <= GTOL {
            break Ended::Converged(Criterion::Gradient);
        }
        let scale = {
            let unscaled: Vec<f64> = values.clone();
            let step = taken(&vec![0.0; unscaled.len()], &unscaled, &normal.step(0.0));
            normal.scaled_length(&step)
        };
        let tolerance = CHI2_TOL * cost / problem.dof().max(1) as f64;
        // The largest reduction any tried step promised.
        let mut promised = 0.0_f64;
        let accepted = loop {
            if lambda > LAMBDA_MAX {
                break None;
            }
            let step = normal.step(lambda);
            let trial = moved(&values, &step, bounds);
            let real = taken(&values, &trial, &step);
            if normal.scaled_length(&real) <= XTOL * (scale + XTOL) {
                break Some((trial, None));
            }
            let predicted = -(2.0 * normal.gradient_dot(&real) + normal.curvature(&real));
            promised = promised.max(predicted);
            let trial_residuals = problem.residuals(&trial)?;
            evaluations += 1;
            let trial_cost = cost_of(&trial_residuals);
            let actual = cost - trial_cost;
            if actual > 0.0 && predicted > 0.0 {
                let rho = actual / predicted;
                lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                break Some((
                    trial,
                    Some((trial_residuals, trial_cost, actual, predicted)),
                ));
            }
            lambda *= nu;
            nu *= 2.0;
        };
        match accepted {
            // Rounding hides a gain too small to matter: the cost has converged.
            None if promised <= tolerance => break Ended::Converged(Criterion::Cost),
            None => break Ended::NoProgress,
            Some((_, None)) => break Ended::Converged(Criterion::Step),
            Some((trial, Some((trial_residuals, trial_cost, actual, predicted)))) => {
                values = trial;
                residuals = trial_residuals;
                cost = trial_cost;
                problem.progress(iterations, cost, &values);
                if actual <= tolerance && predicted <= tolerance {
                    break Ended::Converged(Criterion::Cost);
                }
            }
        }
    };
    Ok(Minimum {
        values,
        residuals,
        cost,
        iterations,
        evaluations,
        ended,
    })
}

#[cfg(test)]
mod tests {
    use super::super::normal::BlockShare;
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// Exponential decays `y = k (1 + c_s) e^{−t}` in three blocks, one shared key `k` in
    /// `[0, 10]` and a local `c_s` per block: nonlinear in neither, but a test of the
    /// solver's bookkeeping; with the data made at k = 2 and c = (0.1, −0.2, 0.3), the fit
    /// from k = 5, c = 0 lands on them.
    struct Decays {
        bounds: [[f64; 2]; 1],
        data: Vec<Vec<f64>>,
        t: Vec<f64>,
    }

    impl Decays {
        fn new(upper: f64) -> Self {
            let t: Vec<f64> = (0..8).map(|i| 0.25 * i as f64).collect();
            let data = [0.1, -0.2, 0.3]
                .iter()
                .map(|c| t.iter().map(|t| 2.0 * (1.0 + c) * (-t).exp()).collect())
                .collect();
            Self {
                bounds: [[0.0, upper]],
                data,
                t,
            }
        }
    }

    impl BlockProblem for Decays {
        fn bounds(&self) -> &[[f64; 2]] {
            &self.bounds
        }
        fn dof(&self) -> usize {
            3 * 8 - 4
        }
        fn residuals(&self, v: &[f64]) -> Result<Vec<Vec<f64>>, IdentifyError> {
            Ok((0..3)
                .map(|s| {
                    let t = self.t.iter().zip(&self.data[s]);
                    t.map(|(t, y)| v[0] * (1.0 + v[1 + s]) * (-t).exp() - y)
                        .collect()
                })
                .collect())
        }
        fn normal(&self, v: &[f64], r: &[Vec<f64>]) -> Result<Normal, IdentifyError> {
            let mut normal = Normal {
                u: DMatrix::zeros(1, 1),
                g: DVector::zeros(1),
                blocks: Vec::new(),
            };
            for s in 0..3 {
                let e: Vec<f64> = self.t.iter().map(|t| (-t).exp()).collect();
                let a = DMatrix::from_fn(e.len(), 1, |i, _| (1.0 + v[1 + s]) * e[i]);
                let b = DMatrix::from_fn(e.len(), 1, |i, _| v[0] * e[i]);
                let (share, u, g) = BlockShare::of(&a, &b, &r[s]);
                normal.u += u;
                normal.g += g;
                normal.blocks.push(share);
            }
            Ok(normal)
        }
    }

    #[test]
    fn it_converges_on_the_minimum_and_says_so() {
        let problem = Decays::new(10.0);
        let m = minimise(&problem, &[5.0, 0.0, 0.0, 0.0], 100).unwrap();
        assert!(m.ended.converged(), "{:?}", m.ended);
        // k (1 + c_s) is what the data fix; with k free it moves along the valley, so check
        // the products and a cost at rounding.
        for (s, c) in [0.1, -0.2, 0.3].iter().enumerate() {
            assert!((m.values[0] * (1.0 + m.values[1 + s]) - 2.0 * (1.0 + c)).abs() < 1e-6);
        }
        assert!(m.cost < 1e-12, "{}", m.cost);
    }

    #[test]
    fn a_fit_cut_short_says_it_stopped_at_the_limit() {
        let problem = Decays::new(10.0);
        let m = minimise(&problem, &[5.0, 0.0, 0.0, 0.0], 1).unwrap();
        assert_eq!(m.ended, Ended::IterationLimit);
        assert_eq!(m.iterations, 1);
        let none = minimise(&problem, &[5.0, 0.0, 0.0, 0.0], 0).unwrap();
        assert_eq!((none.ended, none.values[0]), (Ended::IterationLimit, 5.0));
        assert!(!none.ended.converged());
        assert!(Ended::IterationLimit
            .describe(1)
            .contains("did not converge"));
    }

    /// A bound the optimum lies beyond: the key stops at it.
    #[test]
    fn a_key_stops_at_its_bound() {
        let problem = Decays::new(1.5);
        let m = minimise(&problem, &[1.0, 0.0, 0.0, 0.0], 100).unwrap();
        assert!(m.values[0] <= 1.5);
        assert!(
            m.ended.converged() || m.ended == Ended::NoProgress,
            "{:?}",
            m.ended
        );
    }

    /// A cost no step lowers, whose Jacobian still shows a gradient `g` (as finite
    /// differences of a rounded replay do): 100 residuals of 1 (cost 100, s² = 100/99).
    struct Flat {
        g: f64,
    }

    impl BlockProblem for Flat {
        fn bounds(&self) -> &[[f64; 2]] {
            &[[-1e3, 1e3]]
        }
        fn dof(&self) -> usize {
            99
        }
        fn residuals(&self, _v: &[f64]) -> Result<Vec<Vec<f64>>, IdentifyError> {
            Ok(vec![vec![1.0; 100]])
        }
        fn normal(&self, _v: &[f64], _r: &[Vec<f64>]) -> Result<Normal, IdentifyError> {
            Ok(Normal {
                u: DMatrix::from_element(1, 1, 1.0),
                g: DVector::from_element(1, self.g),
                blocks: Vec::new(),
            })
        }
    }

    /// When no step lowers the cost, the largest reduction any step promised decides: below
    /// the cost tolerance (`CHI2_TOL s²` ≈ 0.0101 here; a step of `−g` promises `g²`) the
    /// gain rounding hid would not matter and the fit has converged; above it the fit is
    /// stuck.
    #[test]
    fn a_cost_no_step_lowers_is_converged_only_when_the_promised_gain_is_negligible() {
        let m = minimise(&Flat { g: 0.05 }, &[0.0], 10).unwrap();
        assert_eq!(m.ended, Ended::Converged(Criterion::Cost));
        let m = minimise(&Flat { g: 1.0 }, &[0.0], 10).unwrap();
        assert_eq!(m.ended, Ended::NoProgress);
    }
}
