//! Two-factor studies (a robustness grid of each robot's report): run every pair of two
//! factors, rows outer, and print the grid as a Markdown table.

use crate::outputs::markdown_columns;

/// A two-factor study's layout: the rows' factor values, the columns', and the table's corner
/// cell that names both (`"rows' factor \\ columns' factor"`). One constant serves the study
/// ([`Grid::run`]) and its table ([`Grid::table`]), so the two cannot disagree.
#[derive(Clone, Copy, Debug)]
pub struct Grid {
    /// The corner cell of the table.
    pub corner: &'static str,
    /// The rows' factor values, in order.
    pub rows: &'static [f64],
    /// The columns' factor values, in order.
    pub columns: &'static [f64],
}

impl Grid {
    /// A grid of `rows` × `columns` under `corner`.
    pub const fn new(corner: &'static str, rows: &'static [f64], columns: &'static [f64]) -> Self {
        Self {
            corner,
            rows,
            columns,
        }
    }

    /// [`grid`] over the rows and columns.
    pub fn run<P, E>(&self, run: impl FnMut(f64, f64) -> Result<P, E>) -> Result<Vec<P>, E> {
        grid(self.rows, self.columns, run)
    }

    /// [`grid_table`] of `points` (from [`Grid::run`]) under the corner.
    pub fn table<P>(&self, points: &[P], cell: impl Fn(&P) -> String) -> String {
        grid_table(self.corner, self.rows, self.columns, points, cell)
    }
}

/// `run(row, column)` for every pair of `rows` × `columns`, rows outer, in that order.
pub fn grid<P, E>(
    rows: &[f64],
    columns: &[f64],
    mut run: impl FnMut(f64, f64) -> Result<P, E>,
) -> Result<Vec<P>, E> {
    let mut points = Vec::with_capacity(rows.len() * columns.len());
    for &row in rows {
        for &column in columns {
            points.push(run(row, column)?);
        }
    }
    Ok(points)
}

/// The Markdown table of a [`grid`] study's `points`: `corner` heads the rows' factor, the
/// columns' values head the other cells, and each point's cell is `cell(point)` (text
/// followed by ` |`, e.g. `" ✓ 3.1% |"`).
pub fn grid_table<P>(
    corner: &str,
    rows: &[f64],
    columns: &[f64],
    points: &[P],
    cell: impl Fn(&P) -> String,
) -> String {
    let mut md = format!("| {corner} |");
    md.push_str(&markdown_columns(columns));
    for (row, cells) in rows.iter().zip(points.chunks(columns.len().max(1))) {
        md.push_str(&format!("| {row} |"));
        for p in cells {
            md.push_str(&cell(p));
        }
        md.push('\n');
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_runs_rows_outer_and_its_table_puts_each_point_in_its_cell() {
        let rows = [1.0, 2.0];
        let columns = [10.0, 20.0, 30.0];
        let points: Vec<(f64, f64)> = grid(&rows, &columns, |r, c| Ok::<_, ()>((r, c))).unwrap();
        assert_eq!(points[1], (1.0, 20.0));
        assert_eq!(points[3], (2.0, 10.0));
        let md = grid_table("r \\ c", &rows, &columns, &points, |(r, c)| {
            format!(" {} |", r * c)
        });
        assert_eq!(
            md,
            "| r \\ c | 10 | 20 | 30 |\n|---|---|---|---|\n| 1 | 10 | 20 | 30 |\n| 2 | 20 | 40 | 60 |\n"
        );
    }

    #[test]
    fn the_first_failing_point_stops_the_study() {
        let mut ran = 0;
        let result = grid(&[1.0, 2.0], &[1.0, 2.0], |r, c| {
            ran += 1;
            if r * c > 1.0 {
                Err("too big")
            } else {
                Ok(())
            }
        });
        assert_eq!(result, Err("too big"));
        assert_eq!(ran, 2);
    }
}
