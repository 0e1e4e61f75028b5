//! The cart-pole's PID alternative to LQR.

use nalgebra::DVector;
use twinlab_control::{Controller, Pid, PidGains};

/// Cascaded PID: an outer loop on cart position sets the pole-angle reference (the pole
/// must lean towards where the cart is to go), an inner loop on pole angle sets the force
/// (the cart is pushed under the pole: `F` grows with `θ − θ_ref`).
#[derive(Clone, Debug)]
pub struct CascadedPid {
    outer: Pid,
    inner: Pid,
    /// Cart position set-point (m).
    pub x_ref: f64,
    /// The pole-angle reference of the last update (rad), for plots.
    pub theta_ref: f64,
}

impl CascadedPid {
    /// A cascade at period `dt`: `outer` maps `x_ref − p` to `θ_ref` (its limits bound the
    /// lean), `inner` maps `θ − θ_ref` to force (its limits are the force limit).
    pub fn new(outer: PidGains, inner: PidGains, dt: f64) -> Self {
        Self {
            outer: Pid::new(outer, dt),
            inner: Pid::new(inner, dt),
            x_ref: 0.0,
            theta_ref: 0.0,
        }
    }
}

impl Controller for CascadedPid {
    fn control(&mut self, _t: f64, x: &DVector<f64>) -> DVector<f64> {
        self.theta_ref = self.outer.update(self.x_ref - x[0]);
        DVector::from_element(1, self.inner.update(x[1] - self.theta_ref))
    }
    fn name(&self) -> &str {
        "cascaded PID"
    }
}
