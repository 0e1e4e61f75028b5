//! Scenario files (TOML) and `key=value` overrides, shared by every robot.
//!
//! A scenario is a serde struct with `deny_unknown_fields`. Overrides go through the TOML
//! value tree, so an unknown key is rejected with the list of valid keys and a wrong type
//! with the expected type, before the robot validates ranges.

use serde::{de::DeserializeOwned, Serialize};
use std::path::{Path, PathBuf};

/// What is wrong with a scenario.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read scenario: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        message: String,
    },
    /// The TOML could not be parsed or has a wrong type or unknown key.
    #[error("{source_name}: {message}")]
    Parse {
        /// File name or `--set`.
        source_name: String,
        /// The parser's message (with line and column for files).
        message: String,
    },
    /// `--set key=value` names a key that does not exist.
    #[error("unknown scenario key `{key}`; valid keys: {valid}")]
    UnknownKey {
        /// The key.
        key: String,
        /// Every valid dotted key.
        valid: String,
    },
    /// A value is out of its range.
    #[error("scenario key `{key}` = {value}: expected {expected}")]
    Range {
        /// The dotted key.
        key: String,
        /// The value.
        value: String,
        /// The valid range.
        expected: String,
    },
}

/// The largest TOML file (scenario, parameters, sidecar) read: the real ones are a few KiB,
/// so anything near this is a wrong file, refused before it is read into memory.
pub const MAX_TOML_BYTES: u64 = 1 << 20;

/// Reads a text file of at most `limit` bytes (pipes and devices included) through a
/// bounded reader; the error says what went wrong (the caller adds the path).
pub fn read_bounded(path: &Path, limit: u64) -> Result<String, String> {
    twinlab_sim::assets::read_text(path, limit).map_err(|e| e.to_string())
}

/// Reads a TOML file (or a built-in asset, `builtin:<name>`) of at most [`MAX_TOML_BYTES`],
/// through a bounded reader; the error says what went wrong (the
/// caller adds the path).
pub fn read_toml_text(path: &Path) -> Result<String, String> {
    twinlab_sim::assets::read_text(path, MAX_TOML_BYTES).map_err(|e| e.to_string())
}

/// Reads a scenario file; missing keys take their defaults.
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T, ScenarioError> {
    let text = read_toml_text(path).map_err(|message| ScenarioError::Io {
        path: path.to_path_buf(),
        message,
    })?;
    toml::from_str(&text).map_err(|e| ScenarioError::Parse {
        source_name: path.display().to_string(),
        message: e.to_string(),
    })
}

fn keys(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    if let toml::Value::Table(t) = v {
        for (k, sub) in t {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if matches!(sub, toml::Value::Table(_)) {
                keys(&path, sub, out);
            } else {
                out.push(path);
            }
        }
    }
}

/// Every dotted key of a scenario, for help texts and error messages.
pub fn valid_keys<T: Serialize>(s: &T) -> Vec<String> {
    let mut out = Vec::new();
    if let Ok(v) = toml::Value::try_from(s) {
        keys("", &v, &mut out);
    }
    out
}

/// Applies `key=value` (value in TOML syntax; bare words are taken as strings).
pub fn apply_override<T: Serialize + DeserializeOwned>(
    s: &T,
    assignment: &str,
) -> Result<T, ScenarioError> {
    let tree = toml::Value::try_from(s).map_err(|e| ScenarioError::Parse {
        source_name: format!("--set {assignment}"),
        message: e.to_string(),
    })?;
    let tree = apply_override_value(&tree, assignment)?;
    tree.try_into()
        .map_err(|e: toml::de::Error| ScenarioError::Parse {
            source_name: format!("--set {assignment}"),
            message: e.to_string(),
        })
}

/// [`apply_override`] on an untyped scenario: the key must already exist in `tree`.
pub fn apply_override_value(
    tree: &toml::Value,
    assignment: &str,
) -> Result<toml::Value, ScenarioError> {
    let parse_err = |message: String| ScenarioError::Parse {
        source_name: format!("--set {assignment}"),
        message,
    };
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| parse_err("expected key=value".into()))?;
    let (key, raw) = (key.trim(), raw.trim());
    let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    set_value(tree, key, value).map_err(|e| match e {
        ScenarioError::Parse { message, .. } => parse_err(message),
        other => other,
    })
}

/// Sets the dotted `key` of an untyped scenario to `value`: the key must already exist in
/// `tree` (an unknown key is an error that lists the valid ones). The value's type is
/// checked when the scenario is next read as its typed scenario.
pub fn set_value(
    tree: &toml::Value,
    key: &str,
    value: toml::Value,
) -> Result<toml::Value, ScenarioError> {
    // `key[i]` sets element `i` of an array.
    let (key, index) = match key.strip_suffix(']').and_then(|k| k.split_once('[')) {
        Some((base, i)) => (base, i.trim().parse::<usize>().ok()),
        None => (key, None),
    };
    let mut valid = Vec::new();
    keys("", tree, &mut valid);
    if !valid.iter().any(|k| k == key) {
        return Err(ScenarioError::UnknownKey {
            key: key.to_string(),
            valid: valid.join(", "),
        });
    }
    let value = match index {
        None => value,
        Some(i) => {
            let mut array = key
                .split('.')
                .try_fold(tree, |node, part| node.get(part))
                .and_then(|v| v.as_array().cloned())
                .filter(|a| i < a.len())
                .ok_or_else(|| ScenarioError::Parse {
                    source_name: key.to_string(),
                    message: format!("`{key}` has no element {i}"),
                })?;
            array[i] = value;
            toml::Value::Array(array)
        }
    };
    let mut tree = tree.clone();
    let mut node = &mut tree;
    let parts: Vec<&str> = key.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        node = node.get_mut(*p).ok_or_else(|| ScenarioError::Parse {
            source_name: key.to_string(),
            message: format!("no table `{p}`"),
        })?;
    }
    if let toml::Value::Table(t) = node {
        t.insert(parts[parts.len() - 1].to_string(), value);
    }
    Ok(tree)
}

/// Parses scenario text as the typed scenario `T` (errors carry line and column), then
/// returns it untyped.
pub fn parse_value<T: Serialize + DeserializeOwned>(
    text: &str,
    source_name: &str,
) -> Result<toml::Value, ScenarioError> {
    let typed: T = toml::from_str(text).map_err(|e| ScenarioError::Parse {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })?;
    toml::Value::try_from(&typed).map_err(|e| ScenarioError::Parse {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })
}

/// A range check helper: `Ok` when `ok`, else a [`ScenarioError::Range`].
pub fn check(
    ok: bool,
    key: &str,
    value: impl std::fmt::Display,
    expected: &str,
) -> Result<(), ScenarioError> {
    if ok {
        Ok(())
    } else {
        Err(ScenarioError::Range {
            key: key.to_string(),
            value: twinlab_sim::abbreviated(&value.to_string()),
            expected: expected.to_string(),
        })
    }
}

/// [`check`] that `value` is finite and within `lo..=hi` (in `unit`).
pub fn check_within(
    key: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), ScenarioError> {
    let expected = format!("{lo} <= {key} <= {hi} {unit}");
    check(
        value.is_finite() && (lo..=hi).contains(&value),
        key,
        value,
        expected.trim_end(),
    )
}

/// [`check`] that `value` is finite, positive and at most `hi` (in `unit`).
pub fn check_positive(key: &str, value: f64, hi: f64, unit: &str) -> Result<(), ScenarioError> {
    let expected = format!("0 < {key} <= {hi} {unit}");
    check(
        value.is_finite() && value > 0.0 && value <= hi,
        key,
        value,
        expected.trim_end(),
    )
}

/// [`check`] that `value` is finite and within `range`, which `expected` describes.
pub fn check_in(
    key: &str,
    value: f64,
    range: std::ops::RangeInclusive<f64>,
    expected: &str,
) -> Result<(), ScenarioError> {
    check(
        value.is_finite() && range.contains(&value),
        key,
        value,
        expected,
    )
}

/// [`check_in`] for a scale factor: finite, from `lo` to `hi` ("a factor from 0.1 to 10").
pub fn check_factor(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    check_in(key, value, lo..=hi, &format!("a factor from {lo} to {hi}"))
}

/// [`check`] that `value` is finite (any sign).
pub fn check_finite(key: &str, value: f64) -> Result<(), ScenarioError> {
    check(value.is_finite(), key, value, "a finite number")
}

/// Whether `a` is a whole multiple (≥ 1) of `b`.
pub fn whole_multiple(a: f64, b: f64) -> bool {
    let r = a / b;
    r.is_finite() && r >= 1.0 - 1e-9 && (r - r.round()).abs() < 1e-6
}

/// The shortest physics step a scenario may ask for (s).
pub const MIN_DT: f64 = 1e-6;
/// The most physics steps one run may take (`duration / dt`): a day at 1 ms is 8.6e7.
pub const MAX_STEPS_PER_RUN: f64 = 1e9;

/// The timing keys every scenario has, checked together: `duration`, `dt`, `substeps`,
/// `control_period` (a multiple of `dt`) and `record_period` (a multiple of
/// `control_period`).
pub fn check_timing(
    duration: f64,
    dt: f64,
    substeps: usize,
    control_period: f64,
    record_period: f64,
) -> Result<(), ScenarioError> {
    check(
        duration.is_finite() && duration > 0.0 && duration <= 86_400.0,
        "duration",
        duration,
        "0 < duration <= 86400 s",
    )?;
    check(
        dt.is_finite() && (MIN_DT..=0.01).contains(&dt),
        "dt",
        dt,
        "1e-6 <= dt <= 0.01 s",
    )?;
    check(
        duration / dt <= MAX_STEPS_PER_RUN,
        "duration",
        duration,
        &format!(
            "at most {MAX_STEPS_PER_RUN:e} physics steps per run (duration / dt = {:.3e})",
            duration / dt
        ),
    )?;
    check(
        (1..=64).contains(&substeps),
        "substeps",
        substeps,
        "an integer in 1..=64",
    )?;
    check(
        whole_multiple(control_period, dt) && control_period <= 1.0,
        "control_period",
        control_period,
        "a whole multiple of dt, at most 1 s",
    )?;
    check(
        whole_multiple(record_period, control_period),
        "record_period",
        record_period,
        &format!(
            "a whole multiple of control_period = {control_period} s (a control period changed needs its record_period changed with it)"
        ),
    )
}

/// A scenario struct in one declaration: each key with its doc, type and default. It
/// derives what every scenario needs (serde with `deny_unknown_fields` and a default for
/// every key, `Clone`, `Debug`) and writes its `Default` from the defaults given.
///
/// ```
/// twinlab_lab::scenario! {
///     /// A slider's scenario.
///     pub struct Slider {
///         /// Where it goes (m).
///         pub target: f64 = 0.5,
///         /// Its name.
///         pub name: String = "slider".into(),
///     }
/// }
/// let s: Slider = toml::from_str("target = 2.0").unwrap();
/// assert_eq!((s.target, s.name.as_str()), (2.0, "slider"));
/// assert!(toml::from_str::<Slider>("speed = 1").is_err(), "an unknown key is refused");
/// ```
#[macro_export]
macro_rules! scenario {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$field_meta:meta])* $field_vis:vis $field:ident : $ty:ty = $default:expr ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        $vis struct $name {
            $( $(#[$field_meta])* $field_vis $field: $ty, )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> toml::Value {
        toml::from_str("dt = 0.01\n[initial]\noffset = [0.0, 0.0, 0.0]\n").unwrap()
    }

    #[test]
    fn set_value_sets_keys_and_array_elements() {
        let t = set_value(&tree(), "initial.offset[1]", toml::Value::Float(0.5)).unwrap();
        assert_eq!(
            t["initial"]["offset"].as_array().unwrap()[1].as_float(),
            Some(0.5)
        );
        let t = set_value(&t, "dt", toml::Value::Float(0.02)).unwrap();
        assert_eq!(t["dt"].as_float(), Some(0.02));
        let e = set_value(&tree(), "initial.offset[3]", toml::Value::Float(0.5)).unwrap_err();
        assert!(
            e.to_string().contains("`initial.offset` has no element 3"),
            "{e}"
        );
        let e = set_value(&tree(), "initial.ofset[0]", toml::Value::Float(0.5)).unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown scenario key `initial.ofset`"),
            "{e}"
        );
        let e = apply_override_value(&tree(), "dt[0]=1").unwrap_err();
        assert!(e.to_string().contains("`dt` has no element 0"), "{e}");
    }
}
