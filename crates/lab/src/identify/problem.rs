//! The least-squares problem of a fit: a plant of the robot replayed on a log's inputs,
//! segment by segment, each from its own start state, and every later sample's measured
//! states compared with the log's, divided by their noise levels.

use super::log::Log;
use super::segments::Segment;
use super::settings::{with_values, IdentifyError};
use crate::capabilities::ReplayAt;
use crate::robot::Robot;
use crate::twin::Role;
use nalgebra::DVector;
use rayon::prelude::*;
use std::marker::PhantomData;

/// Largest weighted residual a diverged replay contributes (keeps the optimiser finite).
pub const RESIDUAL_CAP: f64 = 1e6;

/// Per state `measured`, a noise level over the samples `range` of the log: the robust
/// spread of its second differences, `1.4826 · median|Δ²x| / √6` (white noise of σ has
/// second differences of variance 6σ²; a smooth signal adds little at a fast sample rate),
/// at least 1e-9 of the signal's range and 1e-9 of its unit (a signal logged constant, or a
/// noise-free log, would otherwise weigh a rounding error as a miss of many noise units);
/// NaN for a state not measured.
pub fn noise_levels(log: &Log, measured: &[bool], range: std::ops::Range<usize>) -> Vec<f64> {
    let x = &log.x[range];
    (0..measured.len())
        .map(|i| {
            if !measured[i] || x.len() < 3 {
                return f64::NAN;
            }
            let mut d: Vec<f64> = (2..x.len())
                .map(|k| (x[k][i] - 2.0 * x[k - 1][i] + x[k - 2][i]).abs())
                .collect();
            let mid = d.len() / 2;
            let median = *d.select_nth_unstable_by(mid, f64::total_cmp).1;
            let (lo, hi) = x
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x[i]), b.max(x[i]))
                });
            (1.4826 * median / 6f64.sqrt()).max(1e-9 * (hi - lo).max(1.0))
        })
        .collect()
}

/// Replays of the engine floor ([`super::floor`]).
pub const FLOOR_REPLAYS: usize = 12;

/// How many samples a replay steps between two looks at the interruption flag.
const INTERRUPT_EVERY: usize = 64;

/// The replay of one robot on one log. Its unknowns are the keys' values, then every
/// fitted segment's start state (all the robot's states, in order): one vector `values`.
pub struct Problem<'a, R: Robot> {
    /// The scenario the keys are set in.
    pub base: &'a toml::Value,
    /// The log.
    pub log: &'a Log,
    /// Which of its states are compared with the replay (measured, and predicted by it).
    pub measured: Vec<bool>,
    /// The keys fitted.
    pub keys: Vec<String>,
    /// The plant replayed.
    pub role: Role,
    /// Each state's noise level (NaN where not measured).
    pub sigma: Vec<f64>,
    /// Physics steps per log sample.
    pub steps: usize,
    /// Residuals at every `stride`-th sample of a segment.
    pub stride: usize,
    /// Whether the keys' central-difference steps are widened until their effect stands
    /// above the engine floor (plants replayed from rest, [`super::floor`]).
    pub floor_steps: bool,
    /// The robot.
    pub robot: PhantomData<fn() -> R>,
}

impl<R: Robot> Problem<'_, R> {
    /// The number of global (key) parameters.
    pub fn globals(&self) -> usize {
        self.keys.len()
    }

    /// The number of state components.
    pub fn states(&self) -> usize {
        self.measured.len()
    }

    /// The experiment with the keys set to `values`' first entries.
    pub fn experiment(&self, values: &[f64]) -> Result<R, IdentifyError> {
        let tree = with_values(self.base, &self.keys, &values[..self.globals()])?;
        let scenario: R::Scenario = tree
            .try_into()
            .map_err(|e: toml::de::Error| IdentifyError::Settings(e.to_string()))?;
        Ok(R::build(scenario)?)
    }

    /// The fitted segments' start states as parameters: the logged states (0 where a state
    /// is not measured).
    pub fn start_states(&self, segs: &[Segment]) -> Vec<f64> {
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
    pub fn rollout(
        &self,
        exp: &R,
        seg: Segment,
        x0: &DVector<f64>,
    ) -> Result<Vec<DVector<f64>>, IdentifyError> {
        let log = self.log;
        let history = &log.u[..seg.start];
        let no_replay = || {
            IdentifyError::Settings(format!(
                "{} has no replay of its `{}` plant",
                R::NAME,
                self.role.label()
            ))
        };
        let fitting = exp.capabilities().fitting.ok_or_else(no_replay)?;
        let mut plant = fitting
            .replay_plant(ReplayAt {
                role: self.role,
                x: x0,
                history,
            })?
            .ok_or_else(no_replay)?;
        let mut out = Vec::with_capacity(seg.end - seg.start - 1);
        for k in seg.start..seg.end - 1 {
            if (k - seg.start).is_multiple_of(INTERRUPT_EVERY) && crate::twin::interrupt_requested()
            {
                return Err(IdentifyError::Interrupted);
            }
            plant.set_input(&log.u[k]);
            for _ in 0..self.steps {
                plant.step();
            }
            out.push(plant.state());
        }
        Ok(out)
    }

    /// One weighted residual of state `i`.
    pub fn weighted(&self, predicted: f64, logged: f64, i: usize) -> f64 {
        let e = (predicted - logged) / self.sigma[i];
        if e.is_finite() {
            e.clamp(-RESIDUAL_CAP, RESIDUAL_CAP)
        } else {
            RESIDUAL_CAP
        }
    }

    /// The residual block of one segment from start state `x0`: with `anchored`, first
    /// the start state against the logged one, then every following sample.
    pub fn block(
        &self,
        exp: &R,
        seg: Segment,
        x0: &DVector<f64>,
        anchored: bool,
    ) -> Result<Vec<f64>, IdentifyError> {
        let mut r = Vec::new();
        let measured = &self.measured;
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
    pub fn x0(&self, values: &[f64], s: usize) -> DVector<f64> {
        let (p, n) = (self.globals(), self.states());
        DVector::from_column_slice(&values[p + s * n..p + (s + 1) * n])
    }

    /// Weighted residuals of each fitted segment (start states from `values`), in order.
    pub fn residuals(
        &self,
        values: &[f64],
        segs: &[Segment],
    ) -> Result<Vec<Vec<f64>>, IdentifyError> {
        let exp = self.experiment(values)?;
        self.residuals_of(&exp, values, segs)
    }

    /// [`Problem::residuals`] with the experiment `exp` (built from `values`' keys).
    pub fn residuals_of(
        &self,
        exp: &R,
        values: &[f64],
        segs: &[Segment],
    ) -> Result<Vec<Vec<f64>>, IdentifyError> {
        segs.par_iter()
            .enumerate()
            .map(|(s, &seg)| self.block(exp, seg, &self.x0(values, s), true))
            .collect()
    }

    /// The sum of squares of [`Problem::residuals`].
    pub fn cost(&self, values: &[f64], segs: &[Segment]) -> Result<f64, IdentifyError> {
        Ok(super::lm::cost_of(&self.residuals(values, segs)?))
    }

    /// Rows of each fitted segment's block.
    pub fn block_rows(&self, segs: &[Segment]) -> Vec<usize> {
        let measured = self.measured.iter().filter(|m| **m).count();
        segs.iter()
            .map(|s| (1 + (s.end - s.start - 1) / self.stride) * measured)
            .collect()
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
    use super::super::test_robot::{log_of, problem};
    use super::*;

    /// At the true mass and the logged starts of a noise-free log, every residual is the
    /// engine's rounding; a wrong mass shows in every sample after each segment's start.
    #[test]
    fn residuals_vanish_at_the_truth_and_grow_with_the_error() {
        let p = problem(log_of(2.0, 0.0, 1), 1);
        let log = p.log;
        let segs = super::super::segments::segments(0..log.len(), 20);
        let mut values = vec![2.0];
        values.extend(p.start_states(&segs));
        let at_truth = p.residuals(&values, &segs).unwrap();
        let rows: Vec<usize> = at_truth.iter().map(Vec::len).collect();
        assert_eq!(rows, p.block_rows(&segs));
        assert!(
            at_truth.iter().flatten().all(|e| e.abs() < 1e-6),
            "{at_truth:?}"
        );
        values[0] = 2.5;
        let wrong = p.cost(&values, &segs).unwrap();
        assert!(wrong > 1.0, "a 25% mass error costs {wrong}");
    }

    #[test]
    fn noise_levels_read_white_noise_from_second_differences() {
        let mut log = log_of(2.0, 0.0, 1);
        log.add_noise(1e-3, 9);
        let sigma = noise_levels(&log, &[true, true], 0..log.len());
        for s in sigma {
            assert!((s / 1e-3 - 1.0).abs() < 0.2, "{s}");
        }
    }
}
