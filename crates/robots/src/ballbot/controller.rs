//! The ballbot's controller, the thesis's chain (the thesis ch. 4): an LQ gain per plane on
//! `[θ, θ̇, x − x_ref, ẋ − ẋ_ref]` gives the reference acceleration `a_ref`; its integral
//! plus the path's velocity is the ball's velocity reference; the kinematics (3.29–3.35)
//! turn that and the yaw loop's spin into wheel-speed references for the motor drivers'
//! speed PIDs. Output `[ω_ref,1, ω_ref,2, ω_ref,3, a1_ref, a2_ref]`: the physics uses the
//! wheel speeds, the planar model the accelerations.
//!
//! Designs ([`Design`]): the thesis's model with its constants (gain 23.0 on the tilt),
//! the same model with the URDF's constants, and the planar model whose input is the
//! ball's acceleration itself (what speed-controlled wheels actuate).

use super::kinematics::OmniKinematics;
use super::path::PathReference;
use nalgebra::{DMatrix, DVector, Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use twinlab_control::{Controller, LqrDesign, RiccatiError};
use twinlab_models::ballbot::PlanarBallbot;
use twinlab_models::Linearization;

/// Which planar model the LQ gain is designed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// (3.8)–(3.9) with the thesis's constants (m_c 0.2, m_p 3.5, L 0.5).
    Thesis,
    /// (3.8)–(3.9) with the URDF's masses and COM height.
    Urdf,
    /// The pendulum on a ball whose acceleration is the input: `L θ̈ = g θ + a`, `ẍ = a`
    /// (thesis sign of θ), URDF COM height.
    Kinematic,
}

/// How `a_ref` becomes the ball's acceleration command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceMode {
    /// The ball is commanded to accelerate at `a_ref`.
    Direct,
    /// The ball is commanded to accelerate as the thesis's model says it would under the
    /// force `(m_p + m_c) a_ref` at the measured tilt (3.8–3.9 solved for ẍ).
    Model,
}

/// The thesis's weights (§5.2.1) per plane: `Q = diag(250, 1, 50, 1)`, `R = 20`.
pub const THESIS_Q: [f64; 4] = [250.0, 1.0, 50.0, 1.0];
/// The thesis's input weight.
pub const THESIS_R: f64 = 20.0;

/// The acceleration-input planar model at COM height `l`.
pub fn kinematic_linearization(l: f64, g: f64) -> Linearization {
    let mut a = DMatrix::zeros(4, 4);
    a[(0, 1)] = 1.0;
    a[(1, 0)] = g / l;
    a[(2, 3)] = 1.0;
    let mut b = DMatrix::zeros(4, 1);
    b[(1, 0)] = 1.0 / l;
    b[(3, 0)] = 1.0;
    Linearization { a, b }
}

/// The continuous LQ design for one plane.
pub fn design(lin: &Linearization, q: [f64; 4], r: f64) -> Result<LqrDesign, RiccatiError> {
    LqrDesign::continuous(
        &lin.a,
        &lin.b,
        &DMatrix::from_diagonal(&DVector::from_row_slice(&q)),
        &DMatrix::from_element(1, 1, r),
    )
}

/// Yaw loop gains: spin of the ball relative to the body per rad of heading error and per
/// rad/s of yaw rate (rad/s per rad, rad/s per rad/s). The body yaws opposite to the
/// ball's relative spin, by the ratio of their inertias about the vertical.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct YawGains {
    /// Proportional.
    pub kp: f64,
    /// Rate damping.
    pub kd: f64,
}

/// The controller.
pub struct BallbotController {
    /// The per-plane gain `[k_θ, k_θ̇, k_x, k_ẋ]` (thesis sign of θ).
    pub gain: [f64; 4],
    /// The model for [`ReferenceMode::Model`].
    pub model: PlanarBallbot,
    /// How `a_ref` becomes an acceleration command.
    pub mode: ReferenceMode,
    kinematics: OmniKinematics,
    /// Drop the body's own rate from the wheel kinematics, as (3.35) does.
    pub thesis_kinematics: bool,
    yaw: YawGains,
    path: PathReference,
    balance_every: usize,
    dt: f64,
    ticks: usize,
    a_ref: [f64; 2],
    /// The integrated acceleration command (m/s).
    velocity: [f64; 2],
    max_speed: f64,
    last: [f64; 5],
    /// The path's position at the last call (m).
    last_reference: [f64; 2],
}

impl BallbotController {
    /// A controller called every `dt` seconds, updating the LQ every `balance_every` calls.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gain: [f64; 4],
        model: PlanarBallbot,
        mode: ReferenceMode,
        kinematics: OmniKinematics,
        yaw: YawGains,
        path: PathReference,
        balance_every: usize,
        dt: f64,
        max_speed: f64,
    ) -> Self {
        Self {
            gain,
            model,
            mode,
            kinematics,
            thesis_kinematics: false,
            yaw,
            path,
            balance_every: balance_every.max(1),
            dt,
            ticks: 0,
            a_ref: [0.0; 2],
            velocity: [0.0; 2],
            max_speed,
            last: [0.0; 5],
            last_reference: [f64::NAN; 2],
        }
    }

    /// The planar state of plane `k` (0: XZ, 1: YZ) in the thesis's sign, relative to the
    /// path reference at `t`: the tilt relative to the lean that holds the path's
    /// acceleration (θ = −a/g in the thesis's sign, the equilibrium of `L θ̈ = g θ + a`).
    fn plane(&self, x: &DVector<f64>, k: usize, t: f64) -> [f64; 4] {
        let r = self.path.sample(t);
        let o = 4 * k;
        [
            -x[o] + r.acceleration[k] / self.model.gravity,
            -x[o + 1],
            x[o + 2] - r.position[k],
            x[o + 3] - r.velocity[k],
        ]
    }
}

impl Controller for BallbotController {
    fn control(&mut self, t: f64, x: &DVector<f64>) -> DVector<f64> {
        if self.ticks.is_multiple_of(self.balance_every) {
            let r = self.path.sample(t);
            for k in 0..2 {
                let s = self.plane(x, k, t);
                // The path's acceleration is fed forward; the gain acts on the deviation.
                self.a_ref[k] =
                    r.acceleration[k] - self.gain.iter().zip(s).map(|(g, v)| g * v).sum::<f64>();
            }
        }
        self.ticks += 1;
        let r = self.path.sample(t);
        self.last_reference = r.position;
        for k in 0..2 {
            let s = self.plane(x, k, t);
            // The commanded deviation from the path's own acceleration.
            let a = self.a_ref[k] - r.acceleration[k];
            let accel = match self.mode {
                ReferenceMode::Direct => a,
                ReferenceMode::Model => self.model.cart_acceleration(s[0], s[1], a),
            };
            self.velocity[k] =
                (self.velocity[k] + accel * self.dt).clamp(-self.max_speed, self.max_speed);
        }
        let v = [
            self.velocity[0] + r.velocity[0],
            self.velocity[1] + r.velocity[1],
        ];
        // Hold the heading: spin the ball against the body (the body turns the other way).
        let yaw_error = (r.heading - x[8] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let spin = -(self.yaw.kp * yaw_error - self.yaw.kd * x[9]);
        let attitude = OmniKinematics::tilt_rotation(x[0], x[4])
            * Rotation3::from_axis_angle(&Vector3::z_axis(), x[8]);
        let ball_rate = self.kinematics.rolling_rate(v, 0.0);
        let body_rate = Vector3::new(x[13], x[14], x[15]);
        let mut rel = attitude.inverse() * ball_rate;
        if !self.thesis_kinematics {
            rel -= body_rate;
        }
        rel.z += spin;
        let w = self.kinematics.wheel_speeds(&rel);
        self.last = [w[0], w[1], w[2], self.a_ref[0], self.a_ref[1]];
        DVector::from_row_slice(&self.last)
    }
    fn name(&self) -> &str {
        "LQ balance + speed PID"
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("wheel_1_ref", self.last[0]),
            ("wheel_2_ref", self.last[1]),
            ("wheel_3_ref", self.last[2]),
            ("a1_ref", self.last[3]),
            ("a2_ref", self.last[4]),
            ("ball_vx_cmd", self.velocity[0]),
            ("ball_vy_cmd", self.velocity[1]),
            ("ref_x", self.last_reference[0]),
            ("ref_y", self.last_reference[1]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_design_reproduces_its_gain_5_3() {
        // The thesis eq. 5.3: 23.0 on the tilt, about 2.0 on the position and velocity terms,
        // from Q = diag(250, 1, 50, 1), R = 20, m_c 0.2, m_p 3.5, L 0.5, g 9.806 — with the
        // model linearised here from (3.8)–(3.9) and the project's CARE solver.
        let d = design(
            &PlanarBallbot::thesis().upright_linearization(),
            THESIS_Q,
            THESIS_R,
        )
        .unwrap();
        let k: Vec<f64> = d.k.iter().copied().collect();
        assert!((k[0] - 23.0).abs() < 0.05, "{k:?}");
        // The thesis prints the others to one digit: |k| ≈ 2 (1.58 on x is √(50/20)).
        assert!((k[2].abs() - (50.0f64 / 20.0).sqrt()).abs() < 1e-6, "{k:?}");
        assert!((1.5..2.5).contains(&k[1].abs()) && (1.5..2.5).contains(&k[3].abs()));
        assert!(d.closed_loop_eigenvalues.iter().all(|e| e.re < 0.0));
    }
}
