//! Scenarios from Python: JSON text of dotted keys applied to a robot's default scenario.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use twinlab_lab::scenario::set_value;
use twinlab_lab::{LabRobot, Registry};

/// The built-in robots, built once.
pub fn registry() -> &'static Registry {
    static REGISTRY: std::sync::OnceLock<Registry> = std::sync::OnceLock::new();
    REGISTRY.get_or_init(twinlab_robots::registry::builtin)
}

/// The robot called `name`, or a `ValueError` listing the robots.
pub fn robot(name: &str) -> PyResult<&'static dyn LabRobot> {
    registry()
        .get(name)
        .map_err(|e| PyValueError::new_err(format!("robot: {e}")))
}

/// A `ValueError` from any error.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn to_toml(key: &str, v: &serde_json::Value) -> PyResult<toml::Value> {
    Ok(match v {
        serde_json::Value::Null => {
            return Err(PyValueError::new_err(format!(
                "scenario key `{key}`: None is not a value"
            )))
        }
        serde_json::Value::Bool(b) => toml::Value::Boolean(*b),
        serde_json::Value::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        serde_json::Value::String(s) => toml::Value::String(s.clone()),
        serde_json::Value::Array(items) => toml::Value::Array(
            items
                .iter()
                .map(|i| to_toml(key, i))
                .collect::<PyResult<_>>()?,
        ),
        serde_json::Value::Object(map) => toml::Value::Table(
            map.iter()
                .map(|(k, v)| Ok((k.clone(), to_toml(&format!("{key}.{k}"), v)?)))
                .collect::<PyResult<_>>()?,
        ),
    })
}

/// The robot's default scenario with `overrides` (a JSON object of dotted keys) applied,
/// checked as the command line checks `--set`: an unknown key lists the valid ones, a wrong
/// type names the key (a value out of range is refused, naming the key and its range, by
/// the call that prepares the experiment from it, once).
pub fn scenario(lab: &dyn LabRobot, overrides: &str) -> PyResult<toml::Value> {
    let parsed: serde_json::Value = serde_json::from_str(overrides)
        .map_err(|e| PyValueError::new_err(format!("scenario: {e}")))?;
    let serde_json::Value::Object(map) = parsed else {
        return Err(PyValueError::new_err("scenario: expected a dict of keys"));
    };
    let mut tree = lab.default_scenario();
    for (key, value) in &map {
        let value = to_toml(key, value)?;
        tree = set_value(&tree, key, value)
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", lab.name())))?;
    }
    Ok(tree)
}
