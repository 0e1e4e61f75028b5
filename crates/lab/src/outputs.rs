//! What the lab commands produce, as data: errors, columns, run and linearisation outputs,
//! report sections and figures, benchmark figures; and the conversions of scenarios between
//! TOML values and a robot's typed scenario.

use serde::Serialize;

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
    /// What `k` is, in words: "discrete LQR on the zero-order-hold model at the control
    /// period T = … s" (the built-in robots), or what the robot's `linearize` says.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_is: Option<String>,
    /// The LQR design's kind, as the run summary's `lqr.kind`: `{"discrete": {"dt": T}}`
    /// or `"continuous"` (absent when `k` is not an LQR gain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k_kind: Option<twinlab_control::LqrKind>,
    /// Closed-loop poles `[re, im]` of that design, if any, in continuous time (1/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop_poles: Option<Vec<[f64; 2]>>,
    /// How `closed_loop_poles` were obtained: "ln(z)/T of the discrete closed loop's
    /// eigenvalues z" or "eigenvalues of A − BK".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop_poles_are: Option<String>,
}

/// What a discrete or continuous LQR gain is, in words.
fn lqr_words(kind: twinlab_control::LqrKind) -> (String, String) {
    match kind {
        twinlab_control::LqrKind::Discrete { dt } => (
            format!("discrete LQR on the zero-order-hold model at the control period T = {dt} s"),
            "ln(z)/T of the discrete closed loop's eigenvalues z".into(),
        ),
        twinlab_control::LqrKind::Continuous => {
            ("continuous LQR".into(), "eigenvalues of A − BK".into())
        }
    }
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
        let words = design.map(|d| lqr_words(d.kind));
        Self {
            source: source.name(),
            states: states.iter().map(|s| s.to_string()).collect(),
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: design.map(|d| rows(&d.k)),
            k_is: words.as_ref().map(|w| w.0.clone()),
            k_kind: design.map(|d| d.kind),
            closed_loop_poles: design
                .map(|d| d.continuous_poles().iter().map(|c| [c.re, c.im]).collect()),
            closed_loop_poles_are: words.map(|w| w.1),
        }
    }

    /// One line saying what `K` and the poles are, for text output.
    pub fn gain_label(&self) -> Option<String> {
        let k = self.k_is.as_ref()?;
        Some(match &self.closed_loop_poles_are {
            Some(p) => format!("K: {k}; closed-loop poles: {p}"),
            None => format!("K: {k}"),
        })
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

impl Figure {
    /// Lines `y(x)`: `series` of `(label, y)` over `x`, on linear axes, without thresholds.
    pub fn lines(
        name: &str,
        title: &str,
        (x_label, x): (&str, Vec<f64>),
        y_label: &str,
        series: Vec<(String, Vec<f64>)>,
    ) -> Self {
        Figure::Lines {
            name: name.into(),
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x,
            series,
            log_y: false,
            thresholds: Vec::new(),
        }
    }

    /// The same figure on a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        let Figure::Lines { log_y, .. } = &mut self;
        *log_y = true;
        self
    }

    /// The same figure with a horizontal reference line at `y`.
    pub fn threshold(mut self, label: &str, y: f64) -> Self {
        let Figure::Lines { thresholds, .. } = &mut self;
        thresholds.push((label.into(), y));
        self
    }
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

/// Matrix rows for JSON.
pub fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}
