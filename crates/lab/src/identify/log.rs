//! A log of the robot's own signals, as a replay needs it: times, the inputs applied (held
//! from each sample to the next) and the measured states; and why a log cannot be used.
//!
//! The formats that read one are in [`super::formats`] (CSV, Parquet). Rows must have
//! increasing times and finite values; every error names the file and the column or row
//! (1-based: in a CSV the header is row 1, in Parquet the first record is).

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
    /// A topic or field a fit needs is missing from a flight controller's log.
    #[error("{path}: no topic `{topic}`{field} ({why})")]
    MissingTopic {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The field, as ` field `x``, or empty.
        field: String,
        /// What it is for.
        why: String,
    },
    /// The log is readable but holds nothing the fit can use (no airborne samples).
    #[error("{path}: {message}")]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is missing from it.
        message: String,
    },
    /// Two columns have the name of one signal.
    #[error("{path}: columns {} are all `{column}`; a log has one column per signal", positions.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(" and "))]
    DuplicateColumn {
        /// The file.
        path: PathBuf,
        /// The name.
        column: String,
        /// The columns' positions, 1-based.
        positions: Vec<usize>,
    },
    /// The log does not fit in memory.
    #[error("{path}: the log's {rows} rows (and more) do not fit in memory: {bytes} bytes more could not be allocated")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The rows read so far.
        rows: usize,
        /// The allocation that failed.
        bytes: usize,
    },
    /// twinlab's own log of a long run, whose tables keep one control tick in `stride`.
    #[error(
        "{path}: samples every {found} s (row {row}), {stride} times the control period \
        {expected} s, as the tables of a run longer than {kept} control ticks are thinned (one \
        tick in {stride} kept; its summary says `thinned`); write the log whole with \
        `twinlab run … --whole` (or `twinlab.run(…, whole=True)`)"
    )]
    Thinned {
        /// The file.
        path: PathBuf,
        /// A row whose step differs.
        row: usize,
        /// Its step (s).
        found: f64,
        /// The control period (s).
        expected: f64,
        /// Ticks per kept sample.
        stride: usize,
        /// The run's bound on kept ticks.
        kept: usize,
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

impl LogError {
    /// The error of a file at `path` that cannot be read, for each `message`.
    pub fn reading(path: &Path) -> impl Fn(String) -> LogError + '_ {
        move |message| LogError::Read {
            path: path.to_path_buf(),
            message,
        }
    }
}

impl Log {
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

    /// Checks that the log samples at the control period `period` (within 1e-6 of it). A
    /// log of twinlab's own whose steps are a power of two of the period is a long run's
    /// thinned table, and the error says so.
    pub fn check_period(&self, period: f64) -> Result<(), LogError> {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.max(1e-3);
        for k in 1..self.t.len() {
            let step = self.t[k] - self.t[k - 1];
            if close(step, period) {
                continue;
            }
            let stride = (step / period).round() as usize;
            if self.own_layout
                && stride >= 2
                && stride.is_power_of_two()
                && close(step, stride as f64 * period)
            {
                return Err(LogError::Thinned {
                    path: self.source.clone(),
                    row: k + 2,
                    found: step,
                    expected: period,
                    stride,
                    kept: crate::history::DEFAULT_KEPT_TICKS,
                });
            }
            return Err(LogError::Period {
                path: self.source.clone(),
                row: k + 2,
                found: step,
                expected: period,
            });
        }
        Ok(())
    }

    /// Room for as many rows again as the log holds (at least 1024 more), or the error
    /// naming the log's size: a log larger than memory is refused, never an abort. `row` is
    /// the row being read.
    pub fn reserve_rows(&mut self, row: usize) -> Result<(), LogError> {
        let more = self.t.len().max(1024);
        let too_large = |bytes: usize| LogError::TooLarge {
            path: self.source.clone(),
            rows: row,
            bytes,
        };
        let vector = std::mem::size_of::<DVector<f64>>();
        self.t.try_reserve(more).map_err(|_| too_large(8 * more))?;
        self.x
            .try_reserve(more)
            .map_err(|_| too_large(vector * more))?;
        self.u
            .try_reserve(more)
            .map_err(|_| too_large(vector * more))?;
        Ok(())
    }

    /// Adds white Gaussian noise of standard deviation `sigma` (in each signal's unit) to
    /// every measured state, drawn from `seed`: a synthetic log's sensors. A `sigma` that is
    /// not a finite number ≥ 0 adds nothing.
    pub fn add_noise(&mut self, sigma: f64, seed: u64) {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let Ok(normal) = Normal::new(0.0, sigma) else {
            return;
        };
        let measured = self.measured.clone();
        for x in &mut self.x {
            for (v, m) in x.iter_mut().zip(&measured) {
                if *m {
                    *v += normal.sample(&mut rng);
                }
            }
        }
    }

    /// The states both measured and marked in `kept`.
    pub fn measured_of(&self, kept: &[bool]) -> Vec<bool> {
        self.measured
            .iter()
            .zip(kept)
            .map(|(m, k)| *m && *k)
            .collect()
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
    use super::super::formats::{Csv, LogContents, LogFormat, Signals};
    use super::*;
    use crate::signal::{signals, Signal};
    use std::path::Path;

    const STATES: [Signal; 1] = signals(["x"], ["m"]);
    const VOLTS: [Signal; 1] = signals(["volts"], ["V"]);

    fn csv(path: &Path) -> Log {
        let signals = Signals {
            robot: "r",
            states: &STATES,
            inputs: &VOLTS,
        };
        match Csv.read(path, &signals).unwrap() {
            LogContents::Signals(log) => log,
            LogContents::Topics(_) => unreachable!("a CSV holds signals"),
        }
    }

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
            csv(p)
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
        let log = csv(&own);
        assert_eq!(log.clone().aligned(&plain).u, log.u);
    }
}
