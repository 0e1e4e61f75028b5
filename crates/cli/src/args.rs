//! The command line's arguments: the subcommands, the scenario selection they share, and
//! the scenario those arguments make.

use anyhow::{anyhow, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use twinlab_lab::scenario::apply_override_value;
use twinlab_lab::LabRobot;

/// Scenario selection shared by the subcommands that run one.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ScenarioArgs {
    /// Scenario file (TOML); keys not in it keep their defaults.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Override a scenario key, e.g. `--set initial.theta=0.3` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Simulated duration (s); the same as `--set duration=…`.
    #[arg(long)]
    pub duration: Option<f64>,
}

/// The `twinlab` command line.
#[derive(Parser, Debug)]
#[command(
    name = "twinlab",
    version,
    about = "Digital twins of textbook robots: Rapier physics vs the textbook models"
)]
#[command(
    after_help = "Examples:\n  twinlab run cartpole --set initial.theta=0.3 --out cp.rrd --csv cp.csv\n  twinlab validate all --out report/\n  twinlab sweep cartpole --over initial.theta=0..0.8 --steps 17 --over initial.theta_dot=-2..2\n  twinlab linearize cartpole --source physics --json\n  twinlab bench cartpole"
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands and their arguments.
#[derive(Subcommand, Debug)]
#[allow(missing_docs)]
pub enum Command {
    /// Run one scenario: physics and models in lockstep, a Rerun recording, a summary.
    #[command(
        after_help = "Examples:\n  twinlab run cartpole\n  twinlab run cartpole --scenario assets/scenarios/cartpole_large_angle.toml --csv run.csv\n  twinlab run particle --set mode=constant_force --set force=2 --duration 3\n  twinlab run cartpole --list-keys"
    )]
    Run {
        /// Robot name.
        robot: String,
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Recording to write (default `<robot>.rrd`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the time series as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Also write the time series as Parquet (units in the field metadata, the
        /// scenario and provenance in the schema's).
        #[arg(long)]
        parquet: Option<PathBuf>,
        /// The seed of the run's random numbers (`--set seed=…`, for robots that draw any).
        #[arg(long)]
        seed: Option<u64>,
        /// Print the summary as JSON instead of Markdown.
        #[arg(long)]
        json: bool,
        /// Print every scenario key with its default and exit.
        #[arg(long)]
        list_keys: bool,
    },
    /// Run every model-vs-physics comparison and write a report (Markdown, SVG, CSV).
    #[command(
        after_help = "Examples:\n  twinlab validate\n  twinlab validate cartpole --out report/"
    )]
    Validate {
        /// Robot name, or `all`.
        #[arg(default_value = "all")]
        robot: String,
        /// Report directory.
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// No progress lines.
        #[arg(long)]
        quiet: bool,
        /// Print what was written, per robot, as JSON (files, seconds, provenance).
        #[arg(long)]
        json: bool,
        /// Draw the report's random numbers (the quadrotor's sensor noise and random
        /// initial states) from this seed instead of the fixed ones.
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Sweep scenario keys on a grid or a sampled design; write CSV, a manifest, figures.
    #[command(
        after_help = "Examples:\n  twinlab sweep cartpole --over initial.theta=0.05..0.8 --steps 16\n  twinlab sweep cartpole --over initial.theta=0..0.8 --over initial.theta_dot=-3..3 --steps 21 --out roa/\n  twinlab sweep particle --over kd=1..10 --steps 10 --threads 1"
    )]
    Sweep {
        /// Robot name.
        robot: String,
        /// An axis, repeatable: `key=start..end:count`, `key=start..end` (`--steps`
        /// values, or a range for `--sample`) or `key=[v1, v2, …]`.
        #[arg(long, required = true, value_name = "AXIS")]
        over: Vec<String>,
        /// Values of a range axis given without `:count`.
        #[arg(long, default_value_t = 11)]
        steps: usize,
        /// Run N points sampled over the axes' ranges instead of the grid.
        #[arg(long, value_name = "N")]
        sample: Option<usize>,
        /// The sampled design: lhs (Latin hypercube), sobol (scrambled) or uniform.
        #[arg(long, default_value = "lhs", value_parser = ["lhs", "sobol", "uniform"])]
        design: String,
        /// Seed of the sampled design.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run only shard K of N (1-based); default: the SLURM array task or Kubernetes
        /// Indexed Job index from the environment, else the whole sweep.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Output directory.
        #[arg(long, default_value = "sweep")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar and no summary.
        #[arg(long)]
        quiet: bool,
        /// Print the manifest as JSON instead of the summary.
        #[arg(long)]
        json: bool,
        /// The table's format: csv, or parquet (written beside the CSV, which merge reads).
        #[arg(long, default_value = "csv", value_parser = ["csv", "parquet"])]
        format: String,
    },
    /// Join the shards of a sweep (their output directories or manifests) into its table.
    #[command(
        after_help = "Examples:\n  twinlab merge shards/\n  twinlab merge part1/ part2/ part3/ --out merged/\n  twinlab merge shards/ --allow-partial"
    )]
    Merge {
        /// Shard output directories (or manifest files).
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Where the merged table, manifest and figures go.
        #[arg(long, default_value = "merged")]
        out: PathBuf,
        /// Write the table even if points are missing (the manifest lists them).
        #[arg(long)]
        allow_partial: bool,
        /// Print the merged manifest as JSON instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// A, B, K and closed-loop poles from one or all sources, side by side.
    #[command(
        after_help = "Examples:\n  twinlab linearize cartpole\n  twinlab linearize cartpole --source physics --json"
    )]
    Linearize {
        /// Robot name.
        robot: String,
        /// analytic, seed, physics or all.
        #[arg(long, default_value = "all", value_parser = ["analytic", "seed", "physics", "all"])]
        source: String,
        /// JSON output.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        scenario: ScenarioArgs,
    },
    /// Write the ballbot's URDF from its parameter file (the committed assets/ballbot.urdf is
    /// this output; a test checks it).
    #[command(
        name = "generate-urdf",
        after_help = "Examples:\n  twinlab generate-urdf\n  twinlab generate-urdf --ideal --out assets/ballbot_ideal.urdf\n  twinlab generate-urdf --params my_ballbot.toml --out my_ballbot.urdf"
    )]
    GenerateUrdf {
        /// Parameter file.
        #[arg(long, default_value = "assets/ballbot.toml")]
        params: PathBuf,
        /// URDF to write (`-` for standard output).
        #[arg(long, default_value = "assets/ballbot.urdf")]
        out: PathBuf,
        /// The ideal-omniwheel variant: no rollers, their mass in the hubs (for
        /// `--set wheels="ideal"`).
        #[arg(long)]
        ideal: bool,
    },
    /// Write a robot for a peer engine: `mjcf` is MuJoCo's format (the same tree, inertials,
    /// joints, limits and actuators as the URDF and scenario).
    #[command(
        after_help = "Examples:\n  twinlab export mjcf cartpole --out cartpole.xml\n  twinlab export mjcf quadrotor --set gravity=9.80665\n  twinlab export mjcf particle --out -"
    )]
    Export {
        /// The format.
        #[arg(value_parser = ["mjcf"])]
        format: String,
        /// Robot name.
        robot: String,
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// File to write (`-`, the default, for standard output).
        #[arg(long, default_value = "-")]
        out: PathBuf,
    },
    /// Steps per second, real-time factor, time per step in physics, controller, recording.
    #[command(
        after_help = "Examples:\n  twinlab bench cartpole\n  twinlab bench particle --duration 60\n  twinlab bench ballbot --duration 20 --repeat 5"
    )]
    Bench {
        /// Robot name.
        robot: String,
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// JSON output.
        #[arg(long)]
        json: bool,
        /// Run the benchmark this many times and report the median run (and every run's
        /// steps/s): wall-clock figures on a shared machine scatter from run to run.
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// Skip the second, recorded run (what recording costs is then not measured): for
        /// timing the closed loop alone, under a profiler or beside a peer engine.
        #[arg(long)]
        no_recorded_run: bool,
        /// Batch throughput instead: this many independent copies of the closed loop, run
        /// one after the other and then side by side on every core; prints both aggregate
        /// rates and their ratio (no recorded run; with `--repeat`, the two alternate and
        /// the medians are reported).
        #[arg(long, default_value_t = 1)]
        worlds: usize,
    },
    /// Fit scenario keys to a log: fitted values with 95% intervals, what the log cannot
    /// identify and why, held-out scores, and a calibrated scenario for `run --scenario`
    #[command(
        after_help = "Examples:\n  twinlab run cartpole --set physics.pole_mass_scale=1.25 --set physics.pole_length_scale=0.9 --set excitation.amplitude=3 --duration 20 --csv log.csv\n  twinlab identify cartpole --log log.csv --fit physics.pole_mass_scale,physics.pole_length_scale --add-noise 0.001 --set excitation.amplitude=3 --out fit/\n  twinlab identify cartpole --log log.csv --fit physics.pole_mass_scale,physics.pole_length_scale --against model --out fit-model/"
    )]
    Identify {
        /// Robot name.
        robot: String,
        /// The log: twinlab's `run` CSV, the documented CSV layout (`t [s]`, then the
        /// robot's state and input names with units; docs/identify.md), or for the
        /// quadrotor a PX4 flight log (`.ulg`).
        #[arg(long)]
        log: PathBuf,
        /// Scenario keys to fit, comma separated (each robot declares which, with bounds).
        /// A PX4 flight log (`.ulg`, quadrotor) fits its own set and takes none.
        #[arg(long, value_delimiter = ',')]
        fit: Vec<String>,
        /// The plant replayed on the log's inputs: the Rapier physics or the analytic model.
        #[arg(long, default_value = "physics", value_parser = ["physics", "model"])]
        against: String,
        /// The share of the log, at its end, held out of the fit and scored.
        #[arg(long, default_value_t = 0.3)]
        holdout: f64,
        /// Segment length (s): each segment is replayed from its start state, which is
        /// fitted beside the keys (anchored to the logged one). A plant replayed only from
        /// rest (the vehicle's physics) is fitted as one segment from the log's start, over
        /// horizons that double from this length.
        #[arg(long, default_value_t = 1.0)]
        segment: f64,
        /// Residuals at every N-th sample (0: as many as keep them at 50 Hz or slower).
        #[arg(long, default_value_t = 0)]
        stride: usize,
        /// Start every key from the scenario's value, not from the robot's equation-error
        /// first guess (where it has one: the quadrotor's thrust and drag scales).
        #[arg(long)]
        no_first_guess: bool,
        /// Add white Gaussian noise of this standard deviation (in each state's unit) to the
        /// log's measured states before the fit: a synthetic log's sensors.
        #[arg(long)]
        add_noise: Option<f64>,
        /// The seed of `--add-noise`.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Levenberg–Marquardt iterations at most.
        #[arg(long, default_value_t = 50)]
        max_iterations: usize,
        /// Output directory: index.md, calibrated.toml, identify.json, identify.svg.
        #[arg(long)]
        out: PathBuf,
        /// No progress on stderr.
        #[arg(long)]
        quiet: bool,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        scenario: ScenarioArgs,
    },
}

/// The robot a command names, if it names one (`validate` may say `all`).
pub fn named_robot(cmd: &Command) -> Option<&str> {
    match cmd {
        Command::Run { robot, .. }
        | Command::Sweep { robot, .. }
        | Command::Linearize { robot, .. }
        | Command::Bench { robot, .. }
        | Command::Export { robot, .. }
        | Command::Identify { robot, .. } => Some(robot.as_str()),
        Command::Validate { robot, .. } => Some(robot.as_str()).filter(|r| *r != "all"),
        Command::GenerateUrdf { .. } | Command::Merge { .. } => None,
    }
}

/// Default scenario, then the file, then `--duration`, then every `--set` (types and keys
/// checked; ranges are checked by the command that builds the experiment from it, once).
pub fn build_scenario(robot: &dyn LabRobot, args: &ScenarioArgs) -> Result<toml::Value> {
    let mut v = match &args.scenario {
        Some(path) => {
            let text = twinlab_lab::scenario::read_toml_text(path)
                .map_err(|e| anyhow!("{}: cannot read scenario: {e}", path.display()))?;
            robot.parse_scenario(&text, &path.display().to_string())?
        }
        None => robot.default_scenario(),
    };
    if let Some(d) = args.duration {
        v = apply_override_value(&v, &format!("duration={d}"))?;
    }
    for s in &args.set {
        v = apply_override_value(&v, s)?;
    }
    Ok(v)
}
