//! The two layouts of a table of the robot's own signals, shared by CSV and Parquet:
//! twinlab's own `run` table (`t`, `physics.<signal>` columns) and a user's (`t [s]`, then
//! the robot's signal names with their units).

use super::format::Signals;
use crate::identify::log::{Log, LogError};
use nalgebra::DVector;
use std::path::Path;

/// A header cell as `(name, unit)`: `force [N]` → (`force`, `N`).
pub fn split_unit(cell: &str) -> (String, Option<String>) {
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
pub struct Layout {
    own: bool,
    time: usize,
    states: Vec<Option<usize>>,
    inputs: Vec<usize>,
}

impl Layout {
    /// The layout of a table whose columns are `header` (name, unit), or the error naming
    /// the missing column or the wrong unit.
    pub fn of(
        path: &Path,
        signals: &Signals<'_>,
        header: &[(String, Option<String>)],
    ) -> Result<Self, LogError> {
        let header_text = match header.is_empty() || header.iter().all(|(n, _)| n.is_empty()) {
            true => "no columns (the file is empty)".to_string(),
            false => header
                .iter()
                .map(|(n, _)| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", "),
        };
        let own = header.iter().any(|(n, _)| n.starts_with("physics."));
        let find = |name: &str| -> Result<Option<usize>, LogError> {
            let want = if own {
                format!("physics.{name}")
            } else {
                name.to_string()
            };
            let at: Vec<usize> = (0..header.len()).filter(|i| header[*i].0 == want).collect();
            match at[..] {
                [] => Ok(None),
                [one] => Ok(Some(one)),
                _ => Err(LogError::DuplicateColumn {
                    path: path.to_path_buf(),
                    column: want,
                    positions: at.iter().map(|i| i + 1).collect(),
                }),
            }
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
                    robot: signals.robot.into(),
                }),
                _ => Ok(()),
            }
        };
        let time = header
            .iter()
            .position(|(n, _)| n == "t")
            .ok_or_else(|| missing("t", "the sample time, s"))?;
        let times: Vec<usize> = (0..header.len()).filter(|i| header[*i].0 == "t").collect();
        if times.len() > 1 {
            return Err(LogError::DuplicateColumn {
                path: path.to_path_buf(),
                column: "t".into(),
                positions: times.iter().map(|i| i + 1).collect(),
            });
        }
        check_unit(time, "s")?;
        let mut state_cols = Vec::new();
        for s in signals.states {
            let i = find(s.name)?;
            if let Some(i) = i {
                check_unit(i, s.unit)?;
            }
            state_cols.push(i);
        }
        if state_cols.iter().all(Option::is_none) {
            let first = signals.states.first().map(|s| s.name).unwrap_or_default();
            return Err(missing(first, "no state of the robot is measured"));
        }
        let mut input_cols = Vec::new();
        for s in signals.inputs {
            let i = find(s.name)?;
            let i = i.ok_or_else(|| missing(s.name, &format!("the input, {}", s.unit)))?;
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
    pub fn empty_log(&self, path: &Path) -> Log {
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
    pub fn push_row(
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
        if log.t.len() == log.t.capacity() {
            log.reserve_rows(row)?;
        }
        log.t.push(t);
        log.x.push(DVector::from_vec(x));
        log.u.push(DVector::from_vec(u));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::Signal;

    const STATES: [Signal; 2] = [Signal::new("position", "m"), Signal::new("velocity", "m/s")];
    const INPUTS: [Signal; 1] = [Signal::new("force", "N")];

    fn signals() -> Signals<'static> {
        Signals {
            robot: "mass",
            states: &STATES,
            inputs: &INPUTS,
        }
    }

    fn header(cells: &[&str]) -> Vec<(String, Option<String>)> {
        cells.iter().map(|c| split_unit(c)).collect()
    }

    #[test]
    fn a_header_cell_splits_into_name_and_unit() {
        assert_eq!(
            split_unit(" force [N] "),
            ("force".into(), Some("N".into()))
        );
        assert_eq!(split_unit("physics.force"), ("physics.force".into(), None));
        assert_eq!(split_unit("a [b"), ("a [b".into(), None));
    }

    /// A user's layout, in any column order, with an unmeasured state: the columns are
    /// found by name, the state left out is marked unmeasured, and rows land in order.
    #[test]
    fn a_users_table_is_read_by_name_with_a_state_left_out() {
        let path = Path::new("user.csv");
        let h = header(&["force [N]", "t [s]", "position [m]"]);
        let layout = Layout::of(path, &signals(), &h).unwrap();
        let mut log = layout.empty_log(path);
        assert_eq!(log.measured, [true, false]);
        assert!(!log.own_layout);
        let rows = [[1.5, 0.0, 0.25], [2.5, 0.01, 0.5]];
        for (k, r) in rows.iter().enumerate() {
            layout.push_row(&mut log, k + 2, |i| Ok(r[i])).unwrap();
        }
        assert_eq!(log.t, [0.0, 0.01]);
        assert_eq!(log.u[1][0], 2.5);
        assert_eq!(log.x[1][0], 0.5);
        assert!(log.x[1][1].is_nan());
        let back = layout.push_row(&mut log, 4, |i| Ok([0.0, 0.005, 0.0][i]));
        assert!(
            matches!(back, Err(LogError::Time { row: 4, .. })),
            "{back:?}"
        );
    }

    /// twinlab's own layout reads the `physics.` columns and ignores the rest; a wrong
    /// unit, a missing input and a signal twice are each refused, naming the column.
    #[test]
    fn twinlabs_own_layout_and_each_refusal() {
        let path = Path::new("run.csv");
        let own = header(&[
            "t",
            "model.position",
            "physics.position",
            "physics.velocity",
            "physics.force",
        ]);
        let layout = Layout::of(path, &signals(), &own).unwrap();
        assert!(layout.empty_log(path).own_layout);
        assert_eq!(layout.states, [Some(2), Some(3)]);
        let unit = Layout::of(
            path,
            &signals(),
            &header(&["t [s]", "position [cm]", "force [N]"]),
        );
        assert!(matches!(&unit, Err(LogError::Unit { found, .. }) if found == "cm"));
        let no_input = Layout::of(path, &signals(), &header(&["t [s]", "position [m]"]));
        assert!(
            matches!(&no_input, Err(LogError::MissingColumn { column, .. }) if column == "force")
        );
        let twice = Layout::of(
            path,
            &signals(),
            &header(&["t", "position", "force", "position"]),
        );
        assert!(
            matches!(&twice, Err(LogError::DuplicateColumn { positions, .. }) if positions == &[2, 4])
        );
    }
}
