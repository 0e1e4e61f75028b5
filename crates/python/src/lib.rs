//! `twinlab._twinlab`: the native half of twinlab's Python package. The Python half
//! (`python/twinlab`) wraps these classes as Gymnasium environments and adds the
//! keyword-argument scenario interface; everything here takes scenarios as JSON text of
//! dotted keys, returns numpy arrays, raises `ValueError` for bad input and never lets a
//! Rust panic cross into Python.

mod drive;
mod envs;
mod guard;
mod lab;
mod scenario;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _twinlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<envs::NativeEnv>()?;
    m.add_class::<drive::NativeDrive>()?;
    m.add_class::<envs::NativeVectorEnv>()?;
    m.add_function(wrap_pyfunction!(lab::robots, m)?)?;
    m.add_function(wrap_pyfunction!(lab::default_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(lab::check_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(lab::run, m)?)?;
    m.add_function(wrap_pyfunction!(lab::linearize, m)?)?;
    m.add_function(wrap_pyfunction!(lab::validate, m)?)?;
    m.add_function(wrap_pyfunction!(lab::metrics, m)?)?;
    m.add_function(wrap_pyfunction!(lab::identify, m)?)?;
    Ok(())
}
