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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::Signal;
    use arrow::array::{ArrayRef, Float32Array, Float64Array};
    use arrow::datatypes::{DataType, Field, Schema};
    use std::sync::Arc;

    const STATES: [Signal; 1] = [Signal::new("position", "m")];
    const INPUTS: [Signal; 1] = [Signal::new("force", "N")];

    /// A user's table: units in the fields' metadata or in brackets, a column of f32 read
    /// as f64, and a null cell refused naming its row and column.
    #[test]
    fn a_users_table_reads_units_from_metadata_and_refuses_a_null() {
        let dir = tempfile::tempdir().unwrap();
        let unit = |u: &str| std::collections::HashMap::from([("unit".to_string(), u.to_string())]);
        let schema = Arc::new(Schema::new(vec![
            Field::new("t", DataType::Float64, true).with_metadata(unit("s")),
            Field::new("position [m]", DataType::Float32, true),
            Field::new("force", DataType::Float64, true).with_metadata(unit("N")),
        ]));
        let write = |name: &str, force: Vec<Option<f64>>| {
            let columns: Vec<ArrayRef> = vec![
                Arc::new(Float64Array::from(vec![0.0, 0.01])),
                Arc::new(Float32Array::from(vec![0.5, 0.75])),
                Arc::new(Float64Array::from(force)),
            ];
            let batch = arrow::record_batch::RecordBatch::try_new(schema.clone(), columns).unwrap();
            let path = dir.path().join(name);
            let file = std::fs::File::create(&path).unwrap();
            let mut w = parquet::arrow::ArrowWriter::try_new(file, schema.clone(), None).unwrap();
            w.write(&batch).unwrap();
            w.close().unwrap();
            path
        };
        let signals = Signals {
            robot: "mass",
            states: &STATES,
            inputs: &INPUTS,
        };
        let good = write("good.parquet", vec![Some(1.0), Some(2.0)]);
        let Ok(LogContents::Signals(log)) = Parquet.read(&good, &signals) else {
            panic!("not read");
        };
        assert_eq!((log.t[1], log.x[1][0], log.u[1][0]), (0.01, 0.75, 2.0));
        let null = write("null.parquet", vec![Some(1.0), None]);
        let err = Parquet.read(&null, &signals).err().unwrap();
        assert!(
            matches!(&err, LogError::Value { row: 2, column, value, .. } if column == "force" && value == "null"),
            "{err:?}"
        );
    }
}
