//! The RPG cascade as one controller: reference inputs (flatness) → position control →
//! attitude control → body-rate LQR → iterative mixer with prioritised saturation.

use super::plant::quat;
use nalgebra::{DVector, Matrix3, Vector3};
use twinlab_control::rpg::attitude::{feedback_rates, AttitudeGains};
use twinlab_control::rpg::body_rate::{BodyRateController, BodyRateWeights};
use twinlab_control::rpg::flatness::{reference_inputs, Drag, FlatState};
use twinlab_control::rpg::mixer::{MixerConfig, MixerOutput};
use twinlab_control::rpg::position::{position_control, PositionGains};
use twinlab_control::{Controller, RiccatiError};

/// Gains of the whole cascade.
#[derive(Clone, Copy, Debug)]
pub struct CascadeGains {
    /// Position controller.
    pub position: PositionGains,
    /// Attitude controller.
    pub attitude: AttitudeGains,
    /// Body-rate LQR weights.
    pub body_rate: BodyRateWeights,
}

impl Default for CascadeGains {
    fn default() -> Self {
        Self {
            position: PositionGains::default(),
            attitude: AttitudeGains { krp: 12.0, ky: 5.0 },
            body_rate: BodyRateWeights {
                rate_xy: 0.02,
                rate_z: 0.005,
                torque_xy: 1e-4,
                torque_z: 1e-4,
            },
        }
    }
}

/// A hover reference (position and heading); trajectories come next.
#[derive(Clone, Copy, Debug)]
pub struct HoverReference {
    /// Position (m).
    pub position: Vector3<f64>,
    /// Heading ψ (rad).
    pub heading: f64,
}

/// The cascade controller: state `[p, v, q, ω]` in, rotor thrusts out.
pub struct Cascade {
    /// The reference.
    pub reference: HoverReference,
    gains: CascadeGains,
    body_rate: BodyRateController,
    mixer: MixerConfig,
    drag: Option<Drag>,
    gravity: f64,
    alpha: f64,
    dt: f64,
    estimate: [f64; 4],
    /// The last mixer output (thrusts and saturation flags).
    pub last: Option<MixerOutput>,
}

impl Cascade {
    /// Designs the body-rate LQR from the inertia and motor time constant.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        reference: HoverReference,
        gains: CascadeGains,
        inertia: Matrix3<f64>,
        alpha_mot: f64,
        mixer: MixerConfig,
        drag: Option<Drag>,
        gravity: f64,
        dt: f64,
    ) -> Result<Self, RiccatiError> {
        let body_rate = BodyRateController::design(inertia, alpha_mot, &gains.body_rate)?;
        let hover = mixer.mass * gravity / 4.0;
        Ok(Self {
            reference,
            gains,
            body_rate,
            mixer,
            drag,
            gravity,
            alpha: alpha_mot,
            dt,
            estimate: [hover; 4],
            last: None,
        })
    }

    /// The designed body-rate controller.
    pub fn body_rate(&self) -> &BodyRateController {
        &self.body_rate
    }
}

impl Controller for Cascade {
    fn control(&mut self, _t: f64, x: &DVector<f64>) -> DVector<f64> {
        let p = Vector3::new(x[0], x[1], x[2]);
        let v = Vector3::new(x[3], x[4], x[5]);
        let q = quat(x, 6);
        let w = Vector3::new(x[10], x[11], x[12]);
        let r = q.to_rotation_matrix().into_inner();
        let flat = FlatState {
            v: Vector3::zeros(),
            a: Vector3::zeros(),
            j: Vector3::zeros(),
            s: Vector3::zeros(),
            heading: [self.reference.heading, 0.0, 0.0],
        };
        let drag = self.drag.unwrap_or_default();
        let re = reference_inputs(&flat, &drag, self.gravity, &r);
        let zero = Vector3::zeros();
        let cmd = position_control(
            &p,
            &v,
            &r,
            &w,
            &self.reference.position,
            &zero,
            &zero,
            self.reference.heading,
            &re,
            self.drag.as_ref(),
            &self.gains.position,
            self.gravity,
        );
        let q_des = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(cmd.rotation),
        );
        let w_fb = feedback_rates(&q, &q_des, &self.gains.attitude);
        let (eta_est, _) = self.mixer.forward(&self.estimate);
        let eta = self.body_rate.torque(
            &cmd.body_rates,
            &w_fb,
            &w,
            &Vector3::from(eta_est),
            &cmd.angular_acceleration,
        );
        let out = self.mixer.mix(&[eta.x, eta.y, eta.z], cmd.collective_cmd);
        // The controller's own motor model predicts the thrusts (eq. 6) for the torque estimate.
        let k = 1.0 - (-self.dt / self.alpha).exp();
        for i in 0..4 {
            self.estimate[i] += (out.thrusts[i] - self.estimate[i]) * k;
        }
        self.last = Some(out);
        DVector::from_row_slice(&out.thrusts)
    }
    fn name(&self) -> &str {
        "RPG cascade"
    }
}
