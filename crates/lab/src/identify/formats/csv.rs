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
    fn replays(&self) -> bool {
        true
    }
    fn read(&self, path: &Path, signals: &Signals<'_>) -> Result<LogContents, LogError> {
        let read = |message: String| LogError::Read {
            path: path.to_path_buf(),
            message,
        };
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
