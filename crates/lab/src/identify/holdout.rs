//! The held-out score: the last share of the log, not fitted, predicted with the scenario's
//! keys and with the fitted ones (RMSE and R² per signal), each segment from a start state
//! estimated from its own samples.

use super::lm::BlockProblem;
use super::normal::{BlockShare, Normal};
use super::problem::Problem;
use super::report::{SignalScore, Trace};
use super::segments::{HeldOut, Segment};
use super::settings::IdentifyError;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

impl<R: Robot> Problem<'_, R> {
    /// Per sample after each segment's start, the predictions from the logged start
    /// states with the keys `values` (no fitted start states: what a user of the fit gets).
    /// With `scored_from`, a segment's start is estimated from its samples before that one
    /// only, and only the samples from it on are predicted (a replay that continues the
    /// fitted part into the held-out one).
    pub fn predictions(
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
    pub fn estimated_start(&self, exp: &R, seg: Segment) -> Result<DVector<f64>, IdentifyError> {
        let logged: Vec<f64> = self.log.x[seg.start]
            .iter()
            .map(|v| if v.is_finite() { *v } else { 0.0 })
            .collect();
        let fit = StartFit {
            problem: self,
            exp,
            seg,
        };
        let found = super::lm::minimise(&fit, &logged, START_ITERATIONS)?;
        Ok(DVector::from_vec(found.values))
    }
}

/// Levenberg–Marquardt iterations of a held-out segment's start.
const START_ITERATIONS: usize = 10;

/// One segment's start state as a least-squares problem of its own (keys held).
struct StartFit<'a, 'b, R: Robot> {
    problem: &'a Problem<'b, R>,
    exp: &'a R,
    seg: Segment,
}

impl<R: Robot> BlockProblem for StartFit<'_, '_, R> {
    fn bounds(&self) -> &[[f64; 2]] {
        &[]
    }
    fn dof(&self) -> usize {
        let rows = self.problem.block_rows(&[self.seg])[0];
        rows.saturating_sub(self.problem.states())
    }
    fn residuals(&self, values: &[f64]) -> Result<Vec<Vec<f64>>, IdentifyError> {
        let x0 = DVector::from_column_slice(values);
        Ok(vec![self.problem.block(self.exp, self.seg, &x0, true)?])
    }
    fn normal(&self, values: &[f64], residuals: &[Vec<f64>]) -> Result<Normal, IdentifyError> {
        let x0 = DVector::from_column_slice(values);
        let r = &residuals[0];
        let b = (self.problem).start_jacobian(self.exp, self.seg, &x0, r)?;
        let a = DMatrix::zeros(r.len(), 0);
        let (share, u, g) = BlockShare::of(&a, &b, r);
        Ok(Normal {
            u,
            g,
            blocks: vec![share],
        })
    }
}

/// The held-out part's scores and traces, per measured state, with the keys `before` (the
/// scenario's) and `after` (the fitted ones).
pub fn scores<R: Robot>(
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
        if !problem.measured[i] {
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

#[cfg(test)]
mod tests {
    use super::super::segments::segments;
    use super::super::test_robot::{log_of, log_switching, problem, Mass, SAMPLES};
    use super::super::{identify, Settings};
    use super::*;

    /// The held-out samples are the ones scored: their times are those of the held-out
    /// segments' samples after each start, and the true mass predicts them to the noise
    /// while a wrong one does not.
    #[test]
    fn the_scored_samples_are_the_held_out_ones_and_the_truth_scores_best() {
        let p = problem(log_of(2.0, 1e-3, 1), 1);
        let log = p.log;
        let held = HeldOut {
            segments: segments(100..SAMPLES, 50),
            scored_from: None,
        };
        let (s, traces) = scores(&p, &held, &[0.5], &[2.0]).unwrap();
        let times: Vec<f64> = held
            .segments
            .iter()
            .flat_map(|g| (g.start + 1..g.end).map(|k| log.t[k]))
            .collect();
        assert_eq!(traces[0].t, times);
        assert!(traces[0].t.iter().all(|t| *t > log.t[100]));
        for score in &s {
            assert!(score.rmse_after < score.rmse_before / 3.0, "{score:?}");
            assert!(score.rmse_after < 3e-3, "{score:?}");
        }
    }

    /// A log whose last 30% comes from another physics (the mass goes from 2 to 4 kg where
    /// the held-out part starts): the fit of its first 70% finds 2 kg, so the held-out part,
    /// scored on its own samples, is predicted far worse than the noise, and worse than the
    /// fitted part is matched. A score computed on the fitted samples would not see it.
    #[test]
    fn a_held_out_part_from_another_physics_scores_worse_than_the_fitted_part() {
        let (n, switch) = (400, 280);
        let log = log_switching(2.0, (switch, 4.0), n, 1e-3, 5);
        let settings = Settings {
            keys: vec!["mass".into()],
            segment: 1.0,
            ..Default::default()
        };
        let base = super::super::test_robot::scenario();
        let r = identify::<Mass>(&base, &log, &settings, &mut |_| {}).unwrap();
        let mass = &r.parameters[0];
        assert!((mass.fitted - 2.0).abs() < 0.05, "{mass:?}");
        // The scored samples are the held-out ones: every one after the switch.
        let scored = &r.traces[0].t;
        assert!(scored.iter().all(|t| *t > log.t[switch]), "{scored:?}");
        assert_eq!(
            scored.len(),
            118,
            "120 held-out samples in segments of 100 and 20"
        );
        let fitted_rms = (r.replay().unwrap().cost[1] / r.residuals as f64).sqrt() * 1e-3;
        for s in &r.holdout {
            assert!(
                s.rmse_after > 3.0 * fitted_rms,
                "{s:?} against {fitted_rms}"
            );
            // A twin of the right physics scores the noise (σ = 1e-3) there.
            assert!(s.rmse_after > 3e-3, "{s:?}");
        }
    }
}
