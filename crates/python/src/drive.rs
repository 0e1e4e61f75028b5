//! A robot's controller and engine stage as a Python class (`NativeDrive`), for running the
//! robot's own controller on a second engine (`twinlab.mujoco`).
//!
//! Readings cross as numpy arrays: links `(n, 16)` — frame position (3), frame quaternion
//! `w x y z` (4), centre of mass (3), its velocity (3), angular velocity (3), all in the
//! world frame — and joints `(m, 2)`, position and velocity, in the stage's order.

use crate::guard::no_panic;
use crate::scenario::{robot, scenario, value_error};
use nalgebra::{DVector, Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::Mutex;
use twinlab_lab::engine::{EngineDrive, EngineReadings, LinkReading, WrenchPoint};
use twinlab_lab::timing::Timing;
use twinlab_lab::LabRobot;

/// Numbers per link reading.
const LINK_COLUMNS: usize = 16;

/// What `step` returns: the actuator controls, and each wrench as `(link, at_subtree_com,
/// force, torque)`.
type StepOut<'py> = (
    Bound<'py, PyArray1<f64>>,
    Vec<(String, bool, [f64; 3], [f64; 3])>,
);

/// A start link as Python sees it: `(name, position, quaternion w x y z, centre of mass,
/// velocity there, angular velocity)`.
type StartLink = (String, [f64; 3], [f64; 4], [f64; 3], [f64; 3], [f64; 3]);

/// The controller `run` drives a robot's physics with, and the robot's stage between its
/// input and the engine.
#[pyclass(module = "twinlab._twinlab")]
pub struct NativeDrive {
    lab: &'static dyn LabRobot,
    tree: toml::Value,
    drive: Mutex<EngineDrive>,
    timing: Timing,
    links: Vec<String>,
    joints: Vec<String>,
    states: usize,
    inputs: usize,
}

fn poisoned<T>(_: T) -> PyErr {
    PyRuntimeError::new_err(
        "twinlab: an earlier call failed inside this controller; make a new one",
    )
}

fn vector(name: &str, a: &PyReadonlyArray1<'_, f64>, len: usize) -> PyResult<DVector<f64>> {
    let got = a.len();
    if got != len {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape ({len},), got ({got},)"
        )));
    }
    Ok(DVector::from_iterator(len, a.as_array().iter().copied()))
}

fn readings(
    links: &PyReadonlyArray2<'_, f64>,
    joints: &PyReadonlyArray2<'_, f64>,
    want_links: usize,
    want_joints: usize,
) -> PyResult<EngineReadings> {
    let l = links.as_array();
    let j = joints.as_array();
    if l.shape() != [want_links, LINK_COLUMNS] {
        return Err(PyValueError::new_err(format!(
            "links: expected shape ({want_links}, {LINK_COLUMNS}), got {:?}",
            l.shape()
        )));
    }
    if j.shape() != [want_joints, 2] {
        return Err(PyValueError::new_err(format!(
            "joints: expected shape ({want_joints}, 2), got {:?}",
            j.shape()
        )));
    }
    let v3 = |r: &[f64]| Vector3::new(r[0], r[1], r[2]);
    let links = l
        .rows()
        .into_iter()
        .map(|row| {
            let r: Vec<f64> = row.iter().copied().collect();
            let q = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[4], r[5], r[6]));
            LinkReading {
                pose: Isometry3::from_parts(Translation3::new(r[0], r[1], r[2]), q),
                centre_of_mass: v3(&r[7..10]),
                linear_velocity: v3(&r[10..13]),
                angular_velocity: v3(&r[13..16]),
            }
        })
        .collect();
    let joints = j.rows().into_iter().map(|row| [row[0], row[1]]).collect();
    Ok(EngineReadings { links, joints })
}

#[pymethods]
impl NativeDrive {
    /// `robot`'s controller and stage under the default scenario with `overrides` (JSON).
    #[new]
    fn new(robot_name: &str, overrides: &str) -> PyResult<Self> {
        no_panic(|| {
            let lab = robot(robot_name)?;
            let tree = scenario(lab, overrides)?;
            let (drive, timing) = lab.engine_drive(&tree).map_err(value_error)?;
            Ok(Self {
                lab,
                links: drive.stage.links(),
                joints: drive.stage.joints(),
                states: drive.states.len(),
                inputs: drive.inputs.len(),
                drive: Mutex::new(drive),
                timing,
                tree,
            })
        })
    }

    /// Starts over: a new controller and stage, as at construction.
    fn reset(&self) -> PyResult<()> {
        no_panic(|| {
            let (drive, _) = self.lab.engine_drive(&self.tree).map_err(value_error)?;
            *self.drive.lock().map_err(poisoned)? = drive;
            Ok(())
        })
    }

    /// `(dt, substeps, control period, duration)` of the scenario: the physics step, the
    /// engine steps per physics step, the control period the controller runs at (a whole
    /// number of physics steps) and the run length (s).
    #[getter]
    fn timing(&self) -> (f64, usize, f64, f64) {
        let t = &self.timing;
        (t.dt, t.substeps, t.control_dt(), t.duration)
    }

    /// The state's names and units, in order.
    #[getter]
    fn states(&self) -> PyResult<Vec<(&'static str, &'static str)>> {
        let d = self.drive.lock().map_err(poisoned)?;
        Ok(d.states.iter().map(|s| (s.name, s.unit)).collect())
    }

    /// The inputs' names and units, in order.
    #[getter]
    fn inputs(&self) -> PyResult<Vec<(&'static str, &'static str)>> {
        let d = self.drive.lock().map_err(poisoned)?;
        Ok(d.inputs.iter().map(|s| (s.name, s.unit)).collect())
    }

    /// The links the readings hold, in order.
    #[getter]
    fn links(&self) -> Vec<String> {
        self.links.clone()
    }

    /// The joints the readings hold, in order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.joints.clone()
    }

    /// The physics plant's start: `(links, joints)`, each link `(name, position, quaternion
    /// w x y z, centre of mass, its velocity, angular velocity)` and each joint `(name,
    /// position, velocity)`.
    #[allow(clippy::type_complexity)]
    fn start(&self) -> PyResult<(Vec<StartLink>, Vec<(String, f64, f64)>)> {
        let drive = self.drive.lock().map_err(poisoned)?;
        let links = drive
            .start
            .links
            .iter()
            .map(|(name, r)| {
                let p = r.pose.translation.vector;
                let q = r.pose.rotation.quaternion();
                let c = r.centre_of_mass;
                let v = r.linear_velocity;
                let w = r.angular_velocity;
                (
                    name.clone(),
                    [p.x, p.y, p.z],
                    [q.w, q.i, q.j, q.k],
                    [c.x, c.y, c.z],
                    [v.x, v.y, v.z],
                    [w.x, w.y, w.z],
                )
            })
            .collect();
        let joints = drive
            .start
            .joints
            .iter()
            .map(|(n, [q, v])| (n.clone(), *q, *v))
            .collect();
        Ok((links, joints))
    }

    /// The state vector the controller reads, from the engine's readings.
    fn state<'py>(
        &self,
        py: Python<'py>,
        links: PyReadonlyArray2<'py, f64>,
        joints: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let r = readings(&links, &joints, self.links.len(), self.joints.len())?;
        let x = no_panic(|| Ok(self.drive.lock().map_err(poisoned)?.stage.state(&r)))?;
        Ok(PyArray1::from_vec(py, x.iter().copied().collect()))
    }

    /// The controller at time `t` on `state`: the input, saturated as `run` saturates it,
    /// which the stage then holds.
    fn control<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        state: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut drive = self.drive.lock().map_err(poisoned)?;
        let x = vector("state", &state, self.states)?;
        // A NaN would pass the saturation and stay in the controller's memory (an
        // integrator, a filter), poisoning every later input until a reset.
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let name = drive.states.get(i).map_or("?", |s| s.name);
            return Err(PyValueError::new_err(format!(
                "state[{i}] (`{name}`) = {}: expected a finite number",
                x[i]
            )));
        }
        let u = no_panic(|| {
            let d = &mut *drive;
            let mut u = d.controller.control(t, &x);
            d.saturation.apply(&mut u);
            d.controller.applied(&u);
            d.stage.set_input(&u);
            Ok(u)
        })?;
        if u.len() != self.inputs {
            return Err(PyRuntimeError::new_err(format!(
                "the controller gave {} inputs, the robot has {}",
                u.len(),
                self.inputs
            )));
        }
        Ok(PyArray1::from_vec(py, u.iter().copied().collect()))
    }

    /// One physics step from time `t`: the actuator controls and the external wrenches.
    fn step<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        links: PyReadonlyArray2<'py, f64>,
        joints: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<StepOut<'py>> {
        let r = readings(&links, &joints, self.links.len(), self.joints.len())?;
        let cmd = no_panic(|| Ok(self.drive.lock().map_err(poisoned)?.stage.step(t, &r)))?;
        let wrenches = cmd
            .wrenches
            .into_iter()
            .map(|w| {
                (
                    w.link,
                    w.point == WrenchPoint::SubtreeCentreOfMass,
                    w.force,
                    w.torque,
                )
            })
            .collect();
        Ok((PyArray1::from_vec(py, cmd.controls), wrenches))
    }

    /// A fault the robot cannot go on from, if any.
    fn fault(&self) -> PyResult<Option<String>> {
        Ok(self.drive.lock().map_err(poisoned)?.stage.fault())
    }

    /// The scenario's robot as MJCF text (`twinlab export mjcf`).
    fn mjcf(&self) -> PyResult<String> {
        no_panic(|| self.lab.export_mjcf(&self.tree).map_err(value_error))
    }
}
