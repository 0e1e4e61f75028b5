//! The held-out score: the last share of the log, not fitted, predicted with the scenario's
//! keys and with the fitted ones (RMSE and R² per signal), each segment from a start state
//! estimated from its own samples.

use super::optimizer::hand_over;
use super::problem::Problem;
use super::report::{SignalScore, Trace};
use super::segments::{HeldOut, Segment};
use super::settings::IdentifyError;
use crate::robot::Robot;
use nalgebra::DVector;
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

#[cfg(test)]
mod tests {
    use super::super::segments::segments;
    use super::super::test_robot::{log_of, problem, scenario, SAMPLES};
    use super::*;

    /// The held-out samples are the ones scored: their times are those of the held-out
    /// segments' samples after each start, and the true mass predicts them to the noise
    /// while a wrong one does not.
    #[test]
    fn the_scored_samples_are_the_held_out_ones_and_the_truth_scores_best() {
        let log = log_of(2.0, 1e-3, 1);
        let base = scenario();
        let p = problem(&base, &log, 1);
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
}
