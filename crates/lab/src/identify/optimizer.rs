//! The search for the keys and start states that make a replay follow the log: box-bounded
//! Levenberg–Marquardt (`rmpfit`, MINPACK's algorithm with MPFIT's parameter limits, our
//! Jacobian supplied); for a plant replayed from rest first a coarse-to-fine grid on the
//! keys, then horizons that double, and retries from longer first horizons.

use super::problem::Problem;
use super::segments::Segment;
use super::settings::IdentifyError;
use crate::fit_key::ReplayStart;
use crate::robot::Robot;
use rayon::prelude::*;

/// Residuals handed to the optimiser: copied into `deviates` (their sum of squares
/// returned), or the error kept in `error` for the caller and the optimiser stopped.
pub fn hand_over(
    residuals: Result<Vec<f64>, IdentifyError>,
    deviates: &mut [f64],
    error: &mut Option<IdentifyError>,
) -> rmpfit::MPResult<f64> {
    match residuals {
        Ok(r) if r.len() == deviates.len() => {
            deviates.copy_from_slice(&r);
            Ok(r.iter().map(|e| e * e).sum())
        }
        Ok(_) => Err(rmpfit::MPError::Eval),
        Err(e) => {
            *error = Some(e);
            Err(rmpfit::MPError::Eval)
        }
    }
}

/// The optimiser's view of a [`Problem`].
struct Lm<'a, 'b, R: Robot> {
    problem: &'a Problem<'b, R>,
    segs: &'a [Segment],
    bounds: Vec<[f64; 2]>,
    pars: Vec<rmpfit::MPPar>,
    points: usize,
    config: rmpfit::MPConfig,
    evaluations: usize,
    error: Option<IdentifyError>,
    progress: &'a mut dyn FnMut(&str),
}

impl<R: Robot> rmpfit::MPFitter for Lm<'_, '_, R> {
    fn eval(&mut self, params: &[f64], deviates: &mut [f64]) -> rmpfit::MPResult<()> {
        self.evaluations += 1;
        let r = self.problem.residuals(params, self.segs);
        let cost = hand_over(r, deviates, &mut self.error)?;
        (self.progress)(&format!(
            "identify: evaluation {}, cost {cost:.6e}, {}",
            self.evaluations,
            params
                .iter()
                .map(|p| format!("{p:.6}"))
                .collect::<Vec<_>>()
                .join(" ")
        ));
        Ok(())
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
    fn jacobian(
        &mut self,
        params: &[f64],
        deviates: &mut [f64],
        derivs: &mut [Option<Vec<f64>>],
    ) -> rmpfit::MPResult<()> {
        self.eval(params, deviates)?;
        let j = match self.problem.jacobian(params, self.segs, &self.bounds) {
            Ok(j) => j,
            Err(e) => {
                self.error = Some(e);
                return Err(rmpfit::MPError::Eval);
            }
        };
        for (c, d) in derivs.iter_mut().enumerate() {
            if let Some(col) = d {
                for (i, v) in col.iter_mut().enumerate() {
                    *v = j[(i, c)];
                }
            }
        }
        Ok(())
    }
}

/// Levenberg–Marquardt on the residuals of `segs` from `values` (updated in place), the
/// keys within `bounds`: the iterations and residual evaluations it took.
pub fn minimise<R: Robot>(
    problem: &Problem<'_, R>,
    segs: &[Segment],
    bounds: &[[f64; 2]],
    values: &mut [f64],
    max_iterations: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<(usize, usize), IdentifyError> {
    let mut pars: Vec<rmpfit::MPPar> = bounds
        .iter()
        .map(|[lo, hi]| {
            let mut par = rmpfit::MPPar::new();
            par.limited_low = true;
            par.limited_up = true;
            par.limit_low = *lo;
            par.limit_up = *hi;
            par.side = rmpfit::MPSide::User;
            par
        })
        .collect();
    for _ in 0..segs.len() * problem.states() {
        let mut par = rmpfit::MPPar::new();
        par.side = rmpfit::MPSide::User;
        pars.push(par);
    }
    let mut config = rmpfit::MPConfig::new();
    config.max_iter = max_iterations;
    config.ftol = 1e-8;
    config.xtol = 1e-8;
    let mut lm = Lm {
        problem,
        segs,
        bounds: bounds.to_vec(),
        pars,
        points: problem.block_rows(segs).iter().sum(),
        config,
        evaluations: 0,
        error: None,
        progress,
    };
    let status = rmpfit::MPFitter::mpfit(&mut lm, values);
    if let Some(e) = lm.error.take() {
        return Err(e);
    }
    let status = status.map_err(|e| IdentifyError::Fit(e.to_string()))?;
    Ok((status.n_iter, lm.evaluations))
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
    let mut best: Option<(f64, Vec<f64>, usize)> = None;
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
        let mut its = 0;
        for segs in &horizons {
            let (i, evals) = minimise(
                problem,
                segs,
                plan.bounds,
                &mut v,
                plan.max_iterations,
                progress,
            )?;
            its = i;
            evaluations += evals;
        }
        let cost = problem.cost(&v, plan.train)?;
        if best.as_ref().is_none_or(|(c, _, _)| cost < *c) {
            best = Some((cost, v, its));
        }
        if best
            .as_ref()
            .is_some_and(|(c, _, _)| c / plan.dof as f64 <= 4.0)
        {
            break;
        }
    }
    let (values, iterations) = match best {
        Some((_, v, its)) => (v, its),
        None => (start_values.to_vec(), 0),
    };
    Ok(Search {
        values,
        iterations,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::super::segments::segments;
    use super::super::test_robot::{log_of, problem, scenario};
    use super::*;

    /// From a mass 2.5 times too small, Levenberg–Marquardt finds the log's 2 kg within the
    /// noise's reach (1 mm on 200 samples: the mass's standard error is about 1e-3).
    #[test]
    fn levenberg_marquardt_finds_the_mass_of_a_noisy_log() {
        let log = log_of(2.0, 1e-3, 1);
        let base = scenario();
        let p = problem(&base, &log, 1);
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
        let log = log_of(2.0, 0.0, 1);
        let base = scenario();
        let p = problem(&base, &log, 1);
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
