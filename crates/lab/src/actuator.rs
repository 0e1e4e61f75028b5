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
    /// Internal signals worth plotting (motor voltages, currents), name and value.
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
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
    use crate::twin::{ModelPlant, Plant};
    use twinlab_models::particle::Particle;

    /// A first-order motor `f += (c − f)·k` per step with a voltage that drains by the
    /// thrust drawn, empty below 0.
    struct Motor {
        command: f64,
        out: DVector<f64>,
        voltage: [f64; 1],
    }

    impl Actuator for Motor {
        fn command(&mut self, u: &DVector<f64>) {
            self.command = u[0];
        }
        fn step(&mut self, _x: &DVector<f64>) -> &DVector<f64> {
            self.out[0] += (self.command - self.out[0]) * 0.5;
            self.voltage[0] -= self.out[0].abs() * 0.1;
            &self.out
        }
        fn states(&self) -> &[f64] {
            &self.voltage
        }
        fn fault(&self) -> Option<String> {
            (self.voltage[0] < 0.0).then(|| "battery empty".to_string())
        }
    }

    fn motor() -> Motor {
        Motor {
            command: 0.0,
            out: DVector::zeros(1),
            voltage: [1.0],
        }
    }

    #[test]
    fn a_model_plant_with_drives_feels_the_actuator_output_and_reports_its_state() {
        // Unit mass, dt = 1: the motor gives 0.5 then 0.75 N, so v = 0.5, 1.25 by RK4 (exact
        // for a constant force over each step) and the voltage drops by 0.05 then 0.075.
        let mut plant = ModelPlant::driven(
            Particle::new(1.0).unwrap(),
            motor(),
            DVector::zeros(2),
            1.0,
            Box::new(|_| Vec::new()),
        );
        plant.set_input(&DVector::from_element(1, 1.0));
        plant.step();
        plant.step();
        let s = plant.state();
        assert_eq!(
            s.len(),
            3,
            "the model's two states, then the actuator's one"
        );
        assert!((s[1] - 1.25).abs() < 1e-12, "velocity {}", s[1]);
        assert!((s[2] - 0.875).abs() < 1e-12, "voltage {}", s[2]);
        assert_eq!(plant.time(), 2.0);
        assert!(plant.fault().is_none());
        // Driven on, the voltage crosses zero and the plant reports the actuator's fault.
        for _ in 0..20 {
            plant.step();
        }
        assert_eq!(plant.fault().as_deref(), Some("battery empty"));
    }

    #[test]
    fn a_failed_integration_step_is_a_fault_and_the_clock_goes_on() {
        // An actuator with two outputs on a one-input model: RK4 refuses every step.
        let mut plant = ModelPlant::driven(
            Particle::new(1.0).unwrap(),
            Direct::new(2),
            DVector::from_vec(vec![0.3, 0.0]),
            0.01,
            Box::new(|_| Vec::new()),
        );
        plant.step();
        plant.step();
        assert_eq!(plant.time(), 0.02, "both steps counted");
        assert_eq!(plant.state()[0], 0.3, "the state stays where it was");
        let fault = plant.fault().expect("a fault");
        assert!(
            fault.contains("model integration failed: input has 2 entries"),
            "{fault}"
        );
    }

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
