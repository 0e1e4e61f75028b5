//! Actuators as a stage of their own: what stands between a controller's command and the
//! input a plant feels (motors and their speed loops, command latency, a battery).
//!
//! One actuator serves the physics plant and the model plants alike, so a model plant with
//! drives is an analytic model plus an actuator ([`crate::twin::ModelPlant::driven`]), with
//! the one clock and the one fault path every model plant has.

use nalgebra::DVector;

/// An actuator stage.
pub trait Actuator: Send {
    /// Takes the controller's command, held until the next one.
    fn command(&mut self, u: &DVector<f64>);
    /// Advances one physics step with the plant in state `x` (for loops that measure the
    /// plant) and returns the input the plant feels over that step.
    fn step(&mut self, x: &DVector<f64>) -> &DVector<f64>;
    /// The actuator's own states, reported after the plant's (a battery's voltage); none
    /// by default.
    fn states(&self) -> &[f64] {
        &[]
    }
    /// Why the actuator can no longer drive the plant (a battery below its cutoff).
    fn fault(&self) -> Option<String> {
        None
    }
}

/// No actuator: the plant feels the command as it is, held over the step.
pub struct Direct {
    u: DVector<f64>,
}

impl Direct {
    /// A direct drive of `inputs` inputs, starting at zero.
    pub fn new(inputs: usize) -> Self {
        Self {
            u: DVector::zeros(inputs),
        }
    }
}

impl Actuator for Direct {
    fn command(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }
    fn step(&mut self, _x: &DVector<f64>) -> &DVector<f64> {
        &self.u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_holds_the_last_command() {
        let mut d = Direct::new(2);
        let x = DVector::zeros(1);
        assert_eq!(d.step(&x).as_slice(), &[0.0, 0.0]);
        d.command(&DVector::from_vec(vec![1.5, -2.0]));
        assert_eq!(d.step(&x).as_slice(), &[1.5, -2.0]);
        assert_eq!(
            d.step(&x).as_slice(),
            &[1.5, -2.0],
            "held over the next step"
        );
        assert!(d.states().is_empty() && d.fault().is_none());
    }
}
