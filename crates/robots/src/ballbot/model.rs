//! The planar models as a plant beside the physics, in the physics' state layout and drawn
//! as a ghost robot: the planar mechanics ([`PlanarMechanics`]) plus an actuator stage
//! ([`BallDrive`]), in two kinds:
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
//! Both integrate with RK4 over the physics step, the actuator's output held
//! ([`twinlab_lab::twin::ModelPlant`]).

use super::generator::BALL;
use super::inertia::PLANE_AXES;
use super::kinematics::OmniKinematics;
use super::plants::{motor_telemetry, Drive, STATES};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use twinlab_lab::actuator::Actuator;
use twinlab_lab::twin::{LinkPoses, ModelPlant, Plant};
use twinlab_models::ballbot::{InertialPlanar, Planar, TwoPlanes};
use twinlab_models::{Dynamics, Scalar};
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::UrdfModel;

/// The two planes as one model of 8 states `[θ1, θ̇1, x1, ẋ1, θ2, θ̇2, x2, ẋ2]` and an
/// input per plane.
#[derive(Clone, Copy, Debug)]
pub enum PlanarMechanics {
    /// The ball accelerates as commanded: the input is `a_ref` per plane.
    Commanded(TwoPlanes),
    /// The planar models with the ball's, body's and wheels' inertia (XZ, YZ): the input is
    /// the torque on the ball about each plane's axis (N·m).
    Inertial([InertialPlanar; 2]),
}

impl Dynamics for PlanarMechanics {
    fn state_dim(&self) -> usize {
        8
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        match self {
            Self::Commanded(planes) => planes.eval(x, u, dx),
            Self::Inertial(planes) => {
                let (first, second) = dx.split_at_mut(4);
                planes[0].eval(&x[..4], &u[..1], first);
                planes[1].eval(&x[4..], &u[1..], second);
            }
        }
    }
}

/// What moves the model's ball: the actuator stage of the model plant.
pub enum BallDrive {
    /// The controller's `a_ref` (input entries 3 and 4), as it is.
    Commanded {
        /// The commanded accelerations `[a1_ref, a2_ref]` (m/s²).
        a_ref: DVector<f64>,
    },
    /// The three wheel-speed references (input entries 0–2) through the same speed loops
    /// and DC motors as the physics' ([`Drive`]); the wheel torques act on the ball as
    /// `Mᵀ τ_w`, each plane taking its component.
    Drives {
        /// The three drivers.
        drives: Vec<Drive>,
        /// Physics steps per speed-loop update.
        loop_every: u64,
        /// The wheels' kinematics.
        kinematics: OmniKinematics,
        /// The physics step (s).
        dt: f64,
        /// Steps taken.
        steps: u64,
        /// The torques of the last step on the ball per plane (N·m).
        torques: DVector<f64>,
        /// Whether the inputs are the motors' terminal voltages (a replay of logged
        /// voltages, the speed loops bypassed) rather than wheel-speed references.
        voltages: bool,
    },
}

impl BallDrive {
    /// The commanded-acceleration stage.
    pub fn commanded() -> Self {
        Self::Commanded {
            a_ref: DVector::zeros(2),
        }
    }

    /// Speed loops and motors: `drives` updating every `loop_every` steps of `dt`.
    pub fn drives(
        drives: Vec<Drive>,
        loop_every: u64,
        kinematics: OmniKinematics,
        dt: f64,
    ) -> Self {
        Self::Drives {
            drives,
            loop_every,
            kinematics,
            dt,
            steps: 0,
            torques: DVector::zeros(2),
            voltages: false,
        }
    }

    /// The motors driven by their terminal voltages (input entries 0–2, V), the speed
    /// loops bypassed: what a logged voltage is replayed on. Each motor starts in its
    /// electrical steady state at its first voltage (`L / R` is below a physics step).
    pub fn voltages(drives: Vec<Drive>, kinematics: OmniKinematics, dt: f64) -> Self {
        let mut drive = Self::drives(drives, 1, kinematics, dt);
        if let Self::Drives { voltages, .. } = &mut drive {
            *voltages = true;
        }
        drive
    }
}

/// The ball's rate relative to the body (body frame ≈ world at small leans): plane k
/// contributes `q̇_k e_k` with `q̇_k = ẋ_k / r_b + θ̇_k` (thesis sign θ = −lean).
fn relative_ball_rate(x: &DVector<f64>, ball_radius: f64) -> Vector3<f64> {
    let q = |o: usize| x[o + 3] / ball_radius + x[o + 1];
    PLANE_AXES[0] * q(0) + PLANE_AXES[1] * q(4)
}

impl Actuator for BallDrive {
    /// The controller's output: wheel-speed references in entries 0–2, `a1_ref`, `a2_ref`
    /// in 3 and 4.
    fn command(&mut self, u: &DVector<f64>) {
        match self {
            Self::Commanded { a_ref } if u.len() >= 5 => {
                *a_ref = DVector::from_vec(vec![u[3], u[4]]);
            }
            Self::Drives {
                drives, voltages, ..
            } => {
                for (d, r) in drives.iter_mut().zip(u.iter()) {
                    let r = if r.is_finite() { *r } else { 0.0 };
                    if *voltages {
                        d.voltage = Some(r);
                    } else {
                        d.reference = r;
                    }
                }
            }
            Self::Commanded { .. } => {}
        }
    }
    fn step(&mut self, x: &DVector<f64>) -> &DVector<f64> {
        match self {
            Self::Commanded { a_ref } => a_ref,
            Self::Drives {
                drives,
                loop_every,
                kinematics,
                dt,
                steps,
                torques,
                voltages,
            } => {
                let update = steps.is_multiple_of(*loop_every);
                let m = kinematics.matrix();
                let speeds = m * relative_ball_rate(x, kinematics.ball_radius);
                if *voltages && *steps == 0 {
                    for (d, w) in drives.iter_mut().zip(speeds.iter()) {
                        d.settle(*w);
                    }
                }
                *steps += 1;
                let wheel_torques =
                    Vector3::from_fn(|i, _| drives[i].step(speeds[i], speeds[i], update, *dt));
                let on_ball = m.transpose() * wheel_torques;
                for (k, axis) in PLANE_AXES.iter().enumerate() {
                    torques[k] = on_ball.dot(axis);
                }
                torques
            }
        }
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        match self {
            Self::Drives { drives, .. } => motor_telemetry(drives),
            Self::Commanded { .. } => vec![],
        }
    }
}

/// The model plant: the planar mechanics driven by a [`BallDrive`], integrated by RK4 over
/// the physics step; seen in the physics' state layout and drawn as a ghost robot.
pub struct ModelBallbot {
    plant: ModelPlant<PlanarMechanics, BallDrive>,
    kinematics: OmniKinematics,
    ball_attitude: UnitQuaternion<f64>,
    dt: f64,
    urdf: Arc<UrdfModel>,
    /// Where the ghost is drawn relative to the model's position (m).
    pub offset: Vector3<f64>,
}

impl ModelBallbot {
    /// From leans (towards +x, +y) at rest at the origin; `drive` must be
    /// [`BallDrive::Commanded`] for [`PlanarMechanics::Commanded`] and
    /// [`BallDrive::Drives`] for [`PlanarMechanics::Inertial`].
    pub fn new(
        mechanics: PlanarMechanics,
        drive: BallDrive,
        kinematics: OmniKinematics,
        lean: [f64; 2],
        dt: f64,
        urdf: Arc<UrdfModel>,
    ) -> Self {
        let mut x = DVector::zeros(STATES.len());
        x[0] = lean[0];
        x[4] = lean[1];
        Self::at_state(mechanics, drive, kinematics, &x, dt, urdf)
    }

    /// In the physics' measured state `x` ([`STATES`]): the leans, their rates, the ball's
    /// position and velocity in each plane (the model's own state; the rest of `x` is
    /// derived from it or absent from the model, and is not read). The same conditions on
    /// `drive` as [`ModelBallbot::new`].
    pub fn at_state(
        mechanics: PlanarMechanics,
        drive: BallDrive,
        kinematics: OmniKinematics,
        state: &DVector<f64>,
        dt: f64,
        urdf: Arc<UrdfModel>,
    ) -> Self {
        // The inverse of `state()`'s map: the model leans the other way round.
        let mut x = DVector::zeros(8);
        for o in [0usize, 4] {
            x[o] = -state[o];
            x[o + 1] = -state[o + 1];
            x[o + 2] = state[o + 2];
            x[o + 3] = state[o + 3];
        }
        Self {
            plant: ModelPlant::driven(mechanics, drive, x, dt, Box::new(|_| Vec::new())),
            kinematics,
            ball_attitude: UnitQuaternion::identity(),
            dt,
            urdf,
            offset: Vector3::zeros(),
        }
    }

    /// The commanded-acceleration mechanics of `planar`.
    pub fn commanded(planar: Planar) -> PlanarMechanics {
        PlanarMechanics::Commanded(TwoPlanes(planar))
    }

    /// The planar state `[θ1, θ̇1, x1, ẋ1, θ2, θ̇2, x2, ẋ2]`.
    pub fn planar_state(&self) -> &DVector<f64> {
        self.plant.model_state()
    }

    /// The wheel speeds relative to the body (rad/s).
    fn wheel_speeds(&self) -> [f64; 3] {
        let x = self.planar_state();
        match self.plant.model {
            PlanarMechanics::Commanded(_) => self
                .kinematics
                .wheel_speeds(&self.kinematics.rolling_rate([x[3], x[7]], 0.0)),
            PlanarMechanics::Inertial(_) => self
                .kinematics
                .wheel_speeds(&relative_ball_rate(x, self.kinematics.ball_radius)),
        }
    }
}

impl Plant for ModelBallbot {
    fn state(&self) -> DVector<f64> {
        let x = self.planar_state();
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
    fn set_input(&mut self, u: &DVector<f64>) {
        self.plant.set_input(u);
    }
    fn step(&mut self) {
        let x = self.planar_state();
        let w = self.kinematics.rolling_rate([x[3], x[7]], 0.0);
        self.plant.step();
        // The ball is drawn turning with the model's rolling rate (no state of the model).
        if self.plant.fault().is_none() {
            self.ball_attitude = UnitQuaternion::from_scaled_axis(w * self.dt) * self.ball_attitude;
        }
    }
    fn fault(&self) -> Option<String> {
        self.plant.fault()
    }
    fn step_size(&self) -> f64 {
        self.plant.step_size()
    }
    fn time(&self) -> f64 {
        self.plant.time()
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        self.plant.telemetry()
    }
    fn link_poses(&self) -> LinkPoses {
        let x = self.planar_state();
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
}
