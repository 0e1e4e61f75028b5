//! The lab commands from Python: the robot list, scenarios, `run`, `linearize`, `validate`.

use crate::guard::{interruptible, no_panic};
use crate::scenario::{robot, scenario, value_error};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use twinlab_lab::LinearizationSource;

/// The robots: `(name, one line about it)`.
#[pyfunction]
pub fn robots() -> Vec<(&'static str, &'static str)> {
    crate::scenario::registry()
        .robots()
        .iter()
        .map(|r| (r.name(), r.describe()))
        .collect()
}

/// A robot's default scenario, as JSON.
#[pyfunction]
pub fn default_scenario(robot_name: &str) -> PyResult<String> {
    no_panic(|| serde_json::to_string(&robot(robot_name)?.default_scenario()).map_err(value_error))
}

/// The default scenario with `overrides` applied and checked, as JSON (`ValueError` naming
/// the key at fault otherwise).
#[pyfunction]
pub fn check_scenario(robot_name: &str, overrides: &str) -> PyResult<String> {
    no_panic(|| {
        let tree = scenario(robot(robot_name)?, overrides)?;
        serde_json::to_string(&tree).map_err(value_error)
    })
}

/// Runs a scenario (recording to `rrd` if given): `(columns, summary JSON, summary
/// Markdown)`, the columns a dict of numpy arrays named `<plant>.<signal>` after the time `t`.
#[pyfunction]
#[pyo3(signature = (robot_name, overrides, rrd=None, whole=false))]
pub fn run<'py>(
    py: Python<'py>,
    robot_name: &str,
    overrides: &str,
    rrd: Option<std::path::PathBuf>,
    whole: bool,
) -> PyResult<(Bound<'py, PyDict>, String, String)> {
    let lab = robot(robot_name)?;
    let tree = no_panic(|| scenario(lab, overrides))?;
    if let Some(dir) = rrd.as_deref().and_then(|p| p.parent()) {
        if !dir.as_os_str().is_empty() && !dir.is_dir() {
            return Err(PyValueError::new_err(format!(
                "rrd: {}: the directory {} does not exist",
                rrd.as_deref().unwrap_or(dir).display(),
                dir.display()
            )));
        }
    }
    let history = match whole {
        true => twinlab_lab::history::History::Whole,
        false => twinlab_lab::history::History::default(),
    };
    let out = interruptible(py, move || {
        lab.run_keeping(&tree, rrd.as_deref(), history)
            .map_err(value_error)
    })?;
    let columns = PyDict::new(py);
    for c in out.series {
        columns.set_item(c.name, PyArray1::from_vec(py, c.values))?;
    }
    let json = serde_json::to_string(&out.json).map_err(value_error)?;
    Ok((columns, json, out.markdown))
}

/// The linearisation from `source` (`analytic`, `physics`, …) as JSON: A, B, state and
/// input names, and the LQR gain and poles where the robot designs one.
#[pyfunction]
pub fn linearize(
    py: Python<'_>,
    robot_name: &str,
    overrides: &str,
    source: &str,
) -> PyResult<String> {
    let lab = robot(robot_name)?;
    let tree = no_panic(|| scenario(lab, overrides))?;
    let sources = lab.linearization_sources();
    let source = sources
        .iter()
        .copied()
        .find(|s| s.name() == source)
        .ok_or_else(|| {
            let names: Vec<&str> = sources.iter().map(LinearizationSource::name).collect();
            PyValueError::new_err(format!(
                "source: `{source}` is not a linearisation of {}; it has {}",
                lab.name(),
                names.join(", ")
            ))
        })?;
    let out = interruptible(py, move || {
        lab.linearize(&tree, source).map_err(value_error)
    })?;
    serde_json::to_string(&out).map_err(value_error)
}

/// The robot's validation report section: `(title, Markdown, tables)`, each table a dict
/// of numpy arrays by column name, keyed by its file stem.
#[pyfunction]
#[pyo3(signature = (robot_name, seed=None))]
pub fn validate<'py>(
    py: Python<'py>,
    robot_name: &str,
    seed: Option<u64>,
) -> PyResult<(String, String, Bound<'py, PyDict>)> {
    let lab = robot(robot_name)?;
    let section = interruptible(py, move || {
        match seed {
            Some(s) => lab.validate_seeded(s),
            None => lab.validate(),
        }
        .map_err(value_error)
    })?;
    let tables = PyDict::new(py);
    for (stem, columns) in section.tables {
        let table = PyDict::new(py);
        for c in columns {
            table.set_item(c.name, PyArray1::from_vec(py, c.values))?;
        }
        tables.set_item(stem, table)?;
    }
    Ok((section.title, section.markdown, tables))
}

/// The robot's figures of merit of a physics trajectory run elsewhere (a second engine's):
/// times `t` (n), states `x` (n × states) and inputs `u` (n × inputs), as `(name, value)`.
#[pyfunction]
pub fn metrics(
    py: Python<'_>,
    robot_name: &str,
    overrides: &str,
    t: Vec<f64>,
    x: numpy::PyReadonlyArray2<'_, f64>,
    u: numpy::PyReadonlyArray2<'_, f64>,
) -> PyResult<Vec<(String, f64)>> {
    let lab = robot(robot_name)?;
    let tree = no_panic(|| scenario(lab, overrides))?;
    let (x, u) = (x.as_array(), u.as_array());
    if x.nrows() != t.len() || u.nrows() != t.len() {
        return Err(PyValueError::new_err(format!(
            "metrics: {} times, {} state rows, {} input rows; expected one row per time",
            t.len(),
            x.nrows(),
            u.nrows()
        )));
    }
    let rows = |a: numpy::ndarray::ArrayView2<'_, f64>| -> Vec<nalgebra::DVector<f64>> {
        a.rows()
            .into_iter()
            .map(|r| nalgebra::DVector::from_iterator(r.len(), r.iter().copied()))
            .collect()
    };
    let trajectory = twinlab_lab::Trajectory {
        t,
        x: rows(x),
        u: rows(u),
    };
    interruptible(py, move || {
        lab.metrics_of(&tree, trajectory).map_err(value_error)
    })
}

/// Fits `keys` of the scenario to the log at `log`: `(report JSON, calibrated scenario as
/// JSON, the same as TOML)`; `ValueError` naming a bad key, bound, column or row.
#[pyfunction]
#[pyo3(signature = (robot_name, overrides, log, keys, against, holdout, segment, noise=None, seed=0, max_iterations=50))]
#[allow(clippy::too_many_arguments)]
pub fn identify(
    py: Python<'_>,
    robot_name: &str,
    overrides: &str,
    log: std::path::PathBuf,
    keys: Vec<String>,
    against: &str,
    holdout: f64,
    segment: f64,
    noise: Option<f64>,
    seed: u64,
    max_iterations: usize,
) -> PyResult<(String, String, String)> {
    let lab = robot(robot_name)?;
    let tree = no_panic(|| scenario(lab, overrides))?;
    let against = match against {
        "physics" => twinlab_lab::twin::Role::Physics,
        "model" => twinlab_lab::twin::Role::Model("model"),
        other => {
            return Err(PyValueError::new_err(format!(
                "against: `{other}`; expected \"physics\" or \"model\""
            )))
        }
    };
    let settings = twinlab_lab::identify::Settings {
        keys,
        against,
        holdout,
        segment,
        max_iterations,
        ..Default::default()
    };
    let (report, calibrated) = interruptible(py, move || {
        lab.identify(
            &tree,
            &log,
            &settings,
            noise.map(|s| (s, seed)),
            &mut |_| {},
        )
        .map_err(value_error)
    })?;
    let json = serde_json::to_string(&report).map_err(value_error)?;
    let calibrated_json = serde_json::to_string(&calibrated).map_err(value_error)?;
    let toml = toml::to_string(&calibrated).map_err(value_error)?;
    Ok((json, calibrated_json, toml))
}
