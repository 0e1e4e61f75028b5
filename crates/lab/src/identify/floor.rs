//! The engine floor of a plant replayed from rest: how far replays part that differ only
//! by far less than the sensors resolve, and what that adds to each key's covariance.

use super::problem::Problem;
use super::report::EngineFloor;
use super::segments::Segment;
use super::settings::IdentifyError;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Replays of the engine floor.
pub const FLOOR_REPLAYS: usize = 12;

impl<R: Robot> Problem<'_, R> {
    /// The engine floor at the optimum `values`: [`FLOOR_REPLAYS`] replays from start states
    /// moved by a thousandth of each state's noise (far below what a log resolves), and
    /// each one's difference `d` from the fitted replay `r0` carried to the keys as the
    /// least-squares step `−(JᵀJ)⁺ Jᵀ d` would take them (`inverse` is `(JᵀJ)⁺`). Their
    /// covariance, the mean of the steps' outer products, is the floor's share of the keys'
    /// covariance: the log and a replay differ by one such difference, and the steps' mean
    /// is zero by symmetry, so no degree of freedom is spent on it.
    pub fn engine_floor(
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
}

#[cfg(test)]
mod tests {
    use super::super::segments::Segment;
    use super::super::test_robot::{log_of, problem, scenario};

    /// The analytic replay is smooth in its start: replays a thousandth of the noise apart
    /// stay a thousandth of the noise apart, and the floor adds next to nothing to the
    /// mass's uncertainty (its standard error far below the noise's 1e-3-level share).
    #[test]
    fn a_smooth_replay_has_a_floor_of_a_thousandth_of_the_noise() {
        let log = log_of(2.0, 0.0, 1);
        let base = scenario();
        let p = problem(&base, &log, 1);
        let segs = [Segment { start: 0, end: 100 }];
        let mut values = vec![2.0];
        values.extend(p.start_states(&segs));
        let j = p.jacobian(&values, &segs, &[[0.1, 10.0]]).unwrap();
        let jtj = j.transpose() * &j;
        let inverse = jtj.clone().pseudo_inverse(1e-13 * jtj.norm()).unwrap();
        let r0 = p.residuals(&values, &segs).unwrap();
        let (cov, floor) = p.engine_floor(&values, &segs, &j, &inverse, &r0).unwrap();
        assert_eq!(floor.replays, super::FLOOR_REPLAYS);
        for (_, s) in &floor.spread {
            assert!(*s > 0.0 && *s < 1e-5, "{s}");
        }
        assert!(cov[(0, 0)].sqrt() < 1e-5, "{}", cov[(0, 0)]);
    }
}
