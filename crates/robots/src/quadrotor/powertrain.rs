//! The rotors' drive shared by the physics and the model plant: command latency, first-order
//! motor dynamics (eq. 6, exact per step), and the battery that scales what the motors
//! produce and sags with the thrust drawn (the effect eq. 65 compensates).

use super::delay::CommandDelay;
use super::params::BatterySection;

/// Latency → motors → battery.
#[derive(Clone, Debug)]
pub struct Powertrain {
    alpha: f64,
    dt: f64,
    thrusts: [f64; 4],
    command: [f64; 4],
    delay: Option<CommandDelay>,
    battery: Option<BatterySection>,
    voltage: f64,
    limits: [f64; 2],
}

impl Powertrain {
    /// Motors with time constant `alpha` at step `dt`, running at `initial` thrusts.
    pub fn new(alpha: f64, dt: f64, initial: [f64; 4]) -> Self {
        Self {
            alpha,
            dt,
            thrusts: initial,
            command: initial,
            delay: None,
            battery: None,
            voltage: 0.0,
            limits: [f64::NEG_INFINITY, f64::INFINITY],
        }
    }

    /// Holds every command within the rotors' thrust range `[f_min, f_max]` (N): a rotor
    /// idles at `f_min` and cannot push beyond `f_max`, whatever it is sent (the MJCF
    /// export's `ctrlrange` is the same range).
    pub fn with_thrust_limits(mut self, limits: [f64; 2]) -> Self {
        self.limits = limits;
        self
    }

    /// Adds a battery at `voltage` (V).
    pub fn with_battery(mut self, battery: BatterySection, voltage: f64) -> Self {
        self.battery = Some(battery);
        self.voltage = voltage;
        self
    }

    /// Delays every command by `latency` seconds (0 for none).
    pub fn with_latency(mut self, latency: f64) -> Self {
        self.delay = (latency > 0.0).then(|| CommandDelay::new(latency, self.dt, self.command));
        self
    }

    /// Sends rotor commands (N), held within the thrust limits.
    pub fn send(&mut self, command: [f64; 4]) {
        let [lo, hi] = self.limits;
        let command = command.map(|c| c.clamp(lo, hi));
        match &mut self.delay {
            Some(d) => d.send(command),
            None => self.command = command,
        }
    }

    /// Advances one step; returns the thrusts the rotors produce during it (N).
    pub fn step(&mut self) -> [f64; 4] {
        if let Some(d) = &mut self.delay {
            self.command = d.tick();
        }
        let k = 1.0 - (-self.dt / self.alpha).exp();
        for (f, c) in self.thrusts.iter_mut().zip(self.command) {
            *f += (c - *f) * k;
        }
        let ratio = self
            .battery
            .as_ref()
            .map(|b| b.ratio_at(self.voltage))
            .unwrap_or(1.0);
        let produced = self.thrusts.map(|f| f / ratio);
        if let Some(b) = self.battery.as_ref().filter(|b| b.enabled) {
            self.voltage -= b.drain * produced.iter().sum::<f64>() * self.dt;
        }
        produced
    }

    /// The motor thrusts now (N), before the battery scaling.
    pub fn thrusts(&self) -> [f64; 4] {
        self.thrusts
    }

    /// Sets the motor state (N), e.g. to match another plant's.
    pub fn set_thrusts(&mut self, thrusts: [f64; 4]) {
        self.thrusts = thrusts;
        self.command = thrusts;
    }

    /// "battery empty" once a draining battery is below its cutoff voltage.
    pub fn fault(&self) -> Option<String> {
        self.battery
            .as_ref()
            .filter(|b| b.enabled && self.voltage < b.cutoff_voltage)
            .map(|b| {
                format!(
                    "battery empty: voltage {:.6} V < cutoff {:.2} V",
                    self.voltage, b.cutoff_voltage
                )
            })
    }

    /// Sets the battery's measured voltage (V), for a replay started from a logged state.
    pub fn set_voltage(&mut self, voltage: f64) {
        self.voltage = voltage;
    }

    /// Battery voltage (V); 0 without a battery.
    pub fn voltage(&self) -> f64 {
        self.voltage
    }
}
