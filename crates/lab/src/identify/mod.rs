//! `identify`: scenario keys fitted to a log, with confidence intervals, an identifiability
//! check and a held-out score.
//!
//! One stage a file:
//! - [`formats`]: the log formats (CSV, Parquet, PX4 ULog, and any a robot adds) and what a
//!   file holds, the robot's own signals ([`log::Log`]) or a flight controller's topics;
//! - [`settings`]: the settings, and the keys asked checked against what the robot declares;
//! - [`segments`] and [`problem`]: the log cut into segments and the weighted residuals of a
//!   plant replayed on them (with [`jacobian`] and, for a plant replayed from rest,
//!   [`floor`], the engine's reproducibility floor);
//! - [`optimizer`]: the search (grid, Levenberg–Marquardt, horizons, retries);
//! - [`covariance`]: the covariance at the optimum, the verdict on each key, the quantiles;
//! - [`holdout`]: the held-out scores;
//! - [`report`]: what the fit found and its Markdown.
//!
//! The method of a replay fit:
//! - **The residual** is the simulation error of a plant of the robot (`physics`, or an
//!   analytic model with `against = model`) replayed on the log's inputs: the log is cut into
//!   segments of `segment` seconds, each restarted from the logged state
//!   ([`crate::capabilities::Fitting::replay_plant`]; multiple shooting, so that an unstable
//!   open-loop replay does not run away), and every following sample's measured states are
//!   compared with the plant's, each signal divided by its noise level (estimated from the
//!   log's second differences, [`problem::noise_levels`]).
//! - **The fit** is box-bounded Levenberg–Marquardt on the keys' bounds ([`FitKey`]), with a
//!   central-difference Jacobian whose rollouts run in parallel (rayon, every core).
//! - **What it can say**: at the optimum the Jacobian `J` gives the covariance
//!   `s² (JᵀJ)⁻¹` with `s² = RSS / (m − p)`, the 95% intervals `± t₀.₉₇₅(m − p) σ`, the
//!   correlation matrix, and the singular values of `J` with each column scaled by its
//!   key's range. A key the log does not excite (a zero column), or one whose interval is
//!   wider than half its range, is reported as not identifiable from this log, with the
//!   reason, and is not written into the calibrated scenario; so is one the fit leaves at
//!   a bound (the plant cannot match the log through it).
//! - **Held out**: the last `holdout` of the log is not fitted; it is scored before and
//!   after the fit (RMSE and R² per signal).

pub mod covariance;
pub mod floor;
pub mod formats;
pub mod holdout;
pub mod jacobian;
pub mod lm;
pub mod log;
pub mod normal;
pub mod optimizer;
pub mod problem;
pub mod report;
pub mod segments;
pub mod settings;
#[cfg(test)]
mod test_robot;
pub mod verdicts;

use crate::capabilities::Fitting;
use crate::robot::Robot;
use log::{Log, LogError};
use problem::Problem;
use segments::{check_start, split};

pub use crate::fit_key::{FitKey, ReplayStart};
pub use lm::{Criterion, Ended};
pub use report::{
    EngineFloor, EquationErrorFit, Method, Parameter, ReplayFit, ReplayKind, Report, SignalScore,
    Trace,
};
pub use settings::{with_values, IdentifyError, Settings};

/// The fitting group of `exp`, or the error of a robot without one.
pub fn fitting_of<R: Robot>(exp: &R) -> Result<&dyn Fitting, IdentifyError> {
    exp.capabilities().fitting.ok_or_else(|| {
        IdentifyError::Settings(format!(
            "--fit: {} declares no fittable keys (it has no fitting group)",
            R::NAME
        ))
    })
}

/// Fits `settings.keys` of robot `R`'s scenario `base` to `log` (module docs); `progress`
/// hears every accepted step.
pub fn identify<R: Robot>(
    base: &toml::Value,
    log: &Log,
    settings: &Settings,
    progress: &mut dyn FnMut(&str),
) -> Result<Report, IdentifyError> {
    let bad = |m: String| IdentifyError::Settings(m);
    let exp = experiment::<R>(base)?;
    let fitting = fitting_of(&exp)?;
    let keys = settings::resolve(R::NAME, fitting.fit_keys(), base, settings)?;
    // Only the states the replayed plant predicts are compared with the log.
    let replayed = fitting
        .replayed_states(settings.against)
        .unwrap_or_else(|| vec![true; R::STATES.len()]);
    let measured_states = log.measured_of(&replayed);
    if !measured_states.iter().any(|m| *m) {
        return Err(bad(format!(
            "{}: the log measures none of the states {}'s `{}` plant predicts",
            log.source.display(),
            R::NAME,
            settings.against.label()
        )));
    }
    let timing = exp.timing();
    log.check_period(timing.control_dt())?;
    let seg_len = ((settings.segment / timing.control_dt()).round() as usize).max(2);
    let n = log.len();
    let n_train = ((n as f64) * (1.0 - settings.holdout)).round() as usize;
    let measured = measured_states.iter().filter(|m| **m).count();
    if n_train < 2 {
        return Err(IdentifyError::Log(LogError::TooShort {
            path: log.source.clone(),
            rows: n,
            why: format!(
                "{n_train} of them in the fitted part (the first {:.0}%); a fit needs at least 2",
                100.0 * (1.0 - settings.holdout)
            ),
        }));
    }
    let warm_up_time = fitting.replay_warm_up();
    let warm_up = ((warm_up_time / timing.control_dt()).ceil() as usize).min(n);
    if warm_up >= n_train {
        return Err(IdentifyError::Log(LogError::TooShort {
            path: log.source.clone(),
            rows: n,
            why: format!(
                "{} needs {warm_up_time:.3} s of input history before a replay, which leaves nothing of the fitted part",
                R::NAME,
            ),
        }));
    }
    // Equation-error first guesses, from the fitted part of the log only.
    let key_names: Vec<&str> = keys.names.iter().map(String::as_str).collect();
    let guesses = if settings.first_guess {
        fitting.first_guess(log, 0..n_train, &key_names)
    } else {
        Vec::new()
    };
    let first_guess: Vec<Option<f64>> = keys
        .names
        .iter()
        .zip(&keys.bounds)
        .map(|(k, [lo, hi])| {
            guesses
                .iter()
                .find(|(g, v)| g == k && v.is_finite())
                .map(|(_, v)| v.clamp(*lo, *hi))
        })
        .collect();
    let start = fitting.replay_start(settings.against);
    check_start(start, log, replay_signals::<R>(fitting, settings))?;
    let (train, test) = split(start, n, n_train, warm_up, seg_len);
    let stride = if settings.stride > 0 {
        settings.stride
    } else {
        ((0.02 / timing.control_dt()).round() as usize).max(1)
    };
    let m: usize = train
        .iter()
        .map(|s| (1 + (s.end - s.start - 1) / stride) * measured)
        .sum();
    let unknowns = keys.len() + train.len() * measured_states.len();
    if m <= unknowns + 1 {
        return Err(IdentifyError::Log(LogError::TooShort {
            path: log.source.clone(),
            rows: n,
            why: format!(
                "{m} residuals in the fitted part for {} keys and {} segment start states; the fit needs more residuals than unknowns (a longer log, or a longer --segment)",
                keys.len(),
                unknowns - keys.len()
            ),
        }));
    }
    let sigma = problem::noise_levels(log, &measured_states, 0..n_train.max(3).min(n));
    let problem = Problem::<R> {
        base,
        log,
        measured: measured_states,
        keys: keys.names.clone(),
        role: settings.against,
        sigma,
        steps: timing.physics_steps_per_control(),
        stride,
        floor_steps: matches!(start, ReplayStart::Rest { .. }),
        robot: std::marker::PhantomData,
    };
    let start_values: Vec<f64> = keys
        .nominal
        .iter()
        .zip(&first_guess)
        .map(|(n, g)| g.unwrap_or(*n))
        .chain(problem.start_states(&train))
        .collect();
    let cost_before = problem.cost(&start_values, &train)?;
    let dof = m - unknowns;
    let plan = optimizer::Plan {
        train: &train,
        bounds: &keys.bounds,
        start,
        seg_len,
        n_train,
        dof,
        max_iterations: settings.max_iterations,
    };
    let found = optimizer::search(&problem, &plan, &start_values, progress)?;
    let values = found.values;
    let r = problem.residuals(&values, &train)?;
    let rss = lm::cost_of(&r);
    let s2 = rss / dof as f64;
    let at = problem.at_optimum(&values, &train, &keys.bounds, &r)?;
    let parameters = verdicts::parameters(&keys, &first_guess, &values, &at, s2, dof, found.ended)
        .ok_or_else(|| IdentifyError::Fit("the normal equations have no inverse".into()))?;
    let (holdout, traces) = if test.segments.is_empty() {
        (Vec::new(), Vec::new())
    } else {
        holdout::scores(&problem, &test, &keys.nominal, &values[..keys.len()])?
    };
    Ok(Report {
        robot: R::NAME.into(),
        against: settings.against.label().into(),
        parameters: parameters.parameters,
        correlation: parameters.correlation,
        singular_values: parameters.singular,
        residuals: m,
        dof,
        s2,
        samples: [n_train, n - n_train],
        method: Method::Replay(ReplayFit {
            segments: [train.len(), test.segments.len()],
            start: match start {
                ReplayStart::Rest { .. } => ReplayKind::FromRest,
                ReplayStart::AnyLoggedState => ReplayKind::MultipleShooting,
            },
            iterations: found.iterations,
            evaluations: found.evaluations,
            termination: found.ended,
            cost: [cost_before, rss],
            noise: R::STATES
                .iter()
                .zip(&problem.sigma)
                .filter(|(_, s)| s.is_finite())
                .map(|(st, s)| (st.name.to_string(), *s))
                .collect(),
            engine_floor: Some(at.floor),
        }),
        holdout,
        traces,
    })
}

/// The signals the replay of `settings.against` is driven by: the robot's inputs, or those
/// its fitting group names ([`Fitting::replay_inputs`]).
pub fn replay_signals<'a, R: Robot>(
    fitting: &'a dyn Fitting,
    settings: &Settings,
) -> &'a [crate::signal::Signal] {
    fitting
        .replay_inputs(settings.against)
        .map_or(R::INPUTS, |r| r.signals)
}

/// The experiment of the scenario tree `base`.
fn experiment<R: Robot>(base: &toml::Value) -> Result<R, IdentifyError> {
    let scenario: R::Scenario = base
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| IdentifyError::Settings(e.to_string()))?;
    Ok(R::build(scenario)?)
}

/// The formats of the fits `fitting` offers on logs of other formats.
fn own_formats<'a>(fits: &'a [Box<dyn formats::LogFit + 'a>]) -> Vec<&'a dyn formats::LogFormat> {
    fits.iter().map(|f| f.format()).collect()
}

/// The format of the file at `log` if `exp` has no fit of it: a flight controller's log
/// that no equation-error fit of the robot reads (`None` where `identify` reads it).
pub fn unfitted_format<R: Robot>(exp: &R, log: &std::path::Path) -> Option<&'static str> {
    let fits = exp
        .capabilities()
        .fitting
        .map(|f| f.log_fits())
        .unwrap_or_default();
    let format = formats::detect(log, &own_formats(&fits));
    let fitted = fits.iter().any(|f| f.format().name() == format.name());
    (!format.replays() && !fitted).then(|| format.name())
}

/// Fits the log file at `path`, of any format the robot reads: a log of its own signals by a
/// replay of `settings.against` ([`identify`]; with `noise = (sigma, seed)`, white noise added
/// to its measured states first, for synthetic logs), a log of another format by the fit the
/// robot offers for it. Returns the report and the calibrated scenario: `base` with the
/// identifiable keys set to their fitted values.
pub fn identify_file<R: Robot>(
    base: &toml::Value,
    path: &std::path::Path,
    settings: &Settings,
    noise: Option<(f64, u64)>,
    progress: &mut dyn FnMut(&str),
) -> Result<(Report, toml::Value), IdentifyError> {
    let exp = experiment::<R>(base)?;
    let fitting = fitting_of(&exp)?;
    let fits = fitting.log_fits();
    let format = formats::detect(path, &own_formats(&fits));
    let signals = formats::Signals {
        robot: R::NAME,
        states: R::STATES,
        inputs: replay_signals::<R>(fitting, settings),
    };
    match format.read(path, &signals)? {
        formats::LogContents::Signals(mut log) => {
            if let Some(inputs) = fitting.replay_inputs(settings.against) {
                log = log.aligned(&inputs);
            }
            if let Some((sigma, seed)) = noise {
                if !(sigma.is_finite() && sigma >= 0.0) {
                    return Err(IdentifyError::Settings(format!(
                        "--add-noise {sigma}: expected a finite standard deviation ≥ 0"
                    )));
                }
                log.add_noise(sigma, seed);
            }
            let report = identify::<R>(base, &log, settings, progress)?;
            let (keys, values): (Vec<String>, Vec<f64>) = report
                .parameters
                .iter()
                .filter(|p| p.identifiable)
                .map(|p| (p.key.clone(), p.fitted))
                .unzip();
            let calibrated = with_values(base, &keys, &values)?;
            Ok((report, calibrated))
        }
        formats::LogContents::Topics(topics) => {
            let no_fit = || {
                IdentifyError::Settings(format!(
                    "--log {}: a {} log, which {} has no fit of",
                    path.display(),
                    format.name(),
                    R::NAME
                ))
            };
            let fit = fits
                .iter()
                .find(|f| f.format().name() == format.name())
                .ok_or_else(no_fit)?;
            if noise.is_some() {
                return Err(IdentifyError::Settings(format!(
                    "--add-noise: a {} log is fitted on what it measured; noise is added to a log of the robot's own signals only",
                    format.name()
                )));
            }
            fit.fit(&topics, base, settings)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_robot::{log_of, scenario, Mass};
    use super::*;

    fn mass_settings() -> Settings {
        Settings {
            keys: vec!["mass".into()],
            segment: 0.5,
            ..Default::default()
        }
    }

    /// The whole fit on the stages' test robot: the mass of a noisy log identifiable, the
    /// held-out part predicted better than by the scenario's 1 kg, and the report's counts
    /// those of the settings.
    #[test]
    fn the_fit_finds_the_mass_of_a_noisy_log_and_predicts_the_held_out_part_better() {
        let log = log_of(2.0, 1e-3, 3);
        let r = identify::<Mass>(&scenario(), &log, &mass_settings(), &mut |_| {}).unwrap();
        let mass = &r.parameters[0];
        assert!(mass.identifiable, "{mass:?}");
        assert!((mass.fitted - 2.0).abs() < 0.02, "{mass:?}");
        assert_eq!(r.samples, [140, 60]);
        let replay = r.replay().unwrap();
        assert_eq!(replay.segments, [3, 2], "140 samples in 50s, 60 in 50s");
        assert!(replay.cost[1] < replay.cost[0]);
        assert!((0.5..2.0).contains(&r.s2), "s² = {}", r.s2);
        for s in &r.holdout {
            assert!(s.rmse_after < s.rmse_before, "{s:?}");
        }
    }

    /// Coverage over 40 noise seeds: if the intervals are right, the number of fits whose
    /// interval holds the truth is Binomial(40, 0.95) (mean 38); at least 34 are asked
    /// (P(X ≤ 33) = 4.8% for a correct method; the seeds are fixed, so the test is
    /// deterministic). Measured: 38.
    #[test]
    fn the_intervals_cover_the_mass_in_85_to_100_percent_of_noise_seeds() {
        let covered = (1..=40)
            .filter(|seed| {
                let log = log_of(2.0, 1e-3, *seed);
                let r = identify::<Mass>(&scenario(), &log, &mass_settings(), &mut |_| {});
                let m = &r.unwrap().parameters[0];
                m.interval[0] <= 2.0 && 2.0 <= m.interval[1]
            })
            .count();
        assert!(covered >= 34, "{covered} of 40");
    }
}
