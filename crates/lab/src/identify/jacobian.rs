//! The Jacobian of a [`Problem`]'s residuals by finite differences, every replay in
//! parallel: central differences for the keys (each key's column replays every segment),
//! forward ones for the start states (a start state's column replays only its own segment).

use super::floor::FLOOR_REPLAYS;
use super::problem::Problem;
use super::segments::Segment;
use super::settings::IdentifyError;
use crate::robot::Robot;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// A key's central-difference step, as a share of its range.
const KEY_STEP: f64 = 1e-3;
/// The widest step, as a share of its range, of a key of a plant replayed from rest: its
/// replays differ by the engine floor ([`super::report::EngineFloor`]) however small the
/// step, so a step is widened by fours from [`KEY_STEP`] until the key's effect stands above
/// the floor (a sliding car's friction needs no widening, a gripping one's does).
const KEY_STEP_WIDEST: f64 = 0.1;

/// The central-difference step a Jacobian took for one key.
#[derive(Clone, Copy, Debug)]
pub struct KeyStep {
    /// The step (the key's unit).
    pub step: f64,
    /// The norm of the difference of the two replays (weighted residual units).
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
        self.effect >= 10.0 * self.floor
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

/// A start state's Jacobian column: `(segment, state component, its segment's rows)`.
type StartColumn = (usize, usize, Vec<f64>);

impl<R: Robot> Problem<'_, R> {
    /// The Jacobian of the residuals of `segs` at `values` (keys within `bounds`).
    pub fn jacobian(
        &self,
        values: &[f64],
        segs: &[Segment],
        bounds: &[[f64; 2]],
    ) -> Result<DMatrix<f64>, IdentifyError> {
        Ok(self.jacobian_and_steps(values, segs, bounds)?.0)
    }

    /// The Jacobian ([`Problem::jacobian`]) and, per key, the step it took.
    pub fn jacobian_and_steps(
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
                    // KEY_STEP_WIDEST of the range).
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
    pub fn moved_starts(&self, values: &[f64], segs: &[Segment], e: usize) -> Vec<f64> {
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
}

#[cfg(test)]
mod tests {
    use super::super::segments::segments;
    use super::super::test_robot::{log_of, problem, scenario};

    /// The key's column against a central difference taken by hand with a step ten times
    /// smaller, and a start state's against its own forward difference: the Jacobian's
    /// layout (keys first, then each segment's start state in its own rows only).
    #[test]
    fn the_jacobian_columns_are_the_residuals_derivatives_in_their_own_rows() {
        let log = log_of(2.0, 1e-3, 1);
        let base = scenario();
        let p = problem(&base, &log, 1);
        let segs = segments(0..60, 20);
        let mut values = vec![1.8];
        values.extend(p.start_states(&segs));
        let j = p.jacobian(&values, &segs, &[[0.1, 10.0]]).unwrap();
        assert_eq!(
            j.shape(),
            (3 * 20 * 2, 1 + 3 * 2),
            "3 segments of 20 rows of 2 states"
        );
        let h = 1e-3;
        let (mut a, mut b) = (values.clone(), values.clone());
        a[0] += h;
        b[0] -= h;
        let (ra, rb) = (
            p.residuals(&a, &segs).unwrap(),
            p.residuals(&b, &segs).unwrap(),
        );
        for r in 0..j.nrows() {
            let by_hand = (ra[r] - rb[r]) / (2.0 * h);
            assert!(
                (j[(r, 0)] - by_hand).abs() <= 1e-3 * (1.0 + by_hand.abs()),
                "row {r}"
            );
        }
        // Segment 1's start velocity (column 1 + 2 + 1) touches only segment 1's rows.
        let rows = p.block_rows(&segs);
        let column = j.column(4);
        let outside = (0..rows[0]).chain(rows[0] + rows[1]..j.nrows());
        assert!(outside.map(|r| column[r]).all(|v| v == 0.0));
        assert!(column.iter().any(|v| *v != 0.0));
    }
}
