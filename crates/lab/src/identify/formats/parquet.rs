//! Parquet logs of the robot's own signals, in either layout ([`super::table`]).

use super::format::{LogContents, LogFormat, Signals};
use super::table::{split_unit, Layout};
use crate::identify::log::LogError;
use std::path::Path;

/// A Parquet table of the robot's signals: twinlab's own `run --parquet` table, or a user's
/// with the robot's signal names as columns and each unit in the field's `unit` metadata
/// (or in brackets in the name, as in a CSV). Numeric columns of any width are read as
/// `f64`; a null or non-finite cell is an error naming its row (the first record is row 1)
/// and column.
pub struct Parquet;

impl LogFormat for Parquet {
    fn name(&self) -> &'static str {
        "Parquet"
    }
    /// A file that starts as a Parquet file does (`PAR1`), whatever its name.
    fn claims(&self, _path: &Path, head: &[u8]) -> bool {
        head.starts_with(b"PAR1")
    }
    fn read(&self, path: &Path, signals: &Signals<'_>) -> Result<LogContents, LogError> {
        use arrow::array::{Array, Float64Array};
        use arrow::datatypes::DataType;
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let read = LogError::reading(path);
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
        let layout = Layout::of(path, signals, &header)?;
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
        Ok(LogContents::Signals(log))
    }
}
