//! CSV logs of the robot's own signals, in either layout ([`super::table`]).

use super::format::{LogContents, LogFormat, Signals};
use super::table::{split_unit, Layout};
use crate::identify::log::LogError;
use std::path::Path;

/// A CSV table of the robot's signals: twinlab's `run --csv`, or a user's with units in the
/// header (rows 1-based, the header row 1).
pub struct Csv;

impl LogFormat for Csv {
    fn name(&self) -> &'static str {
        "CSV"
    }
    /// Any file another format does not claim.
    fn claims(&self, _path: &Path, _head: &[u8]) -> bool {
        true
    }
    fn read(&self, path: &Path, signals: &Signals<'_>) -> Result<LogContents, LogError> {
        let read = LogError::reading(path);
        let mut reader = ::csv::ReaderBuilder::new()
            .trim(::csv::Trim::All)
            .from_path(path)
            .map_err(|e| read(e.to_string()))?;
        let header: Vec<(String, Option<String>)> = reader
            .headers()
            .map_err(|e| read(e.to_string()))?
            .iter()
            .map(split_unit)
            .collect();
        let layout = Layout::of(path, signals, &header)?;
        let mut log = layout.empty_log(path);
        for (k, record) in reader.records().enumerate() {
            let row = k + 2;
            let record = record.map_err(|e| match e.kind() {
                ::csv::ErrorKind::UnequalLengths { len, .. } => read(format!(
                    "row {row} has {len} cells, the header has {}",
                    header.len()
                )),
                _ => read(format!("row {row}: {e}")),
            })?;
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
        Ok(LogContents::Signals(log))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::Signal;

    const STATES: [Signal; 1] = [Signal::new("position", "m")];
    const INPUTS: [Signal; 1] = [Signal::new("force", "N")];

    fn read(text: &str) -> Result<LogContents, LogError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.csv");
        std::fs::write(&path, text).unwrap();
        let signals = Signals {
            robot: "mass",
            states: &STATES,
            inputs: &INPUTS,
        };
        Csv.read(&path, &signals)
    }

    /// A file's rows are numbered as an editor shows them (the header is row 1), in a
    /// ragged row's error and a bad value's alike.
    #[test]
    fn rows_are_read_and_errors_number_them_as_lines() {
        let Ok(LogContents::Signals(log)) =
            read("t [s],position [m],force [N]\n0,1,2\n0.01, 1.5 ,3\n")
        else {
            panic!("not read");
        };
        assert_eq!((log.t.len(), log.x[1][0], log.u[1][0]), (2, 1.5, 3.0));
        let ragged = read("t,position,force\n0,1,2\n0.01,1\n")
            .err()
            .unwrap()
            .to_string();
        assert!(
            ragged.contains("row 3 has 2 cells, the header has 3"),
            "{ragged}"
        );
        let bad = read("t,position,force\n0,1,2\n0.01,x,3\n").err().unwrap();
        assert!(
            matches!(&bad, LogError::Value { row: 3, column, .. } if column == "position"),
            "{bad:?}"
        );
    }
}
