//! A DC gearmotor: voltage → current through the armature's resistance and inductance
//! against the back-EMF, → torque through the gear. The current obeys
//! `L di/dt = V − R i − k_e N ω` (ω the wheel speed); over one step with V and ω held it is
//! integrated exactly (the electrical time constant L/R is shorter than a physics step),
//! and the torque of the step is the step's mean current times `η N k_t`. The two constants
//! are one (`motor_constant`) unless the parameter file gives `back_emf_constant`.

use super::params::MotorSection;

/// One motor's electrical state.
#[derive(Clone, Debug)]
pub struct DcMotor {
    spec: MotorSection,
    current: f64,
    voltage: f64,
}

/// What a motor did over a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorStep {
    /// Mean current (A).
    pub current: f64,
    /// Torque on the wheel (N·m).
    pub torque: f64,
}

impl DcMotor {
    /// A motor at rest.
    pub fn new(spec: MotorSection) -> Self {
        Self {
            spec,
            current: 0.0,
            voltage: 0.0,
        }
    }

    /// Sets the terminal voltage, clamped to the supply (V).
    pub fn set_voltage(&mut self, v: f64) {
        let s = self.spec.supply_voltage;
        self.voltage = if v.is_finite() { v.clamp(-s, s) } else { 0.0 };
    }

    /// The terminal voltage (V).
    pub fn voltage(&self) -> f64 {
        self.voltage
    }

    /// The current at the end of the last step (A).
    pub fn current(&self) -> f64 {
        self.current
    }

    /// The back-EMF constant k_e at the motor shaft (V·s/rad).
    pub fn back_emf_constant(&self) -> f64 {
        self.spec
            .back_emf_constant
            .unwrap_or(self.spec.motor_constant)
    }

    /// The steady current at voltage `v` and wheel speed `w`: `(v − k_e N w) / R`.
    pub fn steady_current(&self, v: f64, wheel_speed: f64) -> f64 {
        let m = &self.spec;
        (v - self.back_emf_constant() * m.gear_ratio * wheel_speed) / m.resistance
    }

    /// Sets the current to its steady value at the terminal voltage and `wheel_speed`
    /// (rad/s): the motor as it is after running a while at both (the electrical time
    /// constant `L / R` is well below a physics step).
    pub fn settle(&mut self, wheel_speed: f64) {
        self.current = self.steady_current(self.voltage, wheel_speed);
    }

    /// Torque per ampere at the wheel, `η N k_t` (N·m/A).
    pub fn torque_constant(&self) -> f64 {
        let m = &self.spec;
        m.gear_efficiency * m.gear_ratio * m.motor_constant
    }

    /// Advances `dt` at wheel speed `wheel_speed` (rad/s).
    pub fn step(&mut self, wheel_speed: f64, dt: f64) -> MotorStep {
        let m = &self.spec;
        let target = self.steady_current(self.voltage, wheel_speed);
        let rate = m.resistance / m.inductance;
        let decay = (-rate * dt).exp();
        let mean = target + (self.current - target) * (1.0 - decay) / (rate * dt);
        self.current = target + (self.current - target) * decay;
        MotorStep {
            current: mean,
            torque: self.torque_constant() * mean,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> MotorSection {
        MotorSection {
            resistance: 2.0,
            inductance: 1e-3,
            motor_constant: 0.01,
            back_emf_constant: None,
            gear_ratio: 30.0,
            gear_efficiency: 0.5,
            rotor_inertia: 1e-6,
            supply_voltage: 12.0,
            encoder_cpr: 0.0,
        }
    }

    #[test]
    fn the_exact_step_matches_fine_explicit_integration() {
        let mut exact = DcMotor::new(spec());
        exact.set_voltage(6.0);
        let (dt, w) = (2e-3, 5.0);
        let s = exact.step(w, dt);
        // Explicit Euler at dt/10000 of L di/dt = V − R i − kNω, and the mean current.
        let (mut i, mut sum) = (0.0f64, 0.0f64);
        let h = dt / 10_000.0;
        for _ in 0..10_000 {
            sum += i * h;
            i += h * (6.0 - 2.0 * i - 0.01 * 30.0 * w) / 1e-3;
        }
        assert!(
            (exact.current() - i).abs() < 1e-3 * i.abs(),
            "{} vs {i}",
            exact.current()
        );
        assert!((s.current - sum / dt).abs() < 1e-3 * s.current.abs());
        assert!((s.torque - 0.5 * 30.0 * 0.01 * s.current).abs() < 1e-15);
        // The supply limits the voltage.
        exact.set_voltage(40.0);
        assert_eq!(exact.voltage(), 12.0);
    }
}
