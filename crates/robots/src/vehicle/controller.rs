//! The vehicle's command profile.

use nalgebra::DVector;
use twinlab_control::Controller;

/// Speed ramp and constant steering: `u(t) = [v · min(1, t / ramp), φ]`.
#[derive(Clone, Debug)]
pub struct CommandProfile {
    /// Final speed (m/s).
    pub speed: f64,
    /// Steering angle (rad).
    pub steer: f64,
    /// Ramp time (s).
    pub ramp: f64,
}

impl Controller for CommandProfile {
    fn control(&mut self, t: f64, _x: &DVector<f64>) -> DVector<f64> {
        let k = if self.ramp > 0.0 {
            (t / self.ramp).min(1.0)
        } else {
            1.0
        };
        DVector::from_vec(vec![self.speed * k, self.steer])
    }
    fn name(&self) -> &str {
        "command profile"
    }
}
