//! The environments as Python classes: one plant (`NativeEnv`) or many stepped in parallel
//! (`NativeVectorEnv`), both without the GIL while they simulate.

use crate::guard::no_panic;
use crate::scenario::{robot, scenario, value_error};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;
use twinlab_lab::env::{Env, EnvError, EnvRecorder, VectorEnv};

/// An `EnvError` as Python sees it: bad actions and bad scenarios are `ValueError`, a step
/// after the end of an episode is `RuntimeError`.
fn env_error(e: EnvError) -> PyErr {
    match e {
        EnvError::Ended { .. } => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn poisoned<T>(_: T) -> PyErr {
    PyRuntimeError::new_err(
        "twinlab: an earlier call failed inside this environment; make a new one",
    )
}

/// What Gymnasium's `step` returns.
type GymStep<'py> = (
    Bound<'py, PyArray1<f64>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// An action of `inputs` values from any array-like: a contiguous float64 vector is read
/// directly, anything else goes through `numpy.asarray(…, dtype=float64)`.
fn action_from_any(py: Python<'_>, action: &Bound<'_, PyAny>, inputs: usize) -> PyResult<Vec<f64>> {
    let converted;
    let array = match action.cast::<PyArray1<f64>>() {
        Ok(a) => a,
        Err(_) => {
            let numpy = py.import(intern!(py, "numpy"))?;
            if numpy
                .call_method1(intern!(py, "iscomplexobj"), (action,))?
                .is_truthy()?
            {
                return Err(PyTypeError::new_err(
                    "action: complex values; an action is real (its imaginary part would be dropped)",
                ));
            }
            let kwargs = PyDict::new(py);
            kwargs.set_item(intern!(py, "dtype"), numpy.getattr(intern!(py, "float64"))?)?;
            let any = numpy
                .call_method(intern!(py, "asarray"), (action,), Some(&kwargs))
                .map_err(|e| PyValueError::new_err(format!("action: {}", e.value(py))))?;
            converted = any;
            match converted.cast::<PyArray1<f64>>() {
                Ok(a) => a,
                Err(_) => {
                    let shape: Vec<usize> = converted.getattr(intern!(py, "shape"))?.extract()?;
                    return Err(PyValueError::new_err(format!(
                        "action: expected shape ({inputs},), got {shape:?}"
                    )));
                }
            }
        }
    };
    let len = numpy::PyUntypedArrayMethods::len(array);
    if len != inputs {
        return Err(PyValueError::new_err(format!(
            "action: expected shape ({inputs},), got ({len},)"
        )));
    }
    // SAFETY: the GIL is held and the slice is copied at once, before any Python code can
    // run and write to the array; no Rust borrow of it is alive meanwhile.
    match unsafe { array.as_slice() } {
        Ok(s) => Ok(s.to_vec()),
        // A strided view (`a[::2]`, a column of a 2-D array): read element by element.
        Err(_) => Ok(array.readonly().as_array().iter().copied().collect()),
    }
}

/// One plant of a robot, stepped one control period per action.
#[pyclass(module = "twinlab._twinlab")]
pub struct NativeEnv {
    env: Mutex<Box<dyn Env>>,
    recorder: Mutex<Option<EnvRecorder>>,
    inputs: usize,
    spec_json: String,
    phase: Mutex<Phase>,
}

/// Where an environment is in Gymnasium's order: `step` only between `reset` and `close`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Made, not reset yet.
    New,
    /// Reset: steps may follow.
    Running,
    /// Closed: nothing may follow.
    Closed,
}

impl Phase {
    /// The error for a `step` now, if it may not come.
    fn check_step(self) -> PyResult<()> {
        match self {
            Phase::Running => Ok(()),
            Phase::New => Err(PyRuntimeError::new_err(
                "step() before reset(): call reset() first (Gymnasium's order)",
            )),
            Phase::Closed => Err(PyRuntimeError::new_err(
                "step() after close(): the environment is closed",
            )),
        }
    }
}

fn record_error(e: twinlab_lab::env::RecordingError) -> PyErr {
    PyRuntimeError::new_err(format!("recording: {e}"))
}

#[pymethods]
impl NativeEnv {
    /// The environment of `robot`'s `plant` under the default scenario with `overrides`
    /// (JSON object of dotted keys).
    #[new]
    #[pyo3(signature = (robot_name, plant, overrides, action="plant"))]
    fn new(robot_name: &str, plant: &str, overrides: &str, action: &str) -> PyResult<Self> {
        no_panic(|| {
            let lab = robot(robot_name)?;
            let tree = scenario(lab, overrides)?;
            let env = lab.make_env(&tree, plant, action).map_err(value_error)?;
            let spec_json = serde_json::to_string(env.spec()).map_err(value_error)?;
            Ok(Self {
                inputs: env.spec().inputs.len(),
                env: Mutex::new(env),
                recorder: Mutex::new(None),
                spec_json,
                phase: Mutex::new(Phase::New),
            })
        })
    }

    /// The spec as JSON: robot, plant, plants, states and inputs with units, action limits,
    /// control period, steps per episode, reset ranges, reward weights and bounds.
    #[getter]
    fn spec_json(&self) -> String {
        self.spec_json.clone()
    }

    /// Starts an episode; returns the first observation.
    #[pyo3(signature = (seed=None, random=false))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
        random: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if *self.phase.lock().map_err(poisoned)? == Phase::Closed {
            return Err(PyRuntimeError::new_err(
                "reset() after close(): the environment is closed",
            ));
        }
        let obs = py.detach(|| {
            no_panic(|| {
                let mut env = self.env.lock().map_err(poisoned)?;
                env.reset(seed, random).map_err(env_error)?;
                *self.phase.lock().map_err(poisoned)? = Phase::Running;
                if let Some(rec) = self.recorder.lock().map_err(poisoned)?.as_mut() {
                    rec.reset(&**env).map_err(record_error)?;
                }
                Ok(env.observation().to_vec())
            })
        })?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// Gymnasium's `step` in one native call: takes any array-like action (a float64
    /// vector without a conversion), checks its shape, and returns `(observation, reward,
    /// terminated, truncated, info)` with `info = {"time": …, "reason": …}`.
    fn step<'py>(&self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<GymStep<'py>> {
        self.phase.lock().map_err(poisoned)?.check_step()?;
        let action = action_from_any(py, action, self.inputs)?;
        let (obs, out, time) = py.detach(|| {
            no_panic(|| {
                let mut env = self.env.lock().map_err(poisoned)?;
                let out = env.step(&action).map_err(env_error)?;
                if let Some(rec) = self.recorder.lock().map_err(poisoned)?.as_mut() {
                    rec.step(&**env, &action, &out).map_err(record_error)?;
                }
                Ok((env.observation().to_vec(), out, env.time()))
            })
        })?;
        let info = PyDict::new(py);
        info.set_item(intern!(py, "time"), time)?;
        if let Some(reason) = out.reason {
            info.set_item(intern!(py, "reason"), reason)?;
        }
        Ok((
            PyArray1::from_slice(py, &obs),
            out.reward,
            out.terminated,
            out.truncated,
            info,
        ))
    }

    /// Steps per second of this environment stepped `steps` times in a Rust loop with its
    /// reference action (`spec.u_ref`), resetting at the end of each episode: the reference
    /// that `python -m twinlab.bench` measures Python's overhead against.
    fn rust_steps_per_second(&self, py: Python<'_>, steps: usize) -> PyResult<f64> {
        py.detach(|| {
            no_panic(|| {
                let mut env = self.env.lock().map_err(poisoned)?;
                let action = env.spec().rules.u_ref.clone();
                env.reset(None, false).map_err(env_error)?;
                let started = std::time::Instant::now();
                for _ in 0..steps {
                    let out = env.step(&action).map_err(env_error)?;
                    if out.terminated || out.truncated {
                        env.reset(None, false).map_err(env_error)?;
                    }
                }
                Ok(steps as f64 / started.elapsed().as_secs_f64())
            })
        })
    }

    /// Starts recording every step and reset to the Rerun file `path` (a recording
    /// already running is finished first).
    fn record(&self, path: std::path::PathBuf) -> PyResult<()> {
        no_panic(|| {
            let env = self.env.lock().map_err(poisoned)?;
            let mut slot = self.recorder.lock().map_err(poisoned)?;
            if let Some(old) = slot.take() {
                old.finish().map_err(record_error)?;
            }
            *slot = Some(EnvRecorder::create(&**env, &path).map_err(record_error)?);
            Ok(())
        })
    }

    /// Finishes the recording, if one runs, and closes the environment (a later `step` or
    /// `reset` is an error); returns the recording's path.
    fn close_recording(&self) -> PyResult<Option<std::path::PathBuf>> {
        no_panic(|| {
            *self.phase.lock().map_err(poisoned)? = Phase::Closed;
            let rec = self.recorder.lock().map_err(poisoned)?.take();
            rec.map(|r| r.finish().map_err(record_error)).transpose()
        })
    }

    /// Simulated time of the episode (s).
    fn time(&self) -> PyResult<f64> {
        Ok(self.env.lock().map_err(poisoned)?.time())
    }

    /// World poses of the plant's links: `(name, [x, y, z], [qx, qy, qz, qw])`.
    #[allow(clippy::type_complexity)]
    fn link_poses(&self) -> PyResult<Vec<(String, [f64; 3], [f64; 4])>> {
        no_panic(|| {
            let env = self.env.lock().map_err(poisoned)?;
            Ok(env
                .link_poses()
                .into_iter()
                .map(|(name, pose)| {
                    let t = pose.translation.vector;
                    let q = pose.rotation.coords;
                    (name, [t.x, t.y, t.z], [q.x, q.y, q.z, q.w])
                })
                .collect())
        })
    }
}

/// `n` environments of one robot and plant, stepped in parallel in Rust.
#[pyclass(module = "twinlab._twinlab")]
pub struct NativeVectorEnv {
    inner: Mutex<VectorEnv<'static>>,
    n: usize,
    states: usize,
    spec_json: String,
    phase: Mutex<Phase>,
}

type VectorStep<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Vec<Option<String>>,
);

impl NativeVectorEnv {
    fn observations<'py>(
        &self,
        py: Python<'py>,
        flat: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_vec(py, flat).reshape([self.n, self.states])
    }
}

#[pymethods]
impl NativeVectorEnv {
    /// `n` environments of `robot`'s `plant`; `random` makes every reset (the autoresets
    /// too) draw from each environment's own generator.
    #[new]
    #[pyo3(signature = (robot_name, plant, overrides, n, random=false, threads=None, action="plant"))]
    fn new(
        robot_name: &str,
        plant: &str,
        overrides: &str,
        n: usize,
        random: bool,
        threads: Option<usize>,
        action: &str,
    ) -> PyResult<Self> {
        no_panic(|| {
            if n == 0 {
                return Err(PyValueError::new_err("n: expected at least 1 environment"));
            }
            let lab = robot(robot_name)?;
            let tree = scenario(lab, overrides)?;
            let envs = (0..n)
                .map(|_| lab.make_env(&tree, plant, action))
                .collect::<Result<Vec<_>, _>>()
                .map_err(value_error)?;
            let mut inner = VectorEnv::new(envs, random).map_err(env_error)?;
            if let Some(t) = threads {
                if t == 0 {
                    return Err(PyValueError::new_err("threads: expected at least 1"));
                }
                inner = inner.with_threads(t).map_err(env_error)?;
            }
            let spec_json = serde_json::to_string(inner.spec()).map_err(value_error)?;
            let states = inner.spec().states.len();
            Ok(Self {
                inner: Mutex::new(inner),
                n,
                states,
                spec_json,
                phase: Mutex::new(Phase::New),
            })
        })
    }

    /// The spec of every environment, as JSON.
    #[getter]
    fn spec_json(&self) -> String {
        self.spec_json.clone()
    }

    /// Closes the environments: a later `step` or `reset` is an error.
    fn close(&self) -> PyResult<()> {
        *self.phase.lock().map_err(poisoned)? = Phase::Closed;
        Ok(())
    }

    /// Resets all; environment `i` takes seed `seed + i`. Returns the `n × d` observations.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if *self.phase.lock().map_err(poisoned)? == Phase::Closed {
            return Err(PyRuntimeError::new_err(
                "reset() after close(): the environment is closed",
            ));
        }
        let flat = py.detach(|| {
            no_panic(|| {
                let mut v = self.inner.lock().map_err(poisoned)?;
                v.reset(seed).map_err(env_error)?;
                *self.phase.lock().map_err(poisoned)? = Phase::Running;
                Ok(v.observations.clone())
            })
        })?;
        self.observations(py, flat)
    }

    /// Steps all with the rows of `actions` (`n × m`): observations, rewards, terminated,
    /// truncated, reasons. An environment whose episode ended is reset by this call
    /// (Gymnasium's next-step autoreset).
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<VectorStep<'py>> {
        self.phase.lock().map_err(poisoned)?.check_step()?;
        let flat: Vec<f64> = actions.as_array().iter().copied().collect();
        let shape = actions.as_array().shape().to_vec();
        let (obs, rewards, terminated, truncated, reasons) = py.detach(|| {
            no_panic(|| {
                let mut v = self.inner.lock().map_err(poisoned)?;
                let m = v.spec().inputs.len();
                if shape != [self.n, m] {
                    return Err(PyValueError::new_err(format!(
                        "actions: expected shape ({}, {m}), got {shape:?}",
                        self.n
                    )));
                }
                v.step(&flat).map_err(env_error)?;
                Ok((
                    v.observations.clone(),
                    v.rewards.clone(),
                    v.terminated.clone(),
                    v.truncated.clone(),
                    v.reasons.clone(),
                ))
            })
        })?;
        Ok((
            self.observations(py, obs)?,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terminated),
            PyArray1::from_vec(py, truncated),
            reasons,
        ))
    }
}
