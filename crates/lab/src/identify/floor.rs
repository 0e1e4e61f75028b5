//! The engine floor: how far replays part that differ only by far less than the sensors
//! resolve, and what that adds to each key's covariance. Measured for every plant at the
//! optimum, in the same pass as the last Jacobian: a smooth plant's replays part by as
//! little as they were moved, and its start states take that up, so its floor adds
//! nothing; a contact-rich plant's path can hang on rounding (which contacts a step keeps).

use super::jacobian::KeyStep;
use super::normal::Normal;
use super::problem::Problem;
use super::report::EngineFloor;
use super::segments::Segment;
use super::settings::IdentifyError;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};

pub use super::problem::FLOOR_REPLAYS;

/// What one segment's floor replays give: per replay `e`, `A_sᵀ d_s` and `B_sᵀ d_s` of its
/// difference `d_s` from the fitted replay, and the sum of squares of `d_s` per measured
/// state with the number of rows per state.
struct SegmentFloor {
    a_d: Vec<DVector<f64>>,
    b_d: Vec<DVector<f64>>,
    squares: Vec<f64>,
    rows: usize,
}

/// The statistics pass at the optimum: the normal equations, each key's step, and the
/// floor's covariance of the keys with what it says.
pub struct AtOptimum {
    /// The normal equations at the optimum.
    pub normal: Normal,
    /// The keys' finite-difference steps.
    pub steps: Vec<KeyStep>,
    /// The floor's share of the keys' covariance.
    pub floor_covariance: DMatrix<f64>,
    /// The floor, for the report.
    pub floor: EngineFloor,
}

impl<R: Robot> Problem<'_, R> {
    /// The statistics pass at the optimum `values`, whose residuals are `base`: the last
    /// Jacobian, and [`FLOOR_REPLAYS`] replays of every segment from start states moved by
    /// a thousandth of each state's noise (far below what a log resolves), each one's
    /// difference `d` from the fitted replay carried to the keys as the least-squares step
    /// `−(JᵀJ)⁻¹ Jᵀ d` would take them. Their covariance, the mean of the steps' outer
    /// products, is the floor's share of the keys' covariance: the log and a replay differ
    /// by one such difference, and the steps' mean is zero by symmetry, so no degree of
    /// freedom is spent on it.
    pub fn at_optimum(
        &self,
        values: &[f64],
        segs: &[Segment],
        bounds: &[[f64; 2]],
        base: &[Vec<f64>],
    ) -> Result<AtOptimum, IdentifyError> {
        let (p, n) = (self.globals(), self.states());
        let measured: Vec<usize> = (0..n).filter(|i| self.measured[*i]).collect();
        let moved: Vec<Vec<f64>> = (0..FLOOR_REPLAYS)
            .map(|e| self.moved_starts(values, segs, e))
            .collect();
        let exp = self.experiment(values)?;
        let (normal, steps, floors) =
            self.normal_equations(values, segs, bounds, base, |s, jac| {
                let mut floor = SegmentFloor {
                    a_d: Vec::with_capacity(FLOOR_REPLAYS),
                    b_d: Vec::with_capacity(FLOOR_REPLAYS),
                    squares: vec![0.0; measured.len()],
                    rows: 0,
                };
                for v in &moved {
                    let r = self.block(&exp, segs[s], &self.x0(v, s), true)?;
                    let d =
                        DVector::from_iterator(r.len(), r.iter().zip(&base[s]).map(|(a, b)| a - b));
                    floor.a_d.push(jac.a.transpose() * &d);
                    floor.b_d.push(jac.b.transpose() * &d);
                    // Rows are the measured states in turn (the anchor row included).
                    for (row, x) in d.iter().enumerate() {
                        floor.squares[row % measured.len().max(1)] += x * x;
                    }
                    floor.rows += d.len() / measured.len().max(1);
                }
                Ok(floor)
            })?;
        let mut floor_covariance = DMatrix::zeros(p, p);
        for e in 0..FLOOR_REPLAYS {
            let a_d = floors
                .iter()
                .fold(DVector::zeros(p), |sum, f| sum + &f.a_d[e]);
            let b_d: Vec<DVector<f64>> = floors.iter().map(|f| f.b_d[e].clone()).collect();
            let keys = normal.key_step_of(&a_d, &b_d);
            floor_covariance += &keys * keys.transpose() / FLOOR_REPLAYS as f64;
        }
        let rows: usize = floors.iter().map(|f| f.rows).sum();
        let spread = measured
            .iter()
            .enumerate()
            .map(|(k, i)| {
                let squares: f64 = floors.iter().map(|f| f.squares[k]).sum();
                let rms = (squares / rows.max(1) as f64).sqrt();
                (R::STATES[*i].name.to_string(), self.sigma[*i] * rms)
            })
            .collect();
        let std_error = (0..p)
            .map(|c| floor_covariance[(c, c)].max(0.0).sqrt())
            .collect();
        Ok(AtOptimum {
            normal,
            steps,
            floor_covariance,
            floor: EngineFloor {
                replays: FLOOR_REPLAYS,
                spread,
                std_error,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::segments::{segments, Segment};
    use super::super::test_robot::{log_of, problem};

    /// The analytic replay is smooth in its start: replays a thousandth of the noise apart
    /// stay a thousandth of the noise apart, and the start states take the difference up, so
    /// the floor adds next to nothing to the mass's uncertainty.
    #[test]
    fn a_smooth_replay_has_a_floor_of_a_thousandth_of_the_noise() {
        let p = problem(log_of(2.0, 0.0, 1), 1);
        for segs in [vec![Segment { start: 0, end: 100 }], segments(0..100, 25)] {
            let mut values = vec![2.0];
            values.extend(p.start_states(&segs));
            let r0 = p.residuals(&values, &segs).unwrap();
            let at = p.at_optimum(&values, &segs, &[[0.1, 10.0]], &r0).unwrap();
            assert_eq!(at.floor.replays, super::FLOOR_REPLAYS);
            for (_, s) in &at.floor.spread {
                assert!(*s > 0.0 && *s < 1e-5, "{s}");
            }
            let noise = at.normal.key_covariance_per_unit_variance()[(0, 0)].sqrt();
            let floor = at.floor_covariance[(0, 0)].sqrt();
            assert!(
                floor < 1e-3 * noise,
                "floor {floor} against {noise} per unit of s²"
            );
        }
    }
}
