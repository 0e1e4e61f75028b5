//! Writing files: CSV tables, figures, JSON; and formatting matrices for the terminal.

use anyhow::{anyhow, Context, Result};
use std::path::{Path, PathBuf};
use twinlab_lab::sweep::{Design, Manifest};
use twinlab_lab::{Column, Figure};

/// Checks, before a long computation, that `path` can be written, so that a bad output
/// fails at once and names the file: its directory exists and the file can be opened for
/// writing; a device (`/dev/full`) also takes a byte. A file the check created is removed
/// again; an existing file is left as it is; a FIFO is not opened (that would wait for a
/// reader).
pub fn check_writable(path: &Path, what: &str) -> Result<()> {
    use std::io::Write;
    let meta = std::fs::metadata(path).ok();
    if let Some(m) = &meta {
        use std::os::unix::fs::FileTypeExt;
        if m.file_type().is_fifo() {
            return Ok(());
        }
        if m.is_dir() {
            return Err(anyhow!("{what} {}: is a directory", path.display()));
        }
    }
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .with_context(|| format!("{what} {}: cannot be written", path.display()))?;
    let is_device = meta.as_ref().is_some_and(|m| !m.is_file());
    if is_device {
        f.write_all(b"\n")
            .and_then(|_| f.flush())
            .with_context(|| format!("{what} {}: cannot be written", path.display()))?;
    }
    if meta.is_none() {
        drop(f);
        std::fs::remove_file(path).ok();
    }
    Ok(())
}

/// Writes columns as a CSV table (columns may differ in length; short ones leave blanks).
pub fn write_csv(path: &Path, columns: &[Column]) -> Result<()> {
    let writing = || format!("writing {}", path.display());
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    w.write_record(columns.iter().map(|c| c.name.as_str()))
        .with_context(writing)?;
    let n = columns.iter().map(|c| c.values.len()).max().unwrap_or(0);
    for i in 0..n {
        w.write_record(
            columns
                .iter()
                .map(|c| c.values.get(i).map(|v| format!("{v}")).unwrap_or_default()),
        )
        .with_context(writing)?;
    }
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Draws a figure to `<dir>/<name>.svg` and returns the file name.
pub fn write_figure(dir: &Path, figure: &Figure) -> Result<String> {
    match figure {
        Figure::Lines {
            name,
            title,
            x_label,
            y_label,
            x,
            series,
            log_y,
            thresholds,
        } => {
            let file = format!("{name}.svg");
            let svg =
                crate::svg::line_chart(title, x_label, y_label, x, series, *log_y, thresholds);
            std::fs::write(dir.join(&file), svg)
                .with_context(|| format!("writing {}", dir.join(&file).display()))?;
            Ok(file)
        }
    }
}

/// A matrix (rows) as aligned text.
pub fn matrix(rows: &[Vec<f64>]) -> String {
    rows.iter()
        .map(|r| {
            format!(
                "  [{}]",
                r.iter()
                    .map(|v| format!("{v:>12.5}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Largest absolute entry-wise difference of two equally shaped matrices.
pub fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

/// Prints to stdout, ending quietly if the pipe is closed.
pub fn say(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{text}");
}

/// Writes columns as a Parquet file: one `Float64` column each (short columns padded with
/// nulls), a column's unit in its field metadata (`unit`), and `metadata` (the scenario,
/// the provenance) in the schema's.
pub fn write_parquet(
    path: &Path,
    columns: &[Column],
    unit_of: &dyn Fn(&str) -> Option<String>,
    metadata: &[(&str, String)],
) -> Result<()> {
    use arrow::array::{ArrayRef, Float64Array};
    use arrow::datatypes::{DataType, Field, Schema};
    use std::collections::HashMap;
    use std::sync::Arc;
    let n = columns.iter().map(|c| c.values.len()).max().unwrap_or(0);
    let fields: Vec<Field> = columns
        .iter()
        .map(|c| {
            let f = Field::new(&c.name, DataType::Float64, true);
            match unit_of(&c.name) {
                Some(u) => f.with_metadata(HashMap::from([("unit".to_string(), u)])),
                None => f,
            }
        })
        .collect();
    let schema = Arc::new(Schema::new_with_metadata(
        fields,
        metadata
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    ));
    let arrays: Vec<ArrayRef> = columns
        .iter()
        .map(|c| {
            Arc::new(Float64Array::from_iter(
                (0..n).map(|i| c.values.get(i).copied()),
            )) as ArrayRef
        })
        .collect();
    let batch = arrow::record_batch::RecordBatch::try_new(schema.clone(), arrays)
        .with_context(|| format!("building the table for {}", path.display()))?;
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut w = parquet::arrow::ArrowWriter::try_new(file, schema, Some(props))
        .with_context(|| format!("writing {}", path.display()))?;
    w.write(&batch)
        .and_then(|_| w.close().map(|_| ()))
        .with_context(|| format!("writing {}", path.display()))
}

/// The machine's name, for manifests.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Now, as RFC 3339 in UTC.
pub fn now() -> String {
    jiff::Timestamp::now().to_string()
}

/// Writes `text` to `path` through a temporary file and a rename, so that a reader (or a
/// kill) never sees half a file.
pub fn write_atomically(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("json.partial");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

/// The table as Parquet beside its CSV (`.parquet`), the manifest in the schema metadata
/// (`twinlab.manifest`) and the base scenario as TOML (`twinlab.scenario`); returns the file.
pub fn write_table_parquet(csv: &Path, cols: &[Column], manifest: &Manifest) -> Result<String> {
    let path = csv.with_extension("parquet");
    write_parquet(
        &path,
        cols,
        &|_| None,
        &[
            ("twinlab.manifest", serde_json::to_string(manifest)?),
            (
                "twinlab.scenario",
                toml::to_string(&manifest.base_scenario)?,
            ),
            ("twinlab.robot", manifest.robot.clone()),
        ],
    )?;
    Ok(path.display().to_string())
}

/// Draws a whole sweep's metrics: a line per metric over one grid axis, a heat map over
/// two; other sweeps (sampled, three axes or more) are left to the table. Returns the
/// files written.
pub fn draw(name: &str, manifest: &Manifest, cols: &[Column], out: &Path) -> Result<Vec<String>> {
    let Design::Grid { default_count } = manifest.design else {
        return Ok(Vec::new());
    };
    let grids: Vec<Vec<f64>> = manifest
        .axes
        .iter()
        .map(|a| a.grid_values(default_count))
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow!(e))?;
    let n = manifest.axes.len();
    let mut files: Vec<PathBuf> = Vec::new();
    for (k, m) in manifest.metrics.iter().enumerate() {
        let Some(col) = cols.get(1 + n + k) else {
            continue;
        };
        // Place each row by its point index, so a partial table leaves gaps (NaN).
        let mut z = vec![f64::NAN; manifest.total_points];
        for (p, v) in cols[0].values.iter().zip(&col.values) {
            if let Some(slot) = z.get_mut(*p as usize) {
                *slot = *v;
            }
        }
        let svg = match (manifest.axes.as_slice(), grids.as_slice()) {
            ([x], [xv]) => crate::svg::line_chart(
                &format!("{name}: {m}"),
                &x.key,
                m,
                xv,
                &[(m.clone(), z)],
                false,
                &[],
            ),
            ([x, y], [xv, yv]) => {
                let grid: Vec<Vec<f64>> = z.chunks(xv.len()).map(|c| c.to_vec()).collect();
                crate::svg::heat_map(&format!("{name}: {m}"), &x.key, &y.key, xv, yv, &grid)
            }
            _ => return Ok(Vec::new()),
        };
        let file = out.join(format!("{name}_{m}.svg"));
        std::fs::write(&file, svg).with_context(|| format!("writing {}", file.display()))?;
        files.push(file);
    }
    Ok(files.iter().map(|f| f.display().to_string()).collect())
}
