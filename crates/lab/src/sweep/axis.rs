//! One axis of a sweep as the command line gives it: `key=a..b:n` (n evenly spaced values
//! from a to b), `key=a..b` (a range whose count comes from elsewhere: `--steps` on a grid,
//! the sample count in a sampled design) or `key=[v1, v2, …]` (exactly these values).

use serde::{Deserialize, Serialize};

/// What an axis spans.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisValues {
    /// From `start` to `end`; `count` evenly spaced values on a grid (`None`: not given).
    Range {
        /// First value.
        start: f64,
        /// Last value.
        end: f64,
        /// How many values a grid takes (ends included).
        count: Option<usize>,
    },
    /// Exactly these values, in this order.
    List(Vec<f64>),
}

/// One swept scenario key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// The scenario key (dotted for nested keys: `initial.theta`).
    pub key: String,
    /// Its values.
    pub values: AxisValues,
}

/// The most values one axis may take on a grid.
pub const MAX_AXIS_VALUES: usize = 10_000;

impl Axis {
    /// Parses `key=a..b:n`, `key=a..b` or `key=[v1, v2, …]`; errors quote the argument.
    pub fn parse(arg: &str) -> Result<Self, String> {
        let bad = |why: &str| format!("--over {arg}: {why}");
        let (key, spec) = arg
            .split_once('=')
            .ok_or_else(|| bad("expected key=start..end[:count] or key=[v1, v2, …]"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("the key is empty"));
        }
        let spec = spec.trim();
        let number = |s: &str, what: &str| -> Result<f64, String> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| bad(&format!("{what} `{}` is not a number", s.trim())))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(&format!("{what} `{}` is not finite", s.trim())))
            }
        };
        let values = if let Some(inner) = spec.strip_prefix('[') {
            let inner = inner
                .strip_suffix(']')
                .ok_or_else(|| bad("a list must end with `]`"))?;
            let list = inner
                .split(',')
                .map(|s| number(s, "list value"))
                .collect::<Result<Vec<_>, _>>()?;
            if list.is_empty() {
                return Err(bad("the list is empty"));
            }
            if list.len() > MAX_AXIS_VALUES {
                return Err(bad(&format!("more than {MAX_AXIS_VALUES} values")));
            }
            AxisValues::List(list)
        } else {
            let (range, count) = match spec.rsplit_once(':') {
                Some((r, c)) => {
                    let n: usize = c
                        .trim()
                        .parse()
                        .map_err(|_| bad(&format!("count `{}` is not a whole number", c.trim())))?;
                    (r, Some(n))
                }
                None => (spec, None),
            };
            let (a, b) = range
                .split_once("..")
                .ok_or_else(|| bad("expected start..end"))?;
            let (start, end) = (number(a, "start")?, number(b, "end")?);
            if let Some(n) = count {
                check_count(n).map_err(|e| bad(&e))?;
            }
            AxisValues::Range { start, end, count }
        };
        Ok(Self {
            key: key.to_string(),
            values,
        })
    }

    /// The axis's grid values, with `default_count` for a range without its own count.
    pub fn grid_values(&self, default_count: usize) -> Result<Vec<f64>, String> {
        match &self.values {
            AxisValues::List(v) => Ok(v.clone()),
            AxisValues::Range { start, end, count } => {
                let n = count.unwrap_or(default_count);
                check_count(n).map_err(|e| format!("--over {}: {e}", self.key))?;
                Ok(evenly_spaced(*start, *end, n))
            }
        }
    }

    /// The axis's range for a sampled design (`start`, `end`); lists have none.
    pub fn range(&self) -> Result<(f64, f64), String> {
        match &self.values {
            AxisValues::Range { start, end, .. } => Ok((*start, *end)),
            AxisValues::List(_) => Err(format!(
                "--over {}: a sampled design needs a range (key=start..end), not a list",
                self.key
            )),
        }
    }
}

fn check_count(n: usize) -> Result<(), String> {
    if (1..=MAX_AXIS_VALUES).contains(&n) {
        Ok(())
    } else {
        Err(format!("count {n}: expected 1..={MAX_AXIS_VALUES}"))
    }
}

/// `n` values from `a` to `b`: `a + (b − a) i / (n − 1)`; one value is `a`.
pub fn evenly_spaced(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_forms_parse_and_bad_ones_name_the_argument() {
        let a = Axis::parse("initial.theta=0..0.5:6").unwrap();
        assert_eq!(a.key, "initial.theta");
        assert_eq!(
            a.grid_values(11).unwrap(),
            vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
        );
        let b = Axis::parse("r=[0.1, 1, 10]").unwrap();
        assert_eq!(b.grid_values(11).unwrap(), vec![0.1, 1.0, 10.0]);
        assert!(b.range().is_err());
        let c = Axis::parse("dt=-1..1").unwrap();
        assert_eq!(c.grid_values(3).unwrap(), vec![-1.0, 0.0, 1.0]);
        assert_eq!(c.range().unwrap(), (-1.0, 1.0));
        for (arg, says) in [
            ("theta", "expected key=start"),
            ("=0..1", "key is empty"),
            ("x=0..1:0", "count 0"),
            ("x=0..1:z", "count `z`"),
            ("x=a..1", "start `a`"),
            ("x=0..inf", "not finite"),
            ("x=[1, 2", "end with `]`"),
            ("x=[1, b]", "list value `b`"),
            ("x=0-1", "expected start..end"),
        ] {
            let e = Axis::parse(arg).unwrap_err();
            assert!(e.contains(arg) && e.contains(says), "{arg}: {e}");
        }
    }
}
