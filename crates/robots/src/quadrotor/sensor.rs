//! The measured state the cascade reads: the true state plus seeded Gaussian noise on
//! position, velocity, attitude (a small random rotation) and body rates, delayed by whole
//! control ticks. Same seed, same noise: runs stay reproducible.

use super::state::quat;
use nalgebra::{DVector, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use twinlab_control::Controller;

/// The sidecar's `[sensor]` section: standard deviations and delay of the measurement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// Position noise σ per axis (m).
    pub position: f64,
    /// Velocity noise σ per axis (m/s).
    pub velocity: f64,
    /// Attitude noise σ per axis of the random rotation (rad).
    pub attitude: f64,
    /// Body-rate noise σ per axis (rad/s).
    pub rate: f64,
    /// Measurement delay (s), rounded to whole control periods.
    pub delay: f64,
}

impl Default for SensorSection {
    fn default() -> Self {
        Self {
            position: 0.0,
            velocity: 0.0,
            attitude: 0.0,
            rate: 0.0,
            delay: 0.0,
        }
    }
}

impl SensorSection {
    /// An error naming the first negative or non-finite value.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("sensor.position", self.position),
            ("sensor.velocity", self.velocity),
            ("sensor.attitude", self.attitude),
            ("sensor.rate", self.rate),
            ("sensor.delay", self.delay),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v}: expected a finite value >= 0"));
            }
        }
        Ok(())
    }

    /// Whether the measurement differs from the true state at all.
    pub fn is_ideal(&self) -> bool {
        self.position == 0.0
            && self.velocity == 0.0
            && self.attitude == 0.0
            && self.rate == 0.0
            && self.delay == 0.0
    }
}

/// A noisy, delayed measurement of the state `[p, v, q, ω, …]`.
#[derive(Clone, Debug)]
pub struct Sensor {
    spec: SensorSection,
    rng: ChaCha8Rng,
    ticks: usize,
    past: VecDeque<DVector<f64>>,
}

impl Sensor {
    /// A sensor read once per `control_period` (s), its noise drawn from `seed`.
    pub fn new(spec: SensorSection, control_period: f64, seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            ticks: (spec.delay / control_period).round() as usize,
            spec,
            past: VecDeque::new(),
        }
    }

    fn gaussian(&mut self, sigma: f64) -> Vector3<f64> {
        let mut draw = || -> f64 { StandardNormal.sample(&mut self.rng) };
        Vector3::new(draw(), draw(), draw()) * sigma
    }

    /// The measurement of true state `x` (one call per control tick).
    pub fn measure(&mut self, x: &DVector<f64>) -> DVector<f64> {
        self.past.push_back(x.clone());
        while self.past.len() > self.ticks + 1 {
            self.past.pop_front();
        }
        let mut m = self.past.front().cloned().unwrap_or_else(|| x.clone());
        let (dp, dv, da, dw) = (
            self.gaussian(self.spec.position),
            self.gaussian(self.spec.velocity),
            self.gaussian(self.spec.attitude),
            self.gaussian(self.spec.rate),
        );
        for i in 0..3 {
            m[i] += dp[i];
            m[3 + i] += dv[i];
            m[10 + i] += dw[i];
        }
        let q = quat(&m, 6) * UnitQuaternion::from_scaled_axis(da);
        let q = q.quaternion();
        m[6] = q.w;
        m[7] = q.i;
        m[8] = q.j;
        m[9] = q.k;
        m
    }
}

/// A controller that reads the state through a [`Sensor`].
pub struct Measured {
    /// The sensor.
    pub sensor: Sensor,
    /// The controller.
    pub inner: Box<dyn Controller>,
}

impl Controller for Measured {
    fn control(&mut self, t: f64, x: &DVector<f64>) -> DVector<f64> {
        let m = self.sensor.measure(x);
        self.inner.control(t, &m)
    }
    fn applied(&mut self, u: &DVector<f64>) {
        self.inner.applied(u)
    }
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        self.inner.telemetry()
    }
}

/// Wraps `controller` in `sensor` unless the sensor is ideal.
pub fn measured(
    controller: Box<dyn Controller>,
    spec: &SensorSection,
    control_period: f64,
    seed: u64,
) -> Box<dyn Controller> {
    if spec.is_ideal() {
        controller
    } else {
        Box::new(Measured {
            sensor: Sensor::new(spec.clone(), control_period, seed),
            inner: controller,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hover_state() -> DVector<f64> {
        let mut x = DVector::zeros(14);
        x[6] = 1.0;
        x[2] = 2.0;
        x
    }

    #[test]
    fn noise_has_the_configured_spread_and_the_seed_fixes_it() {
        let spec = SensorSection {
            position: 0.01,
            velocity: 0.02,
            attitude: 0.005,
            rate: 0.03,
            delay: 0.0,
        };
        let x = hover_state();
        let mut s = Sensor::new(spec.clone(), 0.005, 42);
        let n = 4000;
        let mut sums = [0.0f64; 4];
        for _ in 0..n {
            let m = s.measure(&x);
            let att = quat(&m, 6).scaled_axis();
            sums[0] += (0..3).map(|i| (m[i] - x[i]).powi(2)).sum::<f64>();
            sums[1] += (3..6).map(|i| m[i].powi(2)).sum::<f64>();
            sums[2] += att.norm_squared();
            sums[3] += (10..13).map(|i| m[i].powi(2)).sum::<f64>();
        }
        // Sample σ from 3n draws: relative standard error 1/√(2·3n) ≈ 0.6%; allow 4%.
        for (sum, sigma) in sums.iter().zip([0.01, 0.02, 0.005, 0.03]) {
            let est = (sum / (3 * n) as f64).sqrt();
            assert!((est / sigma - 1.0).abs() < 0.04, "σ {est} vs {sigma}");
        }
        let (mut a, mut b) = (
            Sensor::new(spec.clone(), 0.005, 42),
            Sensor::new(spec.clone(), 0.005, 42),
        );
        assert_eq!(a.measure(&x), b.measure(&x));
        let mut c = Sensor::new(spec, 0.005, 43);
        assert_ne!(a.measure(&x), c.measure(&x));
    }

    #[test]
    fn delay_returns_the_state_of_earlier_ticks() {
        let spec = SensorSection {
            delay: 0.015,
            ..Default::default()
        };
        let mut s = Sensor::new(spec, 0.005, 1);
        let mut outs = Vec::new();
        for k in 0..6 {
            let mut x = hover_state();
            x[0] = k as f64;
            outs.push(s.measure(&x)[0]);
        }
        assert_eq!(outs, vec![0.0, 0.0, 0.0, 0.0, 1.0, 2.0]);
        assert!(SensorSection {
            rate: -1.0,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .contains("sensor.rate = -1"));
    }
}
