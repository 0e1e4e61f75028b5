//! The least-squares problem of a fit: a plant of the robot replayed on a log's inputs,
//! segment by segment, each from its own start state, and every later sample's measured
//! states compared with the log's, divided by their noise levels.

use super::log::Log;
use super::segments::Segment;
use super::settings::{with_values, IdentifyError};
use crate::robot::Robot;
use crate::twin::Role;
use nalgebra::DVector;
use rayon::prelude::*;
use std::marker::PhantomData;

/// Largest weighted residual a diverged replay contributes (keeps the optimiser finite).
pub const RESIDUAL_CAP: f64 = 1e6;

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

/// The replay of one robot on one log. Its unknowns are the keys' values, then every
/// fitted segment's start state (all the robot's states, in order): one vector `values`.
pub struct Problem<'a, R: Robot> {
    /// The scenario the keys are set in.
    pub base: &'a toml::Value,
    /// The log.
    pub log: &'a Log,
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
        self.log.measured.len()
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
            .replay_plant(self.role, x0, history)?
            .ok_or_else(no_replay)?;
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
    pub fn x0(&self, values: &[f64], s: usize) -> DVector<f64> {
        let (p, n) = (self.globals(), self.states());
        DVector::from_column_slice(&values[p + s * n..p + (s + 1) * n])
    }

    /// Weighted residuals of the fitted segments (start states from `values`), in order.
    pub fn residuals(&self, values: &[f64], segs: &[Segment]) -> Result<Vec<f64>, IdentifyError> {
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

    /// The sum of squares of [`Problem::residuals`].
    pub fn cost(&self, values: &[f64], segs: &[Segment]) -> Result<f64, IdentifyError> {
        Ok(self.residuals(values, segs)?.iter().map(|e| e * e).sum())
    }

    /// Rows of each fitted segment's block.
    pub fn block_rows(&self, segs: &[Segment]) -> Vec<usize> {
        let measured = self.log.measured.iter().filter(|m| **m).count();
        segs.iter()
            .map(|s| (1 + (s.end - s.start - 1) / self.stride) * measured)
            .collect()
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
        let log = log_of(2.0, 0.0, 1);
        let base = super::super::test_robot::scenario();
        let p = problem(&base, &log, 1);
        let segs = super::super::segments::segments(0..log.len(), 20);
        let mut values = vec![2.0];
        values.extend(p.start_states(&segs));
        let at_truth = p.residuals(&values, &segs).unwrap();
        assert_eq!(at_truth.len(), p.block_rows(&segs).iter().sum::<usize>());
        assert!(at_truth.iter().all(|e| e.abs() < 1e-6), "{at_truth:?}");
        values[0] = 2.5;
        let wrong = p.cost(&values, &segs).unwrap();
        assert!(wrong > 1.0, "a 25% mass error costs {wrong}");
    }

    #[test]
    fn noise_levels_read_white_noise_from_second_differences() {
        let log = log_of(2.0, 0.0, 1).with_noise(1e-3, 9);
        let sigma = noise_levels(&log);
        for s in sigma {
            assert!((s / 1e-3 - 1.0).abs() < 0.2, "{s}");
        }
    }
}
