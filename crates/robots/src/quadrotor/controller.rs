//! The RPG cascade as one controller: reference inputs (flatness) → position control →
//! attitude control → body-rate LQR → iterative mixer with prioritised saturation.

use super::model::{hovering, QuadrotorModel};
use super::params::BatterySection;
use super::state::quat;
use super::trajectory::{FlatPoint, Mission, Segment};
use nalgebra::{DVector, Matrix3, Vector3};
use twinlab_control::rpg::attitude::{feedback_rates, AttitudeGains};
use twinlab_control::rpg::body_rate::{BodyRateController, BodyRateWeights};
use twinlab_control::rpg::flatness::{reference_inputs, Drag};
use twinlab_control::rpg::mixer::{MixerConfig, MixerOutput};
use twinlab_control::rpg::position::{position_control, PositionGains};
use twinlab_control::{Controller, RiccatiError};
use twinlab_lab::twin::Plant;
use twinlab_models::quadrotor::QuadrotorBody;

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

/// A hover reference: a mission of one hover segment at `at`.
pub fn hover(at: Vector3<f64>) -> Mission {
    Mission(vec![Segment::Hover {
        at,
        duration: f64::INFINITY,
    }])
}

/// The cascade controller: state `[p, v, q, ω]` in, rotor thrusts out.
pub struct Cascade {
    /// The reference trajectory.
    pub reference: Mission,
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
    /// The last reference point and desired attitude.
    pub last_reference: Option<(FlatPoint, Matrix3<f64>)>,
    /// The last distance from the reference the cascade saw, |p − p_ref| (m).
    pub last_position_error: f64,
    /// Battery voltage compensation (eq. 65), when on.
    pub battery: Option<BatterySection>,
    /// Latency compensation, when on.
    pub predictor: Option<Predictor>,
}

/// A state predictor for a known command latency: the analytic model run forward over the
/// latency with the commands already sent.
pub struct Predictor {
    body: QuadrotorBody,
    /// Control ticks of latency.
    ticks: usize,
    /// Integration step of the prediction (s).
    step: f64,
    pending: std::collections::VecDeque<[f64; 4]>,
    motors: [f64; 4],
}

impl Predictor {
    /// A predictor for `latency` seconds with control period `dt`, integrating `body` at
    /// `step`; rotors start at hover thrust.
    pub fn new(body: QuadrotorBody, latency: f64, dt: f64, step: f64) -> Self {
        let hover = body.mass * body.gravity / 4.0;
        Self {
            body,
            ticks: (latency / dt).round() as usize,
            step,
            pending: Default::default(),
            motors: [hover; 4],
        }
    }
}

impl Cascade {
    /// Designs the body-rate LQR from the inertia and motor time constant. `drag: None`
    /// turns the rotor-drag compensation off (the feed-forward then assumes D = 0, k_h = 0).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        reference: Mission,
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
            last_reference: None,
            last_position_error: f64::NAN,
            battery: None,
            predictor: None,
        })
    }

    /// The designed body-rate controller.
    pub fn body_rate(&self) -> &BodyRateController {
        &self.body_rate
    }
}

impl Controller for Cascade {
    fn control(&mut self, t_now: f64, x_meas: &DVector<f64>) -> DVector<f64> {
        // With a state predictor, control the state the commands computed now will meet:
        // `latency` ahead, after the commands still in flight (§4.3's TODO).
        let (x, t, motors) = match &mut self.predictor {
            Some(pr) => {
                // The motors now: the command issued `n` ticks ago took effect one tick ago.
                let k = 1.0 - (-self.dt / self.alpha).exp();
                // (No command in flight when the latency rounds to zero ticks.)
                if let Some(&effective) =
                    pr.pending.front().filter(|_| pr.pending.len() == pr.ticks)
                {
                    for (m, e) in pr.motors.iter_mut().zip(effective) {
                        *m += (e - *m) * k;
                    }
                }
                let mut m = hovering(
                    pr.body,
                    self.mixer,
                    self.alpha,
                    x_meas.rows(0, 13).into_owned(),
                    pr.step,
                    Box::new(|_| Vec::new()),
                );
                m.set_thrusts(pr.motors);
                let per_tick = (self.dt / pr.step).round() as usize;
                let skip = usize::from(pr.ticks > 0 && pr.pending.len() == pr.ticks);
                for c in pr.pending.iter().skip(skip) {
                    m.set_input(&DVector::from_row_slice(c));
                    for _ in 0..per_tick {
                        m.step();
                    }
                }
                let mut x = m.state();
                if let Some(v) = x_meas.get(13) {
                    x[13] = *v;
                }
                let ahead = (pr.pending.len() - skip) as f64 * self.dt;
                (x, t_now + ahead, Some(m.thrusts()))
            }
            None => (x_meas.clone(), t_now, None),
        };
        let x = &x;
        let p = Vector3::new(x[0], x[1], x[2]);
        let v = Vector3::new(x[3], x[4], x[5]);
        let q = quat(x, 6);
        let w = Vector3::new(x[10], x[11], x[12]);
        let r = q.to_rotation_matrix().into_inner();
        let reference = self.reference.sample(t);
        let flat = reference.flat;
        let drag = self.drag.unwrap_or_default();
        let re = reference_inputs(&flat, &drag, self.gravity, &r);
        let cmd = position_control(
            &p,
            &v,
            &r,
            &w,
            &reference.p,
            &flat.v,
            &flat.a,
            flat.heading[0],
            &re,
            self.drag.as_ref(),
            &self.gains.position,
            self.gravity,
        );
        self.last_position_error = (p - reference.p).norm();
        self.last_reference = Some((reference, cmd.rotation));
        let q_des = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(cmd.rotation),
        );
        let w_fb = feedback_rates(&q, &q_des, &self.gains.attitude);
        self.lower_loops(
            x,
            &cmd.body_rates,
            &w_fb,
            &cmd.angular_acceleration,
            cmd.collective_cmd,
            motors,
        )
    }
    fn name(&self) -> &str {
        "RPG cascade"
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        let mut out = Vec::new();
        if let Some((r, rot)) = &self.last_reference {
            out.extend([("ref_x", r.p.x), ("ref_y", r.p.y), ("ref_z", r.p.z)]);
            out.push(("position_error", self.last_position_error));
            let (roll, pitch, yaw) =
                nalgebra::Rotation3::from_matrix_unchecked(*rot).euler_angles();
            out.extend([("roll_des", roll), ("pitch_des", pitch), ("yaw_des", yaw)]);
        }
        if let Some(m) = &self.last {
            let flag = |b: bool| if b { 1.0 } else { 0.0 };
            out.extend([
                ("yaw_saturated", flag(m.yaw_saturated)),
                ("thrust_saturated", flag(m.thrust_saturated)),
                ("clipped", flag(m.clipped)),
            ]);
        }
        out
    }
}

impl Cascade {
    /// The cascade's two lowest stages for the state `x`: the body-rate LQR (63) towards
    /// `w_des + w_fb` with feed-forward `wdot_des`, then the mixer for `collective`, the
    /// controller's motor model updated, the battery compensation applied. Returns the
    /// rotor thrust commands. `motors` is the predicted thrust where a predictor runs.
    fn lower_loops(
        &mut self,
        x: &DVector<f64>,
        w_des: &Vector3<f64>,
        w_fb: &Vector3<f64>,
        wdot_des: &Vector3<f64>,
        collective: f64,
        motors: Option<[f64; 4]>,
    ) -> DVector<f64> {
        let w = Vector3::new(x[10], x[11], x[12]);
        let (eta_est, _) = self.mixer.forward(&motors.unwrap_or(self.estimate));
        let eta = self
            .body_rate
            .torque(w_des, w_fb, &w, &Vector3::from(eta_est), wdot_des);
        let out = self.mixer.mix(&[eta.x, eta.y, eta.z], collective);
        // The controller's own motor model predicts the thrusts (eq. 6) for the torque estimate.
        let k = 1.0 - (-self.dt / self.alpha).exp();
        for i in 0..4 {
            self.estimate[i] += (out.thrusts[i] - self.estimate[i]) * k;
        }
        self.last = Some(out);
        if let Some(pr) = &mut self.predictor {
            pr.pending.push_back(out.thrusts);
            while pr.pending.len() > pr.ticks {
                pr.pending.pop_front();
            }
        }
        // Eq. 65 applied per rotor: command r(v_bat)·f so that the battery-scaled thrust is f,
        // within what the motors can be commanded.
        let ratio = match (&self.battery, x.get(13)) {
            (Some(b), Some(&v)) if v > 0.0 => b.ratio_at(v),
            _ => 1.0,
        };
        let f_max = self.mixer.thrust_limits[1];
        DVector::from_iterator(4, out.thrusts.iter().map(|f| (f * ratio).min(f_max)))
    }

    /// The rotor thrust commands that fly the mass-normalised collective thrust
    /// `collective` (m/s²) and body
    /// rates `w_des` (rad/s) from state `x`: the cascade below its attitude loop (the
    /// body-rate LQR and the mixer), for a caller that flies the rates itself.
    pub fn rate_command(
        &mut self,
        x: &DVector<f64>,
        collective: f64,
        w_des: [f64; 3],
    ) -> DVector<f64> {
        let zero = Vector3::zeros();
        self.lower_loops(x, &Vector3::from(w_des), &zero, &zero, collective, None)
    }
}
