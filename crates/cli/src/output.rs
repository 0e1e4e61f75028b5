//! Writing files: CSV tables, figures, JSON; and formatting matrices for the terminal.

use anyhow::{Context, Result};
use std::path::Path;
use twinlab_robots::lab::{Column, Figure};

/// Writes columns as a CSV table (columns may differ in length; short ones leave blanks).
pub fn write_csv(path: &Path, columns: &[Column]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    w.write_record(columns.iter().map(|c| c.name.as_str()))?;
    let n = columns.iter().map(|c| c.values.len()).max().unwrap_or(0);
    for i in 0..n {
        w.write_record(
            columns
                .iter()
                .map(|c| c.values.get(i).map(|v| format!("{v}")).unwrap_or_default()),
        )?;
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
