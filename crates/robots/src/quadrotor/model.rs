//! The analytic quadrotor (seed 002 §7.3.3) as a plant beside the Rapier one: the same
//! motor dynamics (eq. 6) and allocation with κ(f) (eqs. 1, 2, 5), the rigid-body model
//! (188–194, with rotor drag 8) integrated by RK4 for position, velocity and rates and by
//! the exact zero-order quaternion update (204) with the step's mid-point rates.

use super::plant::quat;
use crate::twin::{LinkPoses, Plant, PoseFn};
use nalgebra::DVector;
use twinlab_control::rpg::mixer::MixerConfig;
use twinlab_models::integrate::rk4_step;
use twinlab_models::quadrotor::{integrate_quaternion, QuadrotorBody};

/// The model plant.
pub struct ModelQuadrotor {
    body: QuadrotorBody,
    mixer: MixerConfig,
    alpha: f64,
    x: DVector<f64>,
    thrusts: [f64; 4],
    command: [f64; 4],
    dt: f64,
    steps: u64,
    poses: PoseFn,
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
        Self {
            body,
            mixer,
            alpha,
            x: x0,
            thrusts: [hover; 4],
            command: [hover; 4],
            dt,
            steps: 0,
            poses,
        }
    }
}

impl ModelQuadrotor {
    /// Sets the motors' current thrusts (N), e.g. to match another plant's motor state.
    pub fn set_thrusts(&mut self, thrusts: [f64; 4]) {
        self.thrusts = thrusts;
        self.command = thrusts;
    }
}

impl Plant for ModelQuadrotor {
    fn state(&self) -> DVector<f64> {
        self.x.clone()
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        for i in 0..4 {
            self.command[i] = u[i];
        }
    }
    fn step(&mut self) {
        let k = 1.0 - (-self.dt / self.alpha).exp();
        for i in 0..4 {
            self.thrusts[i] += (self.command[i] - self.thrusts[i]) * k;
        }
        let (eta, c) = self.mixer.forward(&self.thrusts);
        let u = DVector::from_vec(vec![c, eta[0], eta[1], eta[2]]);
        let Ok(next) = rk4_step(&self.body, &self.x, &u, self.dt) else {
            return;
        };
        let mid = [
            0.5 * (self.x[10] + next[10]),
            0.5 * (self.x[11] + next[11]),
            0.5 * (self.x[12] + next[12]),
        ];
        let q = integrate_quaternion([self.x[6], self.x[7], self.x[8], self.x[9]], mid, self.dt);
        self.x = next;
        for (slot, v) in self.x.iter_mut().skip(6).zip(q) {
            *slot = v;
        }
        self.steps += 1;
    }
    fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }
    fn link_poses(&self) -> LinkPoses {
        (self.poses)(&self.x)
    }
}

/// The attitude of a state vector.
pub fn attitude(x: &DVector<f64>) -> nalgebra::UnitQuaternion<f64> {
    quat(x, 6)
}
