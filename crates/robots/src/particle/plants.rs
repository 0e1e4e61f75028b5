//! The particle's closed form as a plant: the exact continuous-time solution, sampled at
//! the physics step, so that it runs, is recorded and is tabulated beside the physics and
//! the model.

use nalgebra::{DVector, Isometry3};
use twinlab_lab::twin::Plant;

/// The closed form `[p, v](t)` of a particle experiment, advanced one physics step at a
/// time; its input is ignored (the closed form has its own continuous input law).
pub struct ClosedFormPlant {
    state_at: Box<dyn Fn(f64) -> [f64; 2] + Send>,
    dt: f64,
    steps: u64,
}

impl ClosedFormPlant {
    /// The closed form `state_at(t)`, stepped by `dt`.
    pub fn new(state_at: Box<dyn Fn(f64) -> [f64; 2] + Send>, dt: f64) -> Self {
        Self {
            state_at,
            dt,
            steps: 0,
        }
    }
}

impl Plant for ClosedFormPlant {
    fn state(&self) -> DVector<f64> {
        DVector::from_row_slice(&(self.state_at)(self.time()))
    }
    fn set_input(&mut self, _u: &DVector<f64>) {}
    fn step(&mut self) {
        self.steps += 1;
    }
    fn step_size(&self) -> f64 {
        self.dt
    }
    fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }
    fn link_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        Vec::new()
    }
}
