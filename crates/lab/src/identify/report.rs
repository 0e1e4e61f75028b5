//! What a fit found ([`Report`]), how it was made ([`Method`]), and the Markdown a person
//! reads of it ([`Report::markdown`]).

use super::lm::Ended;
use std::path::Path;

/// One fitted key.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Parameter {
    /// The key.
    pub key: String,
    /// Its unit.
    pub unit: String,
    /// The scenario's value.
    pub nominal: f64,
    /// Where the fit started, if not from `nominal`: the robot's equation-error first guess
    /// ([`crate::capabilities::Fitting::first_guess`]), within the bounds.
    pub first_guess: Option<f64>,
    /// The fitted value.
    pub fitted: f64,
    /// Standard error (NaN where not identifiable).
    pub std_error: f64,
    /// The 95% interval.
    pub interval: [f64; 2],
    /// Its bounds.
    pub bounds: [f64; 2],
    /// Whether the log identifies it.
    pub identifiable: bool,
    /// Why not, if not.
    pub reason: Option<String>,
}

/// A signal's prediction error over a part of the log.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SignalScore {
    /// The state's name.
    pub signal: String,
    /// Its unit.
    pub unit: String,
    /// RMSE with the scenario's values.
    pub rmse_before: f64,
    /// RMSE with the fitted values.
    pub rmse_after: f64,
    /// R² with the scenario's values.
    pub r2_before: f64,
    /// R² with the fitted values.
    pub r2_after: f64,
}

/// Logged and predicted values of one signal over the held-out part, for a figure.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Trace {
    /// The state's name.
    pub signal: String,
    /// Times (s).
    pub t: Vec<f64>,
    /// Logged values.
    pub logged: Vec<f64>,
    /// Predicted with the scenario's values.
    pub before: Vec<f64>,
    /// Predicted with the fitted values.
    pub after: Vec<f64>,
}

/// How far replays that differ only by far less than the sensors resolve part from each
/// other, and what that adds to each key's uncertainty: a contact-rich plant's path can
/// depend on rounding (which contacts a step keeps), so no replay reproduces a log closer
/// than this, however right its keys.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EngineFloor {
    /// Replays made, each from the fitted start moved by a thousandth of each state's noise.
    pub replays: usize,
    /// Per measured state, the RMS over the fitted samples of the replays' difference from
    /// the fitted replay (its unit).
    pub spread: Vec<(String, f64)>,
    /// Per key, the standard error the floor alone adds (combined with the noise's in
    /// quadrature in the intervals).
    pub std_error: Vec<f64>,
}

/// Where a replay fit's replays start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplayKind {
    /// Each segment from its own fitted start state.
    MultipleShooting,
    /// One replay from rest at the log's start.
    FromRest,
}

/// A replay fit: a plant of the twin replayed on the log's inputs.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ReplayFit {
    /// Segments fitted and held out.
    pub segments: [usize; 2],
    /// Where the replays start.
    pub start: ReplayKind,
    /// Optimiser iterations (of the last horizon).
    pub iterations: usize,
    /// How the optimiser ended.
    pub termination: Ended,
    /// Residual evaluations (each a replay of every fitted segment).
    pub evaluations: usize,
    /// Weighted cost before and after.
    pub cost: [f64; 2],
    /// Noise level used for each measured state (its unit).
    pub noise: Vec<(String, f64)>,
    /// The engine's reproducibility floor.
    pub engine_floor: Option<EngineFloor>,
}

/// An equation-error fit: a model of some of the robot's parts fitted to what a log of
/// another format measures, without a replay (its texts are the fit's own).
#[derive(Clone, Debug, serde::Serialize)]
pub struct EquationErrorFit {
    /// What was fitted on which samples, a Markdown sentence or two.
    pub description: String,
    /// What the singular values are of.
    pub singular_values_of: String,
    /// The title of the held-out table.
    pub held_out: String,
}

/// How a fit was made.
#[derive(Clone, Debug, serde::Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Method {
    /// A plant of the twin replayed on the log's inputs.
    Replay(ReplayFit),
    /// A model's equation error on a log of another format.
    EquationError(EquationErrorFit),
}

/// What a fit found.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// The robot.
    pub robot: String,
    /// The plant replayed, or the model fitted.
    pub against: String,
    /// The fitted keys.
    pub parameters: Vec<Parameter>,
    /// Their correlation matrix (rows and columns in the keys' order).
    pub correlation: Vec<Vec<f64>>,
    /// Singular values of the range-scaled Jacobian (or regressors), largest first.
    pub singular_values: Vec<f64>,
    /// Residuals fitted.
    pub residuals: usize,
    /// Their degrees of freedom, m − p.
    pub dof: usize,
    /// The residual variance s² (weighted units for a replay).
    pub s2: f64,
    /// Samples fitted and held out.
    pub samples: [usize; 2],
    /// How it was fitted, with what is particular to the method.
    #[serde(flatten)]
    pub method: Method,
    /// Scores over the held-out part.
    pub holdout: Vec<SignalScore>,
    /// Held-out traces.
    pub traces: Vec<Trace>,
}

/// The residual variance (in units of the noise) above which a report says that the fit
/// does not reach the log's noise: for a correct fit s² is near 1.
pub const FAR_FROM_NOISE: f64 = 4.0;

fn number(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.5}")
    } else {
        "—".into()
    }
}

/// `items` formatted by `f`, joined by `, `.
fn joined<T>(items: &[T], f: impl Fn(&T) -> String) -> String {
    items.iter().map(f).collect::<Vec<_>>().join(", ")
}

impl Report {
    /// The replay fit's own figures, if it was one.
    pub fn replay(&self) -> Option<&ReplayFit> {
        match &self.method {
            Method::Replay(r) => Some(r),
            Method::EquationError(_) => None,
        }
    }

    /// The report as Markdown (`index.md`), for the fit of `log` made by `command`.
    pub fn markdown(&self, log: &Path, command: &str) -> String {
        let mut md = match &self.method {
            Method::Replay(r) => format!(
                include_str!("templates/replay_header.md"),
                robot = self.robot,
                against = self.against,
                command = command,
                warning = match r.termination.converged() {
                    true => String::new(),
                    false => format!(
                        include_str!("templates/not_converged.md"),
                        ended = r
                            .termination
                            .describe(r.iterations)
                            .trim_start_matches("did not converge: ")
                    ),
                },
                log = log.display(),
                fitted = self.samples[0],
                fitted_segments = r.segments[0],
                held = self.samples[1],
                held_segments = r.segments[1],
                residuals = self.residuals,
                dof = self.dof,
                evaluations = r.evaluations,
                cost_before = r.cost[0],
                cost_after = r.cost[1],
                ended = r.termination.describe(r.iterations),
            ),
            Method::EquationError(e) => format!(
                include_str!("templates/equation_error_header.md"),
                robot = self.robot,
                against = self.against,
                command = command,
                log = log.display(),
                description = e.description,
            ),
        };
        md += &self.key_table();
        md += &match &self.method {
            Method::Replay(_) => {
                "\nSingular values of the Jacobian, each column scaled by its key's range: ".into()
            }
            Method::EquationError(e) => format!("\n{}: ", e.singular_values_of),
        };
        md += &joined(&self.singular_values, |s| format!("{s:.3e}"));
        md += &self.correlation_table();
        md += &self.held_out_table();
        if let Some(r) = self.replay() {
            md += &self.noise_and_floor(r);
        }
        md += "\n![held out: logged and predicted](identify.svg)\n";
        md
    }

    /// The table of keys: nominal, first guess where any, fitted, interval, verdict.
    fn key_table(&self) -> String {
        let guessed = self.parameters.iter().any(|p| p.first_guess.is_some());
        let mut md = String::from(if guessed {
            "| key | nominal | first guess | fitted | 95% interval | identifiable |\n|---|---|---|---|---|---|\n"
        } else {
            "| key | nominal | fitted | 95% interval | identifiable |\n|---|---|---|---|---|\n"
        });
        for p in &self.parameters {
            let (fitted, interval) = if p.identifiable {
                (
                    number(p.fitted),
                    format!("{} – {}", number(p.interval[0]), number(p.interval[1])),
                )
            } else {
                ("—".into(), "—".into())
            };
            let guess = match (guessed, p.first_guess) {
                (false, _) => String::new(),
                (true, Some(g)) => format!(" {} |", number(g)),
                (true, None) => " — |".into(),
            };
            md += &format!(
                "| `{}` ({}) | {} |{guess} {} | {} | {} |\n",
                p.key,
                p.unit,
                number(p.nominal),
                fitted,
                interval,
                p.reason.as_deref().unwrap_or("yes")
            );
        }
        md
    }

    /// The correlation matrix of the fitted keys.
    fn correlation_table(&self) -> String {
        let correlated = self.correlation.len();
        let mut md = String::from(".\n\nCorrelation of the fitted keys:\n\n| | ");
        md += &self
            .parameters
            .iter()
            .take(correlated)
            .map(|p| format!("`{}`", p.key))
            .collect::<Vec<_>>()
            .join(" | ");
        md += " |\n|---|";
        md += &"---|".repeat(correlated);
        md += "\n";
        for (p, row) in self.parameters.iter().zip(&self.correlation) {
            // A key with no estimate (not fitted) has no correlation: a dash, not NaN.
            let cell = |c: &f64| match c.is_finite() {
                true => format!("{c:.3}"),
                false => "—".to_string(),
            };
            let cells = row.iter().map(cell).collect::<Vec<_>>();
            md += &format!("| `{}` | {} |\n", p.key, cells.join(" | "));
        }
        md
    }

    /// The held-out scores, before and after the fit.
    fn held_out_table(&self) -> String {
        if self.holdout.is_empty() {
            return String::new();
        }
        let title = match &self.method {
            Method::Replay(_) => include_str!("templates/replay_held_out.md")
                .trim_end()
                .to_string(),
            Method::EquationError(e) => e.held_out.clone(),
        };
        let mut md = format!(
            "\n{title}\n\n| signal | RMSE before | RMSE after | R² before | R² after |\n|---|---|---|---|---|\n"
        );
        for s in &self.holdout {
            md += &format!(
                "| {} ({}) | {:.4e} | {:.4e} | {:.4} | {:.4} |\n",
                s.signal, s.unit, s.rmse_before, s.rmse_after, s.r2_before, s.r2_after
            );
        }
        md
    }

    /// The noise levels used, and for a plant replayed from rest the engine floor and its
    /// flags.
    fn noise_and_floor(&self, r: &ReplayFit) -> String {
        let mut md = String::new();
        if !r.noise.is_empty() {
            md += "\nNoise level of each measured state (second differences of the log): ";
            md += &joined(&r.noise, |(n, s)| format!("{n} {s:.3e}"));
            md += ".\n";
        }
        if let Some(floor) = &r.engine_floor {
            let std_errors = self
                .parameters
                .iter()
                .zip(&floor.std_error)
                .map(|(p, s)| format!("`{}` {s:.3e}", p.key))
                .collect::<Vec<_>>()
                .join(", ");
            md += &format!(
                include_str!("templates/engine_floor.md"),
                how = match r.start {
                    ReplayKind::FromRest =>
                        "this plant is replayed from rest at the log's start, as one segment",
                    ReplayKind::MultipleShooting =>
                        "each segment is replayed from its fitted start",
                },
                replays = floor.replays,
                spread = joined(&floor.spread, |(n, s)| format!("{n} {s:.3e}")),
                std_errors = std_errors,
            );
            let above = floor
                .spread
                .iter()
                .any(|(n, s)| r.noise.iter().any(|(m, level)| m == n && s > level));
            if above {
                md += include_str!("templates/floor_above_noise.md");
            }
        }
        // Once the keys are right the residuals are the noise (and the floor): a residual
        // variance far above 1 means the fit stopped elsewhere, or the plant cannot follow.
        if self.s2 > FAR_FROM_NOISE {
            let why = match r.start {
                ReplayKind::FromRest => "The replay from rest ends far from the log with these keys: the fit has stopped in a local minimum, or this plant cannot follow this log.",
                ReplayKind::MultipleShooting => "The replays end far from the log with these keys: the fit has stopped in a \
                    local minimum, this plant cannot follow this log, or the log's noise \
                    (estimated from its second differences) is below what the replay \
                    reproduces, as a noise-free log's is.",
            };
            md += &format!(
                include_str!("templates/far_from_noise.md"),
                s2 = self.s2,
                why = why
            );
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_robot::{log_of, scenario, Mass};
    use super::super::{identify, Settings};
    use super::*;

    fn fit(max_iterations: usize) -> Report {
        let log = log_of(2.0, 1e-3, 3);
        let settings = Settings {
            keys: vec!["mass".into()],
            max_iterations,
            ..Default::default()
        };
        identify::<Mass>(&scenario(), &log, &settings, &mut |_| {}).unwrap()
    }

    /// A converged fit's report says how it ended in its header and its JSON; one cut at
    /// the iteration limit says so in its first lines, and its key's reason says why it is
    /// not identified.
    #[test]
    fn the_report_says_how_the_fit_ended_and_warns_at_the_top_when_it_did_not_converge() {
        let done = fit(50);
        let md = done.markdown(Path::new("mass.csv"), "twinlab identify mass");
        assert!(md.contains("the fit converged in"), "{md}");
        assert!(!md.contains("did not converge"), "{md}");
        let json = serde_json::to_value(&done).unwrap();
        assert_eq!(json["termination"]["ended"], "converged", "{json}");
        let cut = fit(0);
        let md = cut.markdown(Path::new("mass.csv"), "twinlab identify mass");
        let top = md.lines().take(6).collect::<Vec<_>>().join("\n");
        assert!(top.contains("**The fit did not converge**"), "{md}");
        assert!(
            md.contains("not identified: the fit stopped at the iteration limit"),
            "{md}"
        );
        let json = serde_json::to_value(&cut).unwrap();
        assert_eq!(json["termination"]["ended"], "iteration_limit", "{json}");
    }
}
