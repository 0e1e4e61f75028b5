//! The Jacobian of a [`Problem`]'s residuals by finite differences, segment by segment:
//! central differences for the keys (every key's two perturbed experiments replay each
//! segment), forward ones for a segment's start state (its own segment only). Each
//! segment's block is folded into the normal equations ([`Normal`]) as soon as it is made,
//! so that memory stays linear in the log; segments run in parallel.

use super::normal::{BlockShare, Normal};
use super::problem::Problem;
use super::segments::Segment;
use super::settings::IdentifyError;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// A key's central-difference step, as a share of its range.
const KEY_STEP: f64 = 1e-3;
/// The widest step, as a share of its range, of a key of a plant replayed from rest: its
/// replays differ by the engine floor ([`super::report::EngineFloor`]) however small the
/// step, so a step is widened by fours from [`KEY_STEP`] until the key's effect stands above
/// the floor (a sliding car's friction needs no widening, a gripping one's does).
const KEY_STEP_WIDEST: f64 = 0.1;

/// The smallest forward-difference step of a start state, relative to its size: the
/// square root of f32's precision. The engine holds its state in f32, so a step near that
/// precision is rounded when the plant is placed and its difference quotient is mostly
/// rounding; at its square root the rounding and the curvature's error balance.
const START_STEP_FLOOR: f64 = 3.5e-4;

/// The central-difference step a Jacobian took for one key.
#[derive(Clone, Copy, Debug)]
pub struct KeyStep {
    /// The step (the key's unit).
    pub step: f64,
    /// The norm of the difference of the two replays (weighted residual units; NaN where
    /// it was not measured, a step that is never widened).
    pub effect: f64,
    /// The norm of one replay's departure from another that starts a thousandth of the
    /// noise away (0 where replays carry no floor).
    pub floor: f64,
}

impl KeyStep {
    /// Whether the key's effect at this step stands above the engine floor: the difference
    /// of two replays holds two floors, and at ten times their size the key's effect
    /// dominates.
    pub fn above_floor(&self) -> bool {
        self.floor == 0.0 || self.effect >= 10.0 * self.floor
    }
}

/// The Euclidean norm of `a − b`.
pub fn norm_of_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The Euclidean norm of the difference of two sets of segment residuals.
fn blocks_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let squares = a
        .iter()
        .zip(b)
        .map(|(x, y)| norm_of_difference(x, y).powi(2));
    squares.sum::<f64>().sqrt()
}

/// The two experiments of one key's central difference, and the span between them.
struct KeyPair<R> {
    plus: R,
    minus: R,
    span: f64,
}

/// One segment's Jacobian `[A | B]` (keys' columns, then its start state's).
pub struct SegmentJacobian {
    /// The keys' columns.
    pub a: DMatrix<f64>,
    /// The start state's columns.
    pub b: DMatrix<f64>,
}

impl<R: Robot> Problem<'_, R> {
    /// The forward-difference step of start state component `i` at `x`: a tenth of its
    /// noise, and at least [`START_STEP_FLOOR`] of its size.
    fn start_step(&self, i: usize, x: f64) -> f64 {
        let floor = START_STEP_FLOOR * (1.0 + x.abs());
        let h = (0.1 * self.sigma[i]).max(floor);
        if h.is_finite() {
            h
        } else {
            floor
        }
    }

    /// The steps of every key at `values`: a thousandth of its range, widened for a plant
    /// replayed from rest until its effect stands above the engine floor (`base` is the
    /// residuals at `values`).
    fn key_steps(
        &self,
        values: &[f64],
        segs: &[Segment],
        bounds: &[[f64; 2]],
        base: &[Vec<f64>],
    ) -> Result<Vec<KeyStep>, IdentifyError> {
        // Where replays carry an engine floor, the size of one replay's departure from
        // another that differs by far less than the sensors resolve.
        let floor = if self.floor_steps {
            let moved = self.residuals(&self.moved_starts(values, segs, 0), segs)?;
            blocks_difference(&moved, base)
        } else {
            0.0
        };
        (0..self.globals())
            .into_par_iter()
            .map(|j| {
                let [lo, hi] = bounds[j];
                let mut h = KEY_STEP * (hi - lo);
                if !self.floor_steps {
                    return Ok(KeyStep {
                        step: h,
                        effect: f64::NAN,
                        floor,
                    });
                }
                loop {
                    let (a, b) = self.key_pair_values(values, j, h, bounds[j]);
                    let (ra, rb) = (self.residuals(&a, segs)?, self.residuals(&b, segs)?);
                    let step = KeyStep {
                        step: h,
                        effect: blocks_difference(&ra, &rb),
                        floor,
                    };
                    // A step whose effect the floor could fake is widened (at most to
                    // KEY_STEP_WIDEST of the range).
                    if step.above_floor() || h * 4.0 > KEY_STEP_WIDEST * (hi - lo) {
                        return Ok(step);
                    }
                    h *= 4.0;
                }
            })
            .collect()
    }

    /// `values` with key `j` moved by `±h`, each within its bounds.
    fn key_pair_values(
        &self,
        values: &[f64],
        j: usize,
        h: f64,
        [lo, hi]: [f64; 2],
    ) -> (Vec<f64>, Vec<f64>) {
        let (mut a, mut b) = (values.to_vec(), values.to_vec());
        a[j] = (values[j] + h).min(hi);
        b[j] = (values[j] - h).max(lo);
        (a, b)
    }

    /// The experiments of every key's central difference at `values`.
    fn key_pairs(
        &self,
        values: &[f64],
        bounds: &[[f64; 2]],
        steps: &[KeyStep],
    ) -> Result<Vec<KeyPair<R>>, IdentifyError> {
        (0..self.globals())
            .into_par_iter()
            .map(|j| {
                let (a, b) = self.key_pair_values(values, j, steps[j].step, bounds[j]);
                Ok(KeyPair {
                    plus: self.experiment(&a)?,
                    minus: self.experiment(&b)?,
                    span: a[j] - b[j],
                })
            })
            .collect()
    }

    /// The Jacobian of segment `s` (start `x0`), whose residuals are `base`: the keys'
    /// columns from their experiment pairs, the start state's by forward differences on
    /// `exp`.
    fn segment_jacobian(
        &self,
        exp: &R,
        pairs: &[KeyPair<R>],
        seg: Segment,
        x0: &DVector<f64>,
        base: &[f64],
    ) -> Result<SegmentJacobian, IdentifyError> {
        let (p, n, m) = (self.globals(), self.states(), base.len());
        let mut a = DMatrix::zeros(m, p);
        for (j, pair) in pairs.iter().enumerate() {
            let plus = self.block(&pair.plus, seg, x0, true)?;
            let minus = self.block(&pair.minus, seg, x0, true)?;
            for r in 0..m {
                a[(r, j)] = (plus[r] - minus[r]) / pair.span;
            }
        }
        let mut b = DMatrix::zeros(m, n);
        for i in 0..n {
            let h = self.start_step(i, x0[i]);
            let mut moved = x0.clone();
            moved[i] += h;
            let r = self.block(exp, seg, &moved, true)?;
            for row in 0..m {
                b[(row, i)] = (r[row] - base[row]) / h;
            }
        }
        Ok(SegmentJacobian { a, b })
    }

    /// The Jacobian of segment `seg`'s residuals (`base`, from start `x0`) in its start
    /// state alone, the keys held at `exp`'s.
    pub fn start_jacobian(
        &self,
        exp: &R,
        seg: Segment,
        x0: &DVector<f64>,
        base: &[f64],
    ) -> Result<DMatrix<f64>, IdentifyError> {
        Ok(self.segment_jacobian(exp, &[], seg, x0, base)?.b)
    }

    /// The normal equations of the residuals of `segs` at `values` (keys within `bounds`),
    /// whose residuals are `base`, and the step each key's column took. With `visit`, each
    /// segment's Jacobian is handed over too, with the segment's index (the engine floor's
    /// pass).
    pub fn normal_equations<T: Send>(
        &self,
        values: &[f64],
        segs: &[Segment],
        bounds: &[[f64; 2]],
        base: &[Vec<f64>],
        visit: impl Fn(usize, &SegmentJacobian) -> Result<T, IdentifyError> + Sync,
    ) -> Result<(Normal, Vec<KeyStep>, Vec<T>), IdentifyError> {
        let p = self.globals();
        let steps = self.key_steps(values, segs, bounds, base)?;
        let pairs = self.key_pairs(values, bounds, &steps)?;
        let exp = self.experiment(values)?;
        type Part<T> = (BlockShare, DMatrix<f64>, DVector<f64>, T);
        let parts: Vec<Part<T>> = segs
            .par_iter()
            .enumerate()
            .map(|(s, &seg)| {
                let x0 = self.x0(values, s);
                let jac = self.segment_jacobian(&exp, &pairs, seg, &x0, &base[s])?;
                let (share, u, g) = BlockShare::of(&jac.a, &jac.b, &base[s]);
                Ok((share, u, g, visit(s, &jac)?))
            })
            .collect::<Result<_, IdentifyError>>()?;
        let mut normal = Normal {
            u: DMatrix::zeros(p, p),
            g: DVector::zeros(p),
            blocks: Vec::with_capacity(parts.len()),
        };
        let mut visited = Vec::with_capacity(parts.len());
        for (share, u, g, t) in parts {
            normal.u += u;
            normal.g += g;
            normal.blocks.push(share);
            visited.push(t);
        }
        Ok((normal, steps, visited))
    }
}

#[cfg(test)]
mod tests {
    use super::super::segments::segments;
    use super::super::test_robot::{log_of, problem};
    use super::*;

    /// The normal equations against a Jacobian taken by hand: each key's column a central
    /// difference with a step ten times smaller, each start state's a forward difference,
    /// laid out whole; `U`, `W_s`, `V_s` and the gradient must be its blocks.
    #[test]
    fn the_normal_equations_are_the_blocks_of_the_whole_jacobian() {
        let p = problem(log_of(2.0, 1e-3, 1), 1);
        let segs = segments(0..60, 20);
        let mut values = vec![1.8];
        values.extend(p.start_states(&segs));
        let bounds = [[0.1, 10.0]];
        let r0 = p.residuals(&values, &segs).unwrap();
        let (normal, steps, _) = p
            .normal_equations(&values, &segs, &bounds, &r0, |_, _| Ok(()))
            .unwrap();
        assert!(steps[0].above_floor());
        // The whole Jacobian, column by column.
        let flat = |r: &[Vec<f64>]| r.concat();
        let m = flat(&r0).len();
        let mut j = DMatrix::zeros(m, values.len());
        for c in 0..values.len() {
            let h = if c == 0 { 1e-3 } else { 1e-4 };
            let mut v = values.clone();
            v[c] += h;
            let plus = flat(&p.residuals(&v, &segs).unwrap());
            if c == 0 {
                v[c] -= 2.0 * h;
            } else {
                v[c] -= h;
            }
            let other = flat(&p.residuals(&v, &segs).unwrap());
            let span = if c == 0 { 2.0 * h } else { h };
            for r in 0..m {
                j[(r, c)] = (plus[r] - other[r]) / span;
            }
        }
        let jtj = j.transpose() * &j;
        let g = j.transpose() * DVector::from_vec(flat(&r0));
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * (1.0 + b.abs());
        assert!(
            close(normal.u[(0, 0)], jtj[(0, 0)]),
            "{} {}",
            normal.u[(0, 0)],
            jtj[(0, 0)]
        );
        assert!(close(normal.g[0], g[0]));
        for (s, b) in normal.blocks.iter().enumerate() {
            for i in 0..2 {
                assert!(close(b.w[(0, i)], jtj[(0, 1 + 2 * s + i)]), "W {s} {i}");
                assert!(close(b.g[i], g[1 + 2 * s + i]), "g {s} {i}");
                for k in 0..2 {
                    let dense = jtj[(1 + 2 * s + i, 1 + 2 * s + k)];
                    assert!(close(b.v[(i, k)], dense), "V {s} {i} {k}");
                }
            }
            // A start state touches only its own segment: its cross terms with the other
            // segments' start states are zero in the whole matrix.
            for other in (0..3).filter(|o| *o != s) {
                assert_eq!(jtj[(1 + 2 * s, 1 + 2 * other)], 0.0);
            }
        }
    }
}
