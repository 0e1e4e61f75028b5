//! The search for the keys and start states that make a replay follow the log: box-bounded
//! Levenberg–Marquardt in blocks ([`super::lm`]); for a plant replayed from rest first a
//! coarse-to-fine grid on the keys, then horizons that double, and retries from longer first
//! horizons.

use super::jacobian::SegmentJacobian;
use super::lm::{self, BlockProblem, Ended, Minimum};
use super::normal::Normal;
use super::problem::Problem;
use super::segments::Segment;
use super::settings::IdentifyError;
use crate::fit_key::ReplayStart;
use crate::robot::Robot;
use rayon::prelude::*;

/// The replay of `segs` as the optimiser sees it.
struct Fit<'a, 'b, R: Robot> {
    problem: &'a Problem<'b, R>,
    segs: &'a [Segment],
    bounds: &'a [[f64; 2]],
    progress: std::cell::RefCell<&'a mut dyn FnMut(&str)>,
}

impl<R: Robot> BlockProblem for Fit<'_, '_, R> {
    fn bounds(&self) -> &[[f64; 2]] {
        self.bounds
    }
    fn dof(&self) -> usize {
        let rows: usize = self.problem.block_rows(self.segs).iter().sum();
        rows.saturating_sub(self.bounds.len() + self.segs.len() * self.problem.states())
    }
    fn residuals(&self, values: &[f64]) -> Result<Vec<Vec<f64>>, IdentifyError> {
        self.problem.residuals(values, self.segs)
    }
    fn normal(&self, values: &[f64], residuals: &[Vec<f64>]) -> Result<Normal, IdentifyError> {
        let no_visit = |_: usize, _: &SegmentJacobian| Ok(());
        let (normal, _, _) =
            (self.problem).normal_equations(values, self.segs, self.bounds, residuals, no_visit)?;
        Ok(normal)
    }
    /// One line per accepted step: its cost and the keys (never the start states, whose
    /// number grows with the log).
    fn progress(&self, iteration: usize, cost: f64, values: &[f64]) {
        let keys: Vec<String> = values[..self.bounds.len()]
            .iter()
            .map(|v| format!("{v:.6}"))
            .collect();
        let line = format!(
            "identify: iteration {iteration}, cost {cost:.6e}, keys {}",
            keys.join(" ")
        );
        (self.progress.borrow_mut())(&line);
    }
}

/// Levenberg–Marquardt on the residuals of `segs` from `values` (updated in place), the
/// keys within `bounds` ([`super::lm`]).
pub fn minimise<R: Robot>(
    problem: &Problem<'_, R>,
    segs: &[Segment],
    bounds: &[[f64; 2]],
    values: &mut [f64],
    max_iterations: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<Minimum, IdentifyError> {
    let fit = Fit {
        problem,
        segs,
        bounds,
        progress: std::cell::RefCell::new(progress),
    };
    let found = lm::minimise(&fit, values, max_iterations)?;
    values.copy_from_slice(&found.values);
    Ok(found)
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
pub fn grid_start<R: Robot>(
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
    let mut best_values = values.to_vec();
    let mut best_cost = problem.cost(values, segs)?;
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
            .map(|(_, v)| problem.cost(v, segs))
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

/// Where the search ended.
pub struct Search {
    /// The keys and start states found.
    pub values: Vec<f64>,
    /// Iterations of the last horizon's Levenberg–Marquardt.
    pub iterations: usize,
    /// Residual evaluations and grid replays in all.
    pub evaluations: usize,
    /// How the last horizon's Levenberg–Marquardt ended.
    pub ended: Ended,
}

/// How to search: the fitted segments, the keys' bounds, and what decides the horizons.
pub struct Plan<'a> {
    /// The fitted segments.
    pub train: &'a [Segment],
    /// The keys' bounds.
    pub bounds: &'a [[f64; 2]],
    /// Where replays start.
    pub start: ReplayStart,
    /// The first horizon of a replay from rest (samples).
    pub seg_len: usize,
    /// Samples fitted.
    pub n_train: usize,
    /// Degrees of freedom of the residuals (`m − unknowns`).
    pub dof: usize,
    /// Levenberg–Marquardt iterations at most, per horizon.
    pub max_iterations: usize,
}

/// The search from `start_values`. A plant replayed from rest is fitted over growing
/// horizons (each twice the last, from one segment's length): a single long replay's cost
/// has local minima where a wrong key has turned the path a lap away, and each shorter fit
/// starts the next one near its optimum. Its first horizon is searched on a grid of the keys
/// first (its cost can have local minima even a second in: a sliding car's path is steep in
/// its friction). A fit that ends far above the noise (s² > 4, a local minimum) is made
/// again from a first horizon twice as long, up to twice, and the one of least cost is kept.
pub fn search<R: Robot>(
    problem: &Problem<'_, R>,
    plan: &Plan<'_>,
    start_values: &[f64],
    progress: &mut dyn FnMut(&str),
) -> Result<Search, IdentifyError> {
    let (p, seg_len) = (plan.bounds.len(), plan.seg_len);
    let attempts: Vec<Option<usize>> = match plan.start {
        ReplayStart::Rest { .. } => [seg_len, 2 * seg_len, 4 * seg_len]
            .into_iter()
            .filter(|h| *h < plan.n_train)
            .map(Some)
            .collect(),
        ReplayStart::AnyLoggedState => vec![None],
    };
    let mut evaluations = 0;
    let mut best: Option<(f64, Vec<f64>, usize, Ended)> = None;
    for &first in &attempts {
        let mut v = start_values.to_vec();
        let mut horizons = Vec::new();
        if let Some(first) = first {
            let opening = [Segment {
                start: 0,
                end: first,
            }];
            let (keys_best, tried) = grid_start(problem, &opening, plan.bounds, &v)?;
            v[..p].copy_from_slice(&keys_best);
            evaluations += tried;
            let mut h = first;
            while h < plan.n_train {
                horizons.push(vec![Segment { start: 0, end: h }]);
                h *= 2;
            }
        }
        horizons.push(plan.train.to_vec());
        let mut last = None;
        for segs in &horizons {
            let m = minimise(
                problem,
                segs,
                plan.bounds,
                &mut v,
                plan.max_iterations,
                progress,
            )?;
            evaluations += m.evaluations;
            last = Some(m);
        }
        let last = last.expect("the whole fitted part is the last horizon");
        // The last horizon is the whole fitted part: its cost is the fit's.
        let cost = last.cost;
        if best.as_ref().is_none_or(|(c, ..)| cost < *c) {
            best = Some((cost, v, last.iterations, last.ended));
        }
        if best
            .as_ref()
            .is_some_and(|(c, ..)| c / plan.dof as f64 <= 4.0)
        {
            break;
        }
    }
    let (values, iterations, ended) = match best {
        Some((_, v, its, ended)) => (v, its, ended),
        None => (start_values.to_vec(), 0, Ended::IterationLimit),
    };
    Ok(Search {
        values,
        iterations,
        evaluations,
        ended,
    })
}

#[cfg(test)]
mod tests {
    use super::super::segments::segments;
    use super::super::test_robot::{log_of, problem};
    use super::*;

    /// From a mass 2.5 times too small, Levenberg–Marquardt finds the log's 2 kg within the
    /// noise's reach (1 mm on 200 samples: the mass's standard error is about 1e-3).
    #[test]
    fn levenberg_marquardt_finds_the_mass_of_a_noisy_log() {
        let p = problem(log_of(2.0, 1e-3, 1), 1);
        let log = p.log;
        let train = segments(0..log.len(), 50);
        let mut values = vec![0.8];
        values.extend(p.start_states(&train));
        let plan = Plan {
            train: &train,
            bounds: &[[0.1, 10.0]],
            start: ReplayStart::AnyLoggedState,
            seg_len: 50,
            n_train: log.len(),
            dof: 400 - 9,
            max_iterations: 50,
        };
        let found = search(&p, &plan, &values, &mut |_| {}).unwrap();
        assert!((found.values[0] - 2.0).abs() < 0.02, "{}", found.values[0]);
        assert!(found.iterations > 0 && found.evaluations > found.iterations);
    }

    /// The grid, on costs alone, lands within one grid cell of the truth from its coarsest
    /// level's centre, and keeps the start where no point beats it.
    #[test]
    fn the_grid_search_zooms_in_on_the_least_cost() {
        let p = problem(log_of(2.0, 0.0, 1), 1);
        let segs = [Segment { start: 0, end: 100 }];
        let mut values = vec![5.0];
        values.extend(p.start_states(&segs));
        let (keys, replays) = grid_start(&p, &segs, &[[0.1, 10.0]], &values).unwrap();
        assert_eq!(replays, 1 + 4 * 16);
        assert!((keys[0] / 2.0 - 1.0).abs() < 0.05, "{}", keys[0]);
        values[0] = 2.0;
        let (keys, _) = grid_start(&p, &segs, &[[0.1, 10.0]], &values).unwrap();
        assert_eq!(keys[0], 2.0, "the truth itself is not beaten");
    }
}
