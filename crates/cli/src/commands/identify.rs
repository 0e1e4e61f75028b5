//! `twinlab identify`: the fit and its output directory.
//!
//! `DIR/index.md` is written last, through a rename: a directory whose fit failed or was cut
//! short has no `index.md` (a stale one from an earlier fit is removed before the fit
//! starts), so it never looks complete.

use crate::args::{build_scenario, ScenarioArgs};
use crate::output::{say, write_atomically, write_figure};
use anyhow::{bail, Context, Result};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use twinlab_lab::identify::{Report, Settings};
use twinlab_lab::twin::Role;
use twinlab_lab::{Figure, LabRobot, Registry};

/// `twinlab identify ROBOT --log FILE --fit KEY,… --out DIR`.
#[derive(clap::Args, Debug)]
pub struct IdentifyArgs {
    /// Robot name.
    pub robot: String,
    /// The log: twinlab's `run` CSV or Parquet table, the documented CSV layout (`t [s]`,
    /// then the robot's state and input names with units; docs/identify.md), or a log of
    /// another format the robot offers a fit of (a PX4 flight log, `.ulg`).
    #[arg(long)]
    pub log: PathBuf,
    /// Scenario keys to fit, comma separated (each robot declares which, with bounds). A
    /// log of another format is fitted on the robot's own set for it and takes none.
    #[arg(long, value_delimiter = ',')]
    pub fit: Vec<String>,
    /// The plant replayed on the log's inputs: the Rapier physics or the analytic model.
    #[arg(long, default_value = "physics", value_parser = ["physics", "model"])]
    pub against: String,
    /// The share of the log, at its end, held out of the fit and scored.
    #[arg(long, default_value_t = 0.3)]
    pub holdout: f64,
    /// Segment length (s): each segment is replayed from its start state, which is
    /// fitted beside the keys (anchored to the logged one). A plant replayed only from
    /// rest (a car's physics) is fitted as one segment from the log's start, over
    /// horizons that double from this length.
    #[arg(long, default_value_t = 1.0)]
    pub segment: f64,
    /// Residuals at every N-th sample (0: as many as keep them at 50 Hz or slower).
    #[arg(long, default_value_t = 0)]
    pub stride: usize,
    /// Start every key from the scenario's value, not from the robot's equation-error
    /// first guess (where it has one).
    #[arg(long)]
    pub no_first_guess: bool,
    /// Add white Gaussian noise of this standard deviation (in each state's unit) to the
    /// log's measured states before the fit: a synthetic log's sensors.
    #[arg(long)]
    pub add_noise: Option<f64>,
    /// The seed of `--add-noise`.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Levenberg–Marquardt iterations at most.
    #[arg(long, default_value_t = 50)]
    pub max_iterations: usize,
    /// Keep the report of a fit that did not converge and exit with 0 (by default such a
    /// fit identifies no key and the command exits with 3).
    #[arg(long)]
    pub accept_unconverged: bool,
    /// Output directory: index.md, calibrated.toml, identify.json, identify.svg.
    #[arg(long)]
    pub out: PathBuf,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

impl IdentifyArgs {
    /// Fits the log and writes the directory.
    pub fn run(self, registry: &Registry) -> Result<()> {
        let robot = registry.robot(&self.robot)?;
        let sc = build_scenario(robot, &self.scenario)?;
        if let Some(format) = robot.unfitted_format(&sc, &self.log)? {
            let fitting: Vec<&str> = registry
                .robots()
                .iter()
                .filter(|r| {
                    let sc = r.default_scenario();
                    matches!(r.unfitted_format(&sc, &self.log), Ok(None))
                })
                .map(|r| r.name())
                .collect();
            let others = match fitting[..] {
                [] => "no robot of this lab fits one".to_string(),
                _ => format!("fitted by {}", fitting.join(", ")),
            };
            bail!(
                "--log {}: a {format} log, which {} has no fit of ({others})",
                self.log.display(),
                robot.name()
            );
        }
        let settings = Settings {
            keys: self.fit,
            against: if self.against == "model" {
                Role::Model("model")
            } else {
                Role::Physics
            },
            holdout: self.holdout,
            segment: self.segment,
            max_iterations: self.max_iterations,
            stride: self.stride,
            first_guess: !self.no_first_guess,
        };
        let noise = self.add_noise.map(|s| (s, self.seed));
        let output = Output {
            dir: &self.out,
            quiet: self.quiet,
            json: self.json,
        };
        let report = identify(robot, &sc, &self.log, &settings, noise, &output)?;
        match report.replay() {
            Some(r) if !r.termination.converged() && !self.accept_unconverged => {
                let ended = r.termination.describe(r.iterations);
                Err(NotConverged(format!(
                    "the fit {ended} (its report, which identifies no key, is {}); --max-iterations to let it go on, or --accept-unconverged to keep it as it is",
                    self.out.join("index.md").display()
                ))
                .into())
            }
            _ => Ok(()),
        }
    }
}

/// A fit that did not converge: its own exit status ([`NotConverged::EXIT`]).
#[derive(Debug)]
pub struct NotConverged(String);

impl NotConverged {
    /// The exit status of a fit that did not converge.
    pub const EXIT: u8 = 3;
}

impl std::fmt::Display for NotConverged {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NotConverged {}

/// Where the fit's directory goes and what is printed.
struct Output<'a> {
    dir: &'a Path,
    quiet: bool,
    json: bool,
}

/// The fit of `log` by `robot`, written into its directory: its report.
fn identify(
    robot: &dyn LabRobot,
    scenario: &toml::Value,
    log: &Path,
    settings: &Settings,
    noise: Option<(f64, u64)>,
    output: &Output<'_>,
) -> Result<Report> {
    let (out, quiet, json) = (output.dir, output.quiet, output.json);
    std::fs::create_dir_all(out).with_context(|| format!("--out {}", out.display()))?;
    let index = out.join("index.md");
    if index.exists() {
        std::fs::remove_file(&index).with_context(|| format!("removing {}", index.display()))?;
    }
    let terminal = std::io::stderr().is_terminal();
    let mut progress = |line: &str| {
        if quiet {
            return;
        }
        if terminal {
            eprint!("\r\x1b[2K{line}");
        } else {
            eprintln!("{line}");
        }
    };
    let result = robot
        .identify(scenario, log, settings, noise, &mut progress)
        .map_err(anyhow::Error::from);
    if terminal && !quiet {
        eprintln!();
    }
    let (report, calibrated) = result?;
    let command: Vec<String> = std::env::args().collect();
    let command = command.join(" ");
    std::fs::write(
        out.join("calibrated.toml"),
        format!(
            "# {} scenario with the keys `twinlab identify` could identify set to their fitted values\n# ({command})\n{}",
            robot.name(),
            toml::to_string(&calibrated)?
        ),
    )
    .with_context(|| format!("writing {}", out.join("calibrated.toml").display()))?;
    let json_text = serde_json::to_string_pretty(&serde_json::json!({
        "report": report,
        "provenance": {
            "command": command,
            "log": log.display().to_string(),
            "log_bytes": std::fs::metadata(log).map(|m| m.len()).unwrap_or(0),
            "twinlab": env!("CARGO_PKG_VERSION"),
            "noise_added": noise.map(|(s, seed)| serde_json::json!({"sigma": s, "seed": seed})),
        }
    }))?;
    write_atomically(&out.join("identify.json"), &json_text)?;
    if let Some(trace) = report.traces.first() {
        write_figure(
            out,
            &Figure::Lines {
                name: "identify".into(),
                title: format!(
                    "{}: held-out {}, logged and predicted",
                    robot.name(),
                    trace.signal
                ),
                x_label: "t (s)".into(),
                y_label: trace.signal.clone(),
                x: trace.t.clone(),
                series: vec![
                    ("logged".into(), trace.logged.clone()),
                    ("before the fit".into(), trace.before.clone()),
                    ("after the fit".into(), trace.after.clone()),
                ],
                log_y: false,
                thresholds: Vec::new(),
            },
        )?;
    }
    let md = report.markdown(log, &command);
    write_atomically(&index, &md)?;
    if json {
        say(&json_text);
    } else if quiet {
        say(&format!("wrote {}", index.display()));
    } else {
        say(&md);
        say(&format!("wrote {}", out.display()));
    }
    Ok(report)
}
