//! The planar models as a plant beside the physics, in the physics' state layout and drawn
//! as a ghost robot. Two kinds ([`ModelMechanics`]):
//!
//! - commanded acceleration: the thesis's two decoupled planar ballbots (3.10), driven by the
//!   controller's `a_ref` (the ball accelerates exactly as commanded);
//! - with drives: the controller's three wheel-speed references go to the same speed PIDs
//!   and DC motors as the physics' ([`Drive`]), and their torques turn the ball in the two
//!   planar models with the ball's, body's and wheels' inertia ([`InertialPlanar`], one per
//!   plane). The wheels turn with the ball's rate relative to the body, `ω_w = M ω_rel`
//!   (3.28), and their torques act on it as `Mᵀ τ_w` (power balance); each plane takes its
//!   component. The planes stay decoupled: spin about the vertical is not modelled.
//!
//! Both integrate with RK4 over the physics step, the input held.

use super::generator::BALL;
use super::inertia::PLANE_AXES;
use super::kinematics::OmniKinematics;
use super::plant::{Drive, STATES};
use crate::twin::{LinkPoses, Plant};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use twinlab_models::ballbot::{InertialPlanar, Planar, TwoPlanes};
use twinlab_models::integrate::rk4_step;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::UrdfModel;

/// What moves the model's ball.
#[derive(Clone, Debug)]
pub enum ModelMechanics {
    /// The ball accelerates as commanded: the planar model takes `a_ref` (input entries 3
    /// and 4).
    Commanded(TwoPlanes),
    /// Speed loops, motors and the planar models with inertia (input entries 0–2, the wheel
    /// speed references).
    Drives {
        /// The XZ and YZ planes.
        planes: [InertialPlanar; 2],
        /// The three drivers.
        drives: Vec<Drive>,
        /// Physics steps per speed-loop update.
        loop_every: u64,
    },
}

/// The model plant.
pub struct ModelBallbot {
    mechanics: ModelMechanics,
    kinematics: OmniKinematics,
    x: DVector<f64>,
    u: DVector<f64>,
    ball_attitude: UnitQuaternion<f64>,
    dt: f64,
    steps: u64,
    urdf: Arc<UrdfModel>,
    /// Where the ghost is drawn relative to the model's position (m).
    pub offset: Vector3<f64>,
    /// Set when integration failed: the run stops with it at the next control tick.
    integration_fault: Option<String>,
}

impl ModelBallbot {
    /// From leans (towards +x, +y) at rest at the origin.
    pub fn new(
        mechanics: ModelMechanics,
        kinematics: OmniKinematics,
        lean: [f64; 2],
        dt: f64,
        urdf: Arc<UrdfModel>,
    ) -> Self {
        let mut x = DVector::zeros(8);
        x[0] = -lean[0];
        x[4] = -lean[1];
        Self {
            mechanics,
            kinematics,
            x,
            u: DVector::zeros(3),
            ball_attitude: UnitQuaternion::identity(),
            dt,
            steps: 0,
            urdf,
            offset: Vector3::zeros(),
            integration_fault: None,
        }
    }

    /// The commanded-acceleration model of `planar`.
    pub fn commanded(planar: Planar) -> ModelMechanics {
        ModelMechanics::Commanded(TwoPlanes(planar))
    }

    /// The planar state `[θ1, θ̇1, x1, ẋ1, θ2, θ̇2, x2, ẋ2]`.
    pub fn planar_state(&self) -> &DVector<f64> {
        &self.x
    }

    /// The ball's rate relative to the body (body frame ≈ world at small leans): plane k
    /// contributes `q̇_k e_k` with `q̇_k = ẋ_k / r_b + θ̇_k` (thesis sign θ = −lean).
    fn relative_ball_rate(&self) -> Vector3<f64> {
        let r = self.kinematics.ball_radius;
        let q = |o: usize| self.x[o + 3] / r + self.x[o + 1];
        PLANE_AXES[0] * q(0) + PLANE_AXES[1] * q(4)
    }

    /// The wheel speeds relative to the body (rad/s).
    fn wheel_speeds(&self) -> [f64; 3] {
        match self.mechanics {
            ModelMechanics::Commanded(_) => self
                .kinematics
                .wheel_speeds(&self.kinematics.rolling_rate([self.x[3], self.x[7]], 0.0)),
            ModelMechanics::Drives { .. } => {
                self.kinematics.wheel_speeds(&self.relative_ball_rate())
            }
        }
    }
}

impl Plant for ModelBallbot {
    fn state(&self) -> DVector<f64> {
        let x = &self.x;
        let w = self.wheel_speeds();
        let mut s = DVector::zeros(STATES.len());
        for o in [0usize, 4] {
            s[o] = -x[o];
            s[o + 1] = -x[o + 1];
            s[o + 2] = x[o + 2];
            s[o + 3] = x[o + 3];
        }
        s[10] = w[0];
        s[11] = w[1];
        s[12] = w[2];
        // Body rates: leaning towards +x turns about +y, towards +y about −x.
        s[13] = x[5];
        s[14] = -x[1];
        s
    }
    /// Input: the controller's output — wheel-speed references in entries 0–2, `a1_ref`,
    /// `a2_ref` in 3 and 4.
    fn set_input(&mut self, u: &DVector<f64>) {
        match &mut self.mechanics {
            ModelMechanics::Commanded(_) if u.len() >= 5 => {
                self.u = DVector::from_vec(vec![u[3], u[4]]);
            }
            ModelMechanics::Drives { drives, .. } => {
                for (d, r) in drives.iter_mut().zip(u.iter()) {
                    d.reference = if r.is_finite() { *r } else { 0.0 };
                }
            }
            ModelMechanics::Commanded(_) => {}
        }
    }
    fn step(&mut self) {
        let w = self.kinematics.rolling_rate([self.x[3], self.x[7]], 0.0);
        let relative = self.relative_ball_rate();
        let next = match &mut self.mechanics {
            ModelMechanics::Commanded(model) => rk4_step(&*model, &self.x, &self.u, self.dt),
            ModelMechanics::Drives {
                planes,
                drives,
                loop_every,
            } => {
                let update = self.steps.is_multiple_of(*loop_every);
                let m = self.kinematics.matrix();
                let speeds = m * relative;
                let torques =
                    Vector3::from_fn(|i, _| drives[i].step(speeds[i], speeds[i], update, self.dt));
                let on_ball = m.transpose() * torques;
                let mut next = self.x.clone();
                for (k, plane) in planes.iter().enumerate() {
                    let o = 4 * k;
                    let xk = self.x.rows(o, 4).into_owned();
                    let tau = DVector::from_element(1, on_ball.dot(&PLANE_AXES[k]));
                    match rk4_step(plane, &xk, &tau, self.dt) {
                        Ok(v) => next.rows_mut(o, 4).copy_from(&v),
                        Err(e) => {
                            self.integration_fault = Some(format!("model integration failed: {e}"));
                            self.steps += 1;
                            return;
                        }
                    }
                }
                Ok(next)
            }
        };
        // The clock advances whatever happens; a failed step is a fault, not a freeze.
        self.steps += 1;
        match next {
            Ok(next) => {
                self.ball_attitude =
                    UnitQuaternion::from_scaled_axis(w * self.dt) * self.ball_attitude;
                self.x = next;
            }
            Err(e) => self.integration_fault = Some(format!("model integration failed: {e}")),
        }
    }
    fn fault(&self) -> Option<String> {
        self.integration_fault.clone()
    }
    fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }
    fn link_poses(&self) -> LinkPoses {
        let x = &self.x;
        let centre = Vector3::new(x[2], x[6], self.kinematics.ball_radius) + self.offset;
        let tilt = OmniKinematics::tilt_rotation(-x[0], -x[4]);
        let root = Isometry3::from_parts(Translation3::from(centre), UnitQuaternion::from(tilt));
        let mut poses = forward_kinematics(&self.urdf, root, |_| None);
        for (name, pose) in poses.iter_mut() {
            if name == BALL {
                *pose = Isometry3::from_parts(Translation3::from(centre), self.ball_attitude);
            }
        }
        poses
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        match &self.mechanics {
            ModelMechanics::Drives { drives, .. } => vec![
                ("voltage_1", drives[0].last[0]),
                ("voltage_2", drives[1].last[0]),
                ("voltage_3", drives[2].last[0]),
                ("current_1", drives[0].last[1]),
                ("current_2", drives[1].last[1]),
                ("current_3", drives[2].last[1]),
            ],
            ModelMechanics::Commanded(_) => vec![],
        }
    }
}
