//! The thesis's model as a plant beside the physics: two decoupled planar ballbots (3.10)
//! integrated with RK4, driven by the controller's `a_ref`, reporting the physics' state
//! layout (leans = −θ, the wheel speeds that would roll the ball as the model says) and
//! drawn as a ghost robot.

use super::generator::{BALL, BODY};
use super::kinematics::OmniKinematics;
use super::plant::STATES;
use crate::twin::{LinkPoses, Plant};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use twinlab_models::ballbot::{Planar, TwoPlanes};
use twinlab_models::integrate::rk4_step;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::UrdfModel;

/// The model plant.
pub struct ModelBallbot {
    model: TwoPlanes,
    kinematics: OmniKinematics,
    x: DVector<f64>,
    u: DVector<f64>,
    ball_attitude: UnitQuaternion<f64>,
    dt: f64,
    steps: u64,
    urdf: Arc<UrdfModel>,
    /// Where the ghost is drawn relative to the model's position (m).
    pub offset: Vector3<f64>,
}

impl ModelBallbot {
    /// From leans (towards +x, +y) at rest at the origin.
    pub fn new(
        planar: Planar,
        kinematics: OmniKinematics,
        lean: [f64; 2],
        dt: f64,
        urdf: Arc<UrdfModel>,
    ) -> Self {
        let mut x = DVector::zeros(8);
        x[0] = -lean[0];
        x[4] = -lean[1];
        Self {
            model: TwoPlanes(planar),
            kinematics,
            x,
            u: DVector::zeros(2),
            ball_attitude: UnitQuaternion::identity(),
            dt,
            steps: 0,
            urdf,
            offset: Vector3::zeros(),
        }
    }

    /// The planar state `[θ1, θ̇1, x1, ẋ1, θ2, θ̇2, x2, ẋ2]`.
    pub fn planar_state(&self) -> &DVector<f64> {
        &self.x
    }
}

impl Plant for ModelBallbot {
    fn state(&self) -> DVector<f64> {
        let x = &self.x;
        let v = [x[3], x[7]];
        let w = self
            .kinematics
            .wheel_speeds(&self.kinematics.rolling_rate(v, 0.0));
        let mut s = DVector::zeros(STATES.len());
        for (k, o) in [0usize, 4].into_iter().enumerate() {
            s[o] = -x[o];
            s[o + 1] = -x[o + 1];
            s[o + 2] = x[o + 2];
            s[o + 3] = x[o + 3];
            let _ = k;
        }
        s[10] = w[0];
        s[11] = w[1];
        s[12] = w[2];
        // Body rates: leaning towards +x turns about +y, towards +y about −x.
        s[13] = x[5];
        s[14] = -x[1];
        s
    }
    /// Input: entries 3 and 4 of the controller's output, `a1_ref`, `a2_ref`.
    fn set_input(&mut self, u: &DVector<f64>) {
        if u.len() >= 5 {
            self.u = DVector::from_vec(vec![u[3], u[4]]);
        }
    }
    fn step(&mut self) {
        if let Ok(next) = rk4_step(&self.model, &self.x, &self.u, self.dt) {
            let w = self.kinematics.rolling_rate([self.x[3], self.x[7]], 0.0);
            self.ball_attitude = UnitQuaternion::from_scaled_axis(w * self.dt) * self.ball_attitude;
            self.x = next;
        }
        self.steps += 1;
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
        let _ = BODY;
        poses
    }
}
