//! Logs to fit to: a robot's inputs and measured states over time.
//!
//! Logs are CSV or Parquet files (told apart by the Parquet magic bytes), in two layouts,
//! told apart by their header:
//! - twinlab's own `run` CSV: `t`, then `physics.<state>` and `physics.<input>` columns (and
//!   any others, which are ignored);
//! - a user's own log: `t [s]`, then the robot's state and input names, each with its unit
//!   in brackets (`cart_position [m]`, `force [N]`; in Parquet, the field's `unit` metadata
//!   may carry it instead); a unit that is not the robot's is an error naming the column.
//!   States that were not measured may be left out; inputs may not.
//!
//! Rows must have increasing times and finite values; every error names the file and the
//! column or row (1-based: in a CSV the header is row 1, in Parquet the first record is).

use crate::signal::Signal;
use nalgebra::DVector;
use std::path::{Path, PathBuf};

/// A log: times, the inputs applied (held from each sample to the next) and the measured
/// states (NaN where a state was not measured).
#[derive(Clone, Debug)]
pub struct Log {
    /// Where it was read from.
    pub source: PathBuf,
    /// Sample times (s), increasing.
    pub t: Vec<f64>,
    /// Measured states, one vector per sample, in the robot's state order.
    pub x: Vec<DVector<f64>>,
    /// Inputs, one vector per sample, in the robot's input order.
    pub u: Vec<DVector<f64>>,
    /// Which states the log measures.
    pub measured: Vec<bool>,
    /// Whether the log is twinlab's own `run` table (`physics.<signal>` columns) rather
    /// than a user's.
    pub own_layout: bool,
}

/// The inputs a replay is driven by where they are not the robot's [`crate::Robot::INPUTS`]
/// (the ballbot's motor voltages, say, which its speed loops compute inside the plant).
#[derive(Clone, Copy, Debug)]
pub struct ReplayInputs {
    /// The signals, read as the log's input columns.
    pub signals: &'static [crate::signal::Signal],
    /// Whether twinlab's own run logs hold them as the physics plant's telemetry, which is
    /// read after each step: the row after a tick holds what was applied from it on. A
    /// user's log holds each input on the row it is applied from, as the robot's own
    /// inputs are.
    pub telemetry: bool,
}

/// Why a log cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file cannot be read.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The plant replays only from rest, and the log does not start at rest.
    #[error("{path}: the first sample (t = {time} s) has input `{column}` = {value}; {why}")]
    NotAtRest {
        /// The file.
        path: PathBuf,
        /// The first sample's time (s).
        time: f64,
        /// The input that should be 0.
        column: String,
        /// What it is.
        value: f64,
        /// Why the log must start at rest.
        why: String,
    },
    /// A column the robot needs is missing.
    #[error("{path}: no column `{column}` ({why}); the header has {header}")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
        /// What it is for.
        why: String,
        /// The header as read.
        header: String,
    },
    /// A column's unit is not the robot's.
    #[error("{path}: column `{column}` is in [{found}]; {robot} measures it in [{expected}]")]
    Unit {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
        /// The unit found.
        found: String,
        /// The robot's unit.
        expected: String,
        /// The robot.
        robot: String,
    },
    /// A value is not a finite number.
    #[error("{path}: row {row}, column `{column}`: `{value}` is not a finite number")]
    Value {
        /// The file.
        path: PathBuf,
        /// 1-based row (in a CSV the header is row 1; in Parquet the first record is).
        row: usize,
        /// The column.
        column: String,
        /// The text found.
        value: String,
    },
    /// Time does not increase.
    #[error("{path}: row {row}: time {time} s does not increase (the row before has {before} s)")]
    Time {
        /// The file.
        path: PathBuf,
        /// 1-based row.
        row: usize,
        /// Its time.
        time: f64,
        /// The previous row's time.
        before: f64,
    },
    /// Too few samples.
    #[error("{path}: {rows} samples; {why}")]
    TooShort {
        /// The file.
        path: PathBuf,
        /// Samples in the log.
        rows: usize,
        /// What more was needed.
        why: String,
    },
    /// The samples are not at the control period.
    #[error("{path}: samples every {found} s (row {row}), the scenario's control period is {expected} s; set `control_period` to the log's")]
    Period {
        /// The file.
        path: PathBuf,
        /// A row whose step differs.
        row: usize,
        /// Its step (s).
        found: f64,
        /// The control period (s).
        expected: f64,
    },
}

/// A header cell as `(name, unit)`: `force [N]` → (`force`, `N`).
fn split_unit(cell: &str) -> (String, Option<String>) {
    let cell = cell.trim();
    match (cell.find('['), cell.ends_with(']')) {
        (Some(i), true) => (
            cell[..i].trim().to_string(),
            Some(cell[i + 1..cell.len() - 1].trim().to_string()),
        ),
        _ => (cell.to_string(), None),
    }
}

/// Where the robot's signals lie in a table's columns.
struct Layout {
    own: bool,
    time: usize,
    states: Vec<Option<usize>>,
    inputs: Vec<usize>,
}

impl Layout {
    /// The layout of a table whose columns are `header` (name, unit), or the error naming
    /// the missing column or the wrong unit.
    fn of(
        path: &Path,
        robot: &str,
        states: &[Signal],
        inputs: &[Signal],
        header: &[(String, Option<String>)],
    ) -> Result<Self, LogError> {
        let header_text = header
            .iter()
            .map(|(n, _)| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ");
        let own = header.iter().any(|(n, _)| n.starts_with("physics."));
        let find = |name: &str| -> Option<usize> {
            let want = if own {
                format!("physics.{name}")
            } else {
                name.to_string()
            };
            header.iter().position(|(n, _)| *n == want)
        };
        let missing = |column: &str, why: &str| LogError::MissingColumn {
            path: path.to_path_buf(),
            column: column.to_string(),
            why: why.to_string(),
            header: header_text.clone(),
        };
        let check_unit = |i: usize, expected: &str| -> Result<(), LogError> {
            match &header[i].1 {
                Some(u) if u != expected => Err(LogError::Unit {
                    path: path.to_path_buf(),
                    column: header[i].0.clone(),
                    found: u.clone(),
                    expected: expected.into(),
                    robot: robot.into(),
                }),
                _ => Ok(()),
            }
        };
        let time = header
            .iter()
            .position(|(n, _)| n == "t")
            .ok_or_else(|| missing("t", "the sample time, s"))?;
        check_unit(time, "s")?;
        let mut state_cols = Vec::new();
        for s in states {
            let i = find(s.name);
            if let Some(i) = i {
                check_unit(i, s.unit)?;
            }
            state_cols.push(i);
        }
        if state_cols.iter().all(Option::is_none) {
            return Err(missing(
                &states
                    .first()
                    .map(|s| s.name.to_string())
                    .unwrap_or_default(),
                "no state of the robot is measured",
            ));
        }
        let mut input_cols = Vec::new();
        for s in inputs {
            let i =
                find(s.name).ok_or_else(|| missing(s.name, &format!("the input, {}", s.unit)))?;
            check_unit(i, s.unit)?;
            input_cols.push(i);
        }
        Ok(Self {
            own,
            time,
            states: state_cols,
            inputs: input_cols,
        })
    }

    /// An empty log of this layout, read from `path`.
    fn empty_log(&self, path: &Path) -> Log {
        Log {
            source: path.to_path_buf(),
            t: Vec::new(),
            x: Vec::new(),
            u: Vec::new(),
            measured: self.states.iter().map(Option::is_some).collect(),
            own_layout: self.own,
        }
    }

    /// Appends row `row` (as errors number it), whose column `i` is `value(i)`, to `log`,
    /// checking that its time increases.
    fn push_row(
        &self,
        log: &mut Log,
        row: usize,
        value: impl Fn(usize) -> Result<f64, LogError>,
    ) -> Result<(), LogError> {
        let t = value(self.time)?;
        if let Some(&before) = log.t.last() {
            if t <= before {
                return Err(LogError::Time {
                    path: log.source.clone(),
                    row,
                    time: t,
                    before,
                });
            }
        }
        let x = self
            .states
            .iter()
            .map(|c| c.map_or(Ok(f64::NAN), &value))
            .collect::<Result<Vec<_>, _>>()?;
        let u = self
            .inputs
            .iter()
            .map(|&c| value(c))
            .collect::<Result<Vec<_>, _>>()?;
        log.t.push(t);
        log.x.push(DVector::from_vec(x));
        log.u.push(DVector::from_vec(u));
        Ok(())
    }
}

/// Whether the file at `path` starts as a Parquet file does (`PAR1`).
fn is_parquet(path: &Path) -> bool {
    use std::io::Read;
    let mut magic = [0u8; 4];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok_and(|()| &magic == b"PAR1")
}

impl Log {
    /// Reads a log of `robot`, CSV or Parquet (told apart by the file's first bytes), in
    /// either layout of the module docs.
    pub fn read(
        path: &Path,
        robot: &str,
        states: &[Signal],
        inputs: &[Signal],
    ) -> Result<Self, LogError> {
        if is_parquet(path) {
            Self::read_parquet(path, robot, states, inputs)
        } else {
            Self::read_csv(path, robot, states, inputs)
        }
    }

    /// Reads a CSV log of `robot` (module docs).
    pub fn read_csv(
        path: &Path,
        robot: &str,
        states: &[Signal],
        inputs: &[Signal],
    ) -> Result<Self, LogError> {
        let read = |message: String| LogError::Read {
            path: path.to_path_buf(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| read(e.to_string()))?;
        let header: Vec<(String, Option<String>)> = reader
            .headers()
            .map_err(|e| read(e.to_string()))?
            .iter()
            .map(split_unit)
            .collect();
        let layout = Layout::of(path, robot, states, inputs, &header)?;
        let mut log = layout.empty_log(path);
        for (k, record) in reader.records().enumerate() {
            let row = k + 2;
            let record = record.map_err(|e| read(format!("row {row}: {e}")))?;
            let value = |i: usize| -> Result<f64, LogError> {
                let text = record.get(i).unwrap_or("");
                text.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| LogError::Value {
                        path: path.to_path_buf(),
                        row,
                        column: header[i].0.clone(),
                        value: twinlab_sim::abbreviated(text),
                    })
            };
            layout.push_row(&mut log, row, value)?;
        }
        Ok(log)
    }

    /// Reads a Parquet log of `robot`: twinlab's own `run --parquet` table, or a user's with
    /// the robot's signal names as columns and each unit in the field's `unit` metadata (or
    /// in brackets in the name, as in a CSV). Numeric columns of any width are read as
    /// `f64`; a null or non-finite cell is an error naming its row (the first record is
    /// row 1) and column.
    pub fn read_parquet(
        path: &Path,
        robot: &str,
        states: &[Signal],
        inputs: &[Signal],
    ) -> Result<Self, LogError> {
        use arrow::array::{Array, Float64Array};
        use arrow::datatypes::DataType;
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let read = |message: String| LogError::Read {
            path: path.to_path_buf(),
            message,
        };
        let file = std::fs::File::open(path).map_err(|e| read(e.to_string()))?;
        let builder =
            ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| read(e.to_string()))?;
        let header: Vec<(String, Option<String>)> = builder
            .schema()
            .fields()
            .iter()
            .map(|f| {
                let (name, unit) = split_unit(f.name());
                (name, f.metadata().get("unit").cloned().or(unit))
            })
            .collect();
        let layout = Layout::of(path, robot, states, inputs, &header)?;
        let mut log = layout.empty_log(path);
        let reader = builder.build().map_err(|e| read(e.to_string()))?;
        let mut row = 0;
        for batch in reader {
            let batch = batch.map_err(|e| read(format!("after row {row}: {e}")))?;
            let columns: Vec<Option<Float64Array>> = (0..batch.num_columns())
                .map(|i| {
                    let c = batch.column(i);
                    if !c.data_type().is_numeric() {
                        return Ok(None);
                    }
                    let cast = arrow::compute::cast(c, &DataType::Float64)
                        .map_err(|e| read(format!("column `{}`: {e}", header[i].0)))?;
                    Ok(cast.as_any().downcast_ref::<Float64Array>().cloned())
                })
                .collect::<Result<_, LogError>>()?;
            for k in 0..batch.num_rows() {
                row += 1;
                let value = |i: usize| -> Result<f64, LogError> {
                    let bad = |value: String| LogError::Value {
                        path: path.to_path_buf(),
                        row,
                        column: header[i].0.clone(),
                        value,
                    };
                    match &columns[i] {
                        None => Err(bad(format!("a {} cell", batch.column(i).data_type()))),
                        Some(c) if c.is_null(k) => Err(bad("null".into())),
                        Some(c) => Some(c.value(k))
                            .filter(|v| v.is_finite())
                            .ok_or_else(|| bad(c.value(k).to_string())),
                    }
                };
                layout.push_row(&mut log, row, value)?;
            }
        }
        Ok(log)
    }

    /// The log with its inputs read as `inputs` says: in twinlab's own layout, telemetry
    /// inputs move up a row (each row then holds what was applied from its time on, and
    /// the last row, whose input no replay reads, keeps its own); otherwise unchanged.
    pub fn aligned(mut self, inputs: &ReplayInputs) -> Self {
        if inputs.telemetry && self.own_layout && self.u.len() > 1 {
            self.u.rotate_left(1);
            let n = self.u.len();
            self.u[n - 1] = self.u[n - 2].clone();
        }
        self
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the log has no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Checks that the log samples at the control period `period` (within 1e-6 of it).
    pub fn check_period(&self, period: f64) -> Result<(), LogError> {
        for k in 1..self.t.len() {
            let step = self.t[k] - self.t[k - 1];
            if (step - period).abs() > 1e-6 * period.max(1e-3) {
                return Err(LogError::Period {
                    path: self.source.clone(),
                    row: k + 2,
                    found: step,
                    expected: period,
                });
            }
        }
        Ok(())
    }

    /// The log with white Gaussian noise of standard deviation `sigma` (in each signal's
    /// unit) added to every measured state, drawn from `seed`: a synthetic log's sensors.
    pub fn with_noise(&self, sigma: f64, seed: u64) -> Self {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let normal = Normal::new(0.0, sigma.max(0.0)).expect("a finite, non-negative sigma");
        let mut out = self.clone();
        for x in &mut out.x {
            for (v, m) in x.iter_mut().zip(&self.measured) {
                if *m {
                    *v += normal.sample(&mut rng);
                }
            }
        }
        out
    }

    /// The log with only the states `kept` marks counted as measured.
    pub fn keeping(&self, kept: &[bool]) -> Self {
        let mut out = self.clone();
        for (m, k) in out.measured.iter_mut().zip(kept) {
            *m &= *k;
        }
        out
    }

    /// The samples `range` of the log.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Self {
        Self {
            source: self.source.clone(),
            t: self.t[range.clone()].to_vec(),
            x: self.x[range.clone()].to_vec(),
            u: self.u[range].to_vec(),
            measured: self.measured.clone(),
            own_layout: self.own_layout,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::signals;

    const STATES: [Signal; 1] = signals(["x"], ["m"]);
    const VOLTS: [Signal; 1] = signals(["volts"], ["V"]);

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    /// Telemetry inputs of twinlab's own table move up a row, a user's stay: the two logs
    /// below say the same thing (voltage 1 V from t = 0, 2 V from t = 0.1), the first as the
    /// runner records telemetry (after the step it was applied over), the second as a user
    /// writes an input (on the row it is applied from).
    #[test]
    fn telemetry_inputs_of_an_own_log_move_up_a_row() {
        let dir = tempfile::tempdir().unwrap();
        let inputs = ReplayInputs {
            signals: &VOLTS,
            telemetry: true,
        };
        let own = write(
            dir.path(),
            "own.csv",
            "t,physics.x,physics.volts\n0,0,0\n0.1,1,1\n0.2,2,2\n",
        );
        let user = write(
            dir.path(),
            "user.csv",
            "t [s],x [m],volts [V]\n0,0,1\n0.1,1,2\n0.2,2,2\n",
        );
        let read = |p: &Path| {
            Log::read(p, "r", &STATES, &VOLTS)
                .unwrap()
                .aligned(&inputs)
                .u
                .iter()
                .map(|u| u[0])
                .collect::<Vec<_>>()
        };
        assert_eq!(read(&own), vec![1.0, 2.0, 2.0]);
        assert_eq!(read(&user), vec![1.0, 2.0, 2.0]);
        // Inputs that are not telemetry are read as they are.
        let plain = ReplayInputs {
            telemetry: false,
            ..inputs
        };
        let log = Log::read(&own, "r", &STATES, &VOLTS).unwrap();
        assert_eq!(log.clone().aligned(&plain).u, log.u);
    }
}
