//! The analytic quadrotor (the RPG document §7.3.3) as a plant beside the Rapier one: the same
//! motor dynamics (eq. 6) and allocation with κ(f) (eqs. 1, 2, 5), the rigid-body model
//! (188–194, with rotor drag 8) integrated by RK4 for position, velocity and rates and by
//! the exact zero-order quaternion update (204) with the step's mid-point rates.

use super::plant::quat;
use super::powertrain::Powertrain;
use crate::twin::{LinkPoses, Plant, PoseFn};
use nalgebra::DVector;
use twinlab_control::rpg::mixer::MixerConfig;
use twinlab_models::integrate::rk4_step;
use twinlab_models::quadrotor::{integrate_quaternion, QuadrotorBody};

/// The model plant.
pub struct ModelQuadrotor {
    body: QuadrotorBody,
    mixer: MixerConfig,
    x: DVector<f64>,
    dt: f64,
    steps: u64,
    poses: PoseFn,
    power: Powertrain,
    /// Set when integration failed: the run stops with it at the next control tick.
    integration_fault: Option<String>,
}

impl ModelQuadrotor {
    /// A model from state `x0 = [p, v, q, ω]` with rotors at hover thrust.
    pub fn new(
        body: QuadrotorBody,
        mixer: MixerConfig,
        alpha: f64,
        x0: DVector<f64>,
        dt: f64,
        poses: PoseFn,
    ) -> Self {
        let hover = body.mass * body.gravity / 4.0;
        let x = if x0.len() == 13 { x0.push(0.0) } else { x0 };
        Self {
            body,
            mixer,
            x,
            dt,
            steps: 0,
            poses,
            power: Powertrain::new(alpha, dt, [hover; 4]),
            integration_fault: None,
        }
    }
}

impl ModelQuadrotor {
    /// Gives the model the same battery as the physics (voltage in the last state entry).
    /// The voltage starts at full charge unless the initial state gave one.
    pub fn with_battery(mut self, battery: super::config::BatterySection) -> Self {
        if self.x[13] <= 0.0 {
            self.x[13] = battery.full_voltage;
        }
        self.power = self.power.with_battery(battery, self.x[13]);
        self
    }

    /// Delays every command by `latency` seconds (0 for none), as the physics does.
    pub fn with_latency(mut self, latency: f64) -> Self {
        self.power = self.power.with_latency(latency);
        self
    }

    /// The motor thrusts now (N).
    pub fn thrusts(&self) -> [f64; 4] {
        self.power.thrusts()
    }

    /// Sets the motors' current thrusts (N), e.g. to match another plant's motor state.
    pub fn set_thrusts(&mut self, thrusts: [f64; 4]) {
        self.power.set_thrusts(thrusts);
    }
}

impl Plant for ModelQuadrotor {
    fn state(&self) -> DVector<f64> {
        self.x.clone()
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        self.power.send([u[0], u[1], u[2], u[3]]);
    }
    fn step(&mut self) {
        // Latency, first-order motors (eq. 6) and the battery, exactly as the physics has them.
        let produced = self.power.step();
        let (eta, c) = self.mixer.forward(&produced);
        let u = DVector::from_vec(vec![c, eta[0], eta[1], eta[2]]);
        let body_state = self.x.rows(0, 13).into_owned();
        // The clock advances whatever happens; a failed step is a fault, not a freeze.
        self.steps += 1;
        let next = match rk4_step(&self.body, &body_state, &u, self.dt) {
            Ok(next) => next,
            Err(e) => {
                self.integration_fault = Some(format!("model integration failed: {e}"));
                return;
            }
        };
        let mid = [
            0.5 * (self.x[10] + next[10]),
            0.5 * (self.x[11] + next[11]),
            0.5 * (self.x[12] + next[12]),
        ];
        let q = integrate_quaternion([self.x[6], self.x[7], self.x[8], self.x[9]], mid, self.dt);
        self.x = next.push(self.power.voltage());
        for (slot, v) in self.x.iter_mut().skip(6).zip(q) {
            *slot = v;
        }
    }
    fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }
    fn link_poses(&self) -> LinkPoses {
        (self.poses)(&self.x)
    }
    fn fault(&self) -> Option<String> {
        self.integration_fault
            .clone()
            .or_else(|| self.power.fault())
    }
}

/// The attitude of a state vector.
pub fn attitude(x: &DVector<f64>) -> nalgebra::UnitQuaternion<f64> {
    quat(x, 6)
}
