//! A robot's fixed-step timing: the one source of the physics step, the control and
//! recording periods and the duration, for the plants, the twin loop and environments.

use crate::scenario::{check_timing, ScenarioError};
use serde::Serialize;

/// A robot's fixed-step timing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Physics step (s).
    pub dt: f64,
    /// Solver substeps per physics step.
    pub substeps: usize,
    /// Controller period (s), a whole multiple of `dt`.
    pub control_period: f64,
    /// Recording period (s), a whole multiple of `control_period`.
    pub record_period: f64,
    /// Simulated duration (s).
    pub duration: f64,
}

impl Timing {
    /// A timing: physics step, substeps, control and record periods, duration.
    pub const fn new(
        dt: f64,
        substeps: usize,
        control_period: f64,
        record_period: f64,
        duration: f64,
    ) -> Self {
        Self {
            dt,
            substeps,
            control_period,
            record_period,
            duration,
        }
    }
    /// Physics steps per control tick.
    pub fn physics_steps_per_control(&self) -> usize {
        ((self.control_period / self.dt).round() as usize).max(1)
    }
    /// The control period as the twin runs it: a whole number of physics steps.
    pub fn control_dt(&self) -> f64 {
        self.dt * self.physics_steps_per_control() as f64
    }
    /// Control ticks per recorded sample.
    pub fn control_ticks_per_record(&self) -> usize {
        ((self.record_period / self.control_period).round() as usize).max(1)
    }
    /// Control ticks over the duration (the run has one sample more: the start).
    pub fn control_ticks(&self) -> usize {
        (self.duration / self.control_dt()).round() as usize
    }
    /// The same timing over another duration.
    pub fn with_duration(self, duration: f64) -> Self {
        Self { duration, ..self }
    }
    /// The range checks of [`check_timing`], naming the scenario key at fault.
    pub fn check(&self) -> Result<(), ScenarioError> {
        check_timing(
            self.duration,
            self.dt,
            self.substeps,
            self.control_period,
            self.record_period,
        )
    }
}

/// The [`Timing`] of a scenario that has the five keys `dt`, `substeps`, `control_period`,
/// `record_period` and `duration` under those names: `scenario_timing!(self.scenario)`.
#[macro_export]
macro_rules! scenario_timing {
    ($s:expr) => {{
        let s = &$s;
        $crate::timing::Timing::new(
            s.dt,
            s.substeps,
            s.control_period,
            s.record_period,
            s.duration,
        )
    }};
}
