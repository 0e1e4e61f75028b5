//! The robot-agnostic interface the `twinlab` command-line lab drives.
//!
//! Scenarios cross this boundary as TOML values, so the lab can load files, apply
//! `--set key=value` and sweep any key without knowing a robot's scenario type; each robot
//! converts to its own typed, validated scenario.

use serde::Serialize;
use std::path::Path;

/// Any failure inside a robot's lab entry, with its message.
#[derive(Debug, thiserror::Error)]
#[error("{robot}: {message}")]
pub struct LabError {
    /// The robot.
    pub robot: &'static str,
    /// What went wrong (already naming file, key or quantity).
    pub message: String,
}

/// A named column of numbers (a time series, a sweep axis, a metric).
#[derive(Clone, Debug, Serialize)]
pub struct Column {
    /// Header.
    pub name: String,
    /// Values.
    pub values: Vec<f64>,
}

/// A column's name and what it reads from each item, for [`Column::table`].
pub type NamedColumn<'a, T> = (&'a str, &'a dyn Fn(&T) -> f64);

impl Column {
    /// The column `name` of `f` over `items`.
    pub fn of<T>(name: &str, items: &[T], f: impl Fn(&T) -> f64) -> Self {
        Self {
            name: name.into(),
            values: items.iter().map(f).collect(),
        }
    }

    /// A table over `items`: one column per name and function, in order.
    pub fn table<T>(items: &[T], columns: &[NamedColumn<T>]) -> Vec<Self> {
        columns
            .iter()
            .map(|(name, f)| Self::of(name, items, f))
            .collect()
    }
}

/// The rest of a Markdown table's header row after its corner cell — one column per value —
/// and the separator row: ` v1 | v2 |` then `|---|---|---|`.
pub fn markdown_columns(values: &[f64]) -> String {
    let mut md: String = values.iter().map(|v| format!(" {v} |")).collect();
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(values.len()));
    md.push('\n');
    md
}

/// What `run` produced.
pub struct RunOutput {
    /// Human-readable summary (Markdown).
    pub markdown: String,
    /// Machine-readable summary.
    pub json: serde_json::Value,
    /// Time series for CSV export (first column: time).
    pub series: Vec<Column>,
}

/// Which linearisation `linearize` reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearizationSource {
    /// Exact Jacobians of the project's analytic model (automatic differentiation).
    Analytic,
    /// Finite differences of the source document's printed (corrected) equations.
    Seed,
    /// Finite differences of the Rapier plant.
    Physics,
}

impl LinearizationSource {
    /// Every source, in the order `linearize --source all` lists them.
    pub const ALL: [LinearizationSource; 3] = [
        LinearizationSource::Analytic,
        LinearizationSource::Seed,
        LinearizationSource::Physics,
    ];
    /// Its name on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            LinearizationSource::Analytic => "analytic",
            LinearizationSource::Seed => "seed",
            LinearizationSource::Physics => "physics",
        }
    }
}

/// A linearisation and the design on it.
#[derive(Clone, Debug, Serialize)]
pub struct LinearizationOutput {
    /// Source name.
    pub source: &'static str,
    /// State names.
    pub states: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// A (rows).
    pub a: Vec<Vec<f64>>,
    /// B (rows).
    pub b: Vec<Vec<f64>>,
    /// LQR gain on this linearisation with the scenario's weights (rows), if the robot's
    /// controller is designed on one (left out of the JSON otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k: Option<Vec<Vec<f64>>>,
    /// Closed-loop poles `[re, im]` of that design, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop_poles: Option<Vec<[f64; 2]>>,
}

impl LinearizationOutput {
    /// The output for `source`: `(A, B)` with its state and input names, and the LQR design
    /// on it, if any (its gain and its closed-loop poles as continuous-time poles).
    pub fn new(
        source: LinearizationSource,
        states: &[&str],
        inputs: &[&str],
        lin: &twinlab_models::Linearization,
        design: Option<&twinlab_control::LqrDesign>,
    ) -> Self {
        Self {
            source: source.name(),
            states: states.iter().map(|s| s.to_string()).collect(),
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: design.map(|d| rows(&d.k)),
            closed_loop_poles: design
                .map(|d| d.continuous_poles().iter().map(|c| [c.re, c.im]).collect()),
        }
    }
}

/// A figure for the report, produced as data (the lab draws it).
#[derive(Clone, Debug)]
pub enum Figure {
    /// Lines `y(x)`, one per series, optionally with a log y axis.
    Lines {
        /// File stem.
        name: String,
        /// Title.
        title: String,
        /// x label.
        x_label: String,
        /// y label.
        y_label: String,
        /// x values shared by the series.
        x: Vec<f64>,
        /// `(label, y)` series.
        series: Vec<(String, Vec<f64>)>,
        /// Logarithmic y axis.
        log_y: bool,
        /// Horizontal reference lines `(label, y)`.
        thresholds: Vec<(String, f64)>,
    },
}

/// One robot's part of the validation report.
pub struct ReportSection {
    /// Heading.
    pub title: String,
    /// Markdown body: tables and one sentence per finding (figures are linked by name).
    pub markdown: String,
    /// Figures to draw.
    pub figures: Vec<Figure>,
    /// Raw numbers as CSV tables `(file stem, columns)`.
    pub tables: Vec<(String, Vec<Column>)>,
}

/// Benchmark figures of one robot's closed loop.
#[derive(Clone, Debug, Serialize)]
pub struct BenchOutput {
    /// What ran.
    pub description: String,
    /// Simulated seconds.
    pub simulated: f64,
    /// Physics steps.
    pub physics_steps: u64,
    /// Wall seconds in total.
    pub wall: f64,
    /// Physics steps per wall second.
    pub steps_per_second: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Mean wall time per physics step in the engine (µs).
    pub physics_us_per_step: f64,
    /// … in the controllers (µs per physics step).
    pub controller_us_per_step: f64,
    /// … in recording (µs per physics step); NaN when not measured (`--no-recorded-run`,
    /// or runs over 10 minutes of simulated time, skip the recorded run).
    pub recording_us_per_step: f64,
    /// The physics' state at the end of the run, by name (to judge drift).
    pub final_state: Vec<(String, f64)>,
    /// Peak resident memory of the process (MiB), where the OS says it (Linux).
    pub peak_rss_mib: Option<f64>,
}

/// Peak resident set size of this process (MiB), from `/proc/self/status` (`VmHWM`).
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// A robot the lab can drive.
pub trait LabRobot: Send + Sync {
    /// Its name on the command line.
    fn name(&self) -> &'static str;
    /// One line about it.
    fn describe(&self) -> &'static str;
    /// The default scenario as a TOML value.
    fn default_scenario(&self) -> toml::Value;
    /// Parses scenario file text (missing keys take defaults; errors name line and column).
    fn parse_scenario(&self, text: &str, source_name: &str) -> Result<toml::Value, LabError>;
    /// Checks a scenario value (types, unknown keys, ranges).
    fn check_scenario(&self, scenario: &toml::Value) -> Result<(), LabError>;
    /// The seeds of a scenario's random numbers, by what they draw (empty: none).
    fn seeds(&self, scenario: &toml::Value) -> Result<Vec<(String, u64)>, LabError>;
    /// The assets a scenario reads, named as given and hashed (for manifests).
    fn assets(
        &self,
        scenario: &toml::Value,
    ) -> Result<Vec<twinlab_sim::assets::AssetRef>, LabError>;
    /// Runs a scenario, recording to `rrd` if given.
    fn run(&self, scenario: &toml::Value, rrd: Option<&Path>) -> Result<RunOutput, LabError>;
    /// Runs a scenario without recording and returns named figures of merit (for sweeps).
    fn evaluate(&self, scenario: &toml::Value) -> Result<Vec<(String, f64)>, LabError>;
    /// The linearisation sources this robot has (`linearize --source all` uses these).
    fn linearization_sources(&self) -> Vec<LinearizationSource>;
    /// The linearisation of `source` at the scenario's operating point.
    fn linearize(
        &self,
        scenario: &toml::Value,
        source: LinearizationSource,
    ) -> Result<LinearizationOutput, LabError>;
    /// The validation report section (deterministic: the same every run).
    fn validate(&self) -> Result<ReportSection, LabError>;
    /// The same with the report's random numbers drawn from `seed`.
    fn validate_seeded(&self, seed: u64) -> Result<ReportSection, LabError>;
    /// The scenario's robot as a MuJoCo MJCF document.
    fn export_mjcf(&self, scenario: &toml::Value) -> Result<String, LabError>;
    /// A benchmark of the closed loop with recording off, then (with `recorded_run`) the
    /// same run recorded, for what the recording costs per step.
    fn bench(&self, scenario: &toml::Value, recorded_run: bool) -> Result<BenchOutput, LabError>;
    /// An environment on the scenario's plant labelled `plant` (`physics`, a model's name,
    /// `linear`) at action level `action` (`plant`: its own input), reset to the scenario's
    /// initial state.
    fn make_env(
        &self,
        scenario: &toml::Value,
        plant: &str,
        action: &str,
    ) -> Result<Box<dyn crate::env::Env + '_>, LabError>;
}

/// Converts a TOML scenario into a robot's typed scenario, naming the robot in errors.
pub fn typed<T: serde::de::DeserializeOwned>(
    robot: &'static str,
    v: &toml::Value,
) -> Result<T, LabError> {
    v.clone().try_into().map_err(|e: toml::de::Error| LabError {
        robot,
        message: format!("scenario: {e}"),
    })
}

/// A typed scenario as a TOML value.
pub fn untyped<T: Serialize>(robot: &'static str, s: &T) -> Result<toml::Value, LabError> {
    toml::Value::try_from(s).map_err(|e| LabError {
        robot,
        message: format!("scenario: {e}"),
    })
}

/// Wraps any displayable error as a [`LabError`] of `robot`.
pub fn lab_err(robot: &'static str) -> impl Fn(&dyn std::fmt::Display) -> LabError {
    move |e| LabError {
        robot,
        message: e.to_string(),
    }
}

/// The robots a lab knows, in the order help texts and `validate all` list them. The
/// built-in robots are [`crate::registry::builtin`]; a downstream crate adds its own with
/// [`Registry::with`] and hands the registry to the command line.
#[derive(Default)]
pub struct Registry {
    robots: Vec<Box<dyn LabRobot>>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }
    /// The registry with `robot` added at the end (a robot of the same name is replaced).
    pub fn with(mut self, robot: Box<dyn LabRobot>) -> Self {
        self.robots.retain(|r| r.name() != robot.name());
        self.robots.push(robot);
        self
    }
    /// Every robot, in order.
    pub fn robots(&self) -> &[Box<dyn LabRobot>] {
        &self.robots
    }
    /// Every robot's name, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.robots.iter().map(|r| r.name()).collect()
    }
    /// The registry's robot called `name`, taken out of it, or an error listing the known
    /// ones.
    pub fn take(mut self, name: &str) -> Result<Box<dyn LabRobot>, String> {
        let err = self.get(name).err();
        match self.robots.iter().position(|r| r.name() == name) {
            Some(i) => Ok(self.robots.swap_remove(i)),
            None => Err(err.unwrap_or_default()),
        }
    }
    /// The robot called `name`, or an error listing the known ones.
    pub fn get(&self, name: &str) -> Result<&dyn LabRobot, String> {
        self.robots
            .iter()
            .find(|r| r.name() == name)
            .map(|r| r.as_ref())
            .ok_or_else(|| {
                format!(
                    "unknown robot `{name}`; known robots: {}",
                    self.names().join(", ")
                )
            })
    }
}

/// Matrix rows for JSON.
pub fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// Time series columns from a trajectory: `t`, then `<label>.<state>` and `<label>.<input>`.
pub fn trajectory_columns(
    label: &str,
    t: &crate::Trajectory,
    states: &[&str],
    inputs: &[&str],
    with_time: bool,
) -> Vec<Column> {
    let mut out = Vec::new();
    if with_time {
        out.push(Column {
            name: "t".into(),
            values: t.t.clone(),
        });
    }
    for (i, s) in states.iter().enumerate() {
        out.push(Column {
            name: format!("{label}.{s}"),
            values: t.component(i),
        });
    }
    for (i, s) in inputs.iter().enumerate() {
        out.push(Column {
            name: format!("{label}.{s}"),
            values: t.input(i),
        });
    }
    out
}

/// Benchmark figures from a physics-only run with recording off (`off`, taking `wall`
/// seconds) and a full recorded run (`recorded`, for the recording cost per step).
pub fn bench_output(
    description: String,
    simulated: f64,
    off: &crate::TwinTimings,
    wall: f64,
    recorded: &crate::TwinTimings,
) -> BenchOutput {
    let steps = off.physics_steps.max(1) as f64;
    BenchOutput {
        description,
        simulated,
        physics_steps: off.physics_steps,
        wall,
        steps_per_second: steps / wall,
        real_time_factor: simulated / wall,
        physics_us_per_step: 1e6 * off.physics / steps,
        controller_us_per_step: 1e6 * off.controller / steps,
        recording_us_per_step: 1e6 * recorded.observer / recorded.physics_steps.max(1) as f64,
        final_state: Vec::new(),
        peak_rss_mib: peak_rss_mib(),
    }
}

/// A robot's benchmark both ways: `twin` (the physics member alone) run for `duration`
/// with recording off, then `recorded_run` writing a scratch recording, for what the
/// recording costs per step (skipped when `record` is false, or past 600 s of simulated
/// time: the recording cost is then NaN).
#[allow(clippy::too_many_arguments)]
pub fn bench_twin<E: std::fmt::Display>(
    robot: &'static str,
    description: String,
    mut twin: crate::twin::Twin,
    duration: f64,
    dt: f64,
    steps_per_control: usize,
    limits: &crate::twin::Saturation,
    record: bool,
    recorded_run: impl FnOnce(&twinlab_record::Recorder) -> Result<crate::TwinTimings, E>,
) -> Result<BenchOutput, LabError> {
    // Keep only the latest sample: memory stays flat however long the run.
    twin.keep_history = false;
    let started = std::time::Instant::now();
    let off = twin
        .run(duration, dt, steps_per_control, limits, |_| Ok(()))
        .map_err(|e| lab_err(robot)(&e))?;
    let wall = started.elapsed().as_secs_f64();
    let final_state = twin
        .members
        .first()
        .and_then(|m| m.trajectory.x.last())
        .map(|x| {
            twin.state_names
                .iter()
                .cloned()
                .zip(x.iter().copied())
                .collect()
        })
        .unwrap_or_default();
    // Peak memory of the physics run alone, before a recorded run adds its buffers.
    let peak = peak_rss_mib();
    let recorded = if record && duration <= 600.0 {
        let scratch = ScratchRecording::new(robot);
        let rec = twinlab_record::Recorder::create("twinlab_bench", &scratch.0)
            .map_err(|e| lab_err(robot)(&e))?;
        let t = recorded_run(&rec).map_err(|e| lab_err(robot)(&e))?;
        rec.finish().map_err(|e| lab_err(robot)(&e))?;
        Some(t)
    } else {
        None
    };
    let mut out = bench_output(
        description,
        duration,
        &off,
        wall,
        recorded.as_ref().unwrap_or(&crate::TwinTimings::default()),
    );
    if recorded.is_none() {
        out.recording_us_per_step = f64::NAN;
    }
    out.final_state = final_state;
    out.peak_rss_mib = peak;
    Ok(out)
}

/// A scratch recording path in the temporary directory, removed when dropped.
pub struct ScratchRecording(pub std::path::PathBuf);

impl ScratchRecording {
    /// A new scratch path for `robot`.
    pub fn new(robot: &str) -> Self {
        Self(std::env::temp_dir().join(format!("twinlab_bench_{robot}_{}.rrd", std::process::id())))
    }
}

impl Drop for ScratchRecording {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs `run` with a recorder writing `rrd` (if given), finishing the recording even when
/// the run fails so that what was logged stays readable; errors name `robot`.
pub fn record_run<T, E: std::fmt::Display>(
    robot: &'static str,
    app_id: &str,
    rrd: Option<&Path>,
    run: impl FnOnce(Option<&twinlab_record::Recorder>) -> Result<T, E>,
) -> Result<T, LabError> {
    let rec = rrd
        .map(|p| twinlab_record::Recorder::create(app_id, p))
        .transpose()
        .map_err(|e| lab_err(robot)(&e))?;
    let result = run(rec.as_ref());
    if let Some(rec) = rec {
        rec.finish().map_err(|e| lab_err(robot)(&e))?;
    }
    result.map_err(|e| lab_err(robot)(&e))
}
