//! The Rapier quadrotor: a free multibody (base link + rotor links on fixed joints) with
//! rotor thrusts applied at the rotor positions, first-order motor dynamics (eq. 6), the
//! thrust-dependent drag torque κ(f)·f about the body z axis (eqs. 1, 5), the rotor drag
//! force `−m R D Rᵀ v` (eq. 8), the thrust gain with horizontal speed `m k_h v_h² z_B`
//! (eq. 13) and the rotor-drag torques `−A Rᵀ v − B ω` (eqs. 10, 12).
//!
//! State `[p, v, q = (w, x, y, z), ω, v_bat]`: centre-of-mass position and velocity
//! (world), attitude, body rates (body frame) — the state of the analytic model — and the
//! measured battery voltage. Input: desired rotor
//! thrusts `f_1…f_4` (N); the motors reach them with time constant α_mot.

use super::params::QuadrotorConfig;
use nalgebra::{DVector, Isometry3, Vector3};
use std::sync::Arc;
use twinlab_control::rpg::rotor::RotorModel;
use twinlab_lab::twin::{LinkPoses, Plant};
use twinlab_sim::{MultibodyWorld, SimError, UrdfModel, WorldOptions};

/// The body link.
pub const BASE: &str = "base_link";
/// Yaw-torque sign of each rotor (eq. 1: +κf for rotors 1 and 3).
pub const SPIN: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// The physics quadrotor.
pub struct PhysicsQuadrotor {
    /// The world (the body merged into one rigid body).
    pub world: MultibodyWorld,
    /// The URDF as written, for drawing every link.
    urdf: Arc<UrdfModel>,
    rotor_positions: [Vector3<f64>; 4],
    rotor: RotorModel,
    drag: super::params::DragSection,
    mass: f64,
    /// Centre of mass of the whole body (base and rotors) in the base frame.
    com_body: Vector3<f64>,
    power: super::powertrain::Powertrain,
    /// The rotors' thrust relative to the motors' (`physics.thrust_scale`).
    thrust_scale: f64,
}

impl PhysicsQuadrotor {
    /// Builds the world with the body at `pose` (link frame) and velocities, rotors at the
    /// hover thrust `m g / 4`.
    pub fn new(
        urdf: Arc<UrdfModel>,
        cfg: &QuadrotorConfig,
        dt: f64,
        gravity: f64,
        pose: Isometry3<f64>,
        linvel: [f64; 3],
        angvel_body: [f64; 3],
    ) -> Result<Self, SimError> {
        let mut rotor_positions = [Vector3::zeros(); 4];
        for (i, p) in rotor_positions.iter_mut().enumerate() {
            let j = urdf.joint(
                &format!("rotor_{}_mount", i + 1),
                "the quadrotor's rotor positions",
            )?;
            *p = Vector3::from(j.origin.xyz.0);
        }
        let (mass, com_body, _) = super::params::composite_body(&urdf, BASE)?;
        let options = WorldOptions {
            dt,
            substeps: 1,
            gravity: [0.0, 0.0, -gravity],
            fixed_root: false,
            ..Default::default()
        };
        // The rotor links are rigidly attached: simulate one rigid body with the composite
        // inertial (several times cheaper than a multibody of fixed links), draw the links
        // from the original URDF's kinematics.
        let merged = Arc::new(urdf.merged_fixed(BASE)?);
        let mut world = MultibodyWorld::new(merged, options)?;
        let w_world = pose.rotation * Vector3::from(angvel_body);
        world.set_root_state(&pose, linvel, [w_world.x, w_world.y, w_world.z]);
        let hover = mass * gravity / 4.0;
        Ok(Self {
            world,
            urdf,
            rotor_positions,
            rotor: cfg.rotor_model(),
            drag: cfg.drag.clone(),
            mass,
            com_body,
            power: powertrain(cfg, dt, hover, 0.0),
            thrust_scale: 1.0,
        })
    }

    /// Rotors that make `scale` times the thrust their motors are at.
    pub fn with_thrust_scale(mut self, scale: f64) -> Self {
        self.thrust_scale = scale;
        self
    }

    /// Runs the rotors' drive (latency, motors, battery) through `commands`, each held for
    /// `steps` physics steps, without moving the body, then sets the battery to `voltage`:
    /// the drive's state when those commands were the last ones sent.
    pub fn prime(&mut self, commands: &[[f64; 4]], steps: usize, voltage: f64) {
        for c in commands {
            self.power.send(*c);
            for _ in 0..steps {
                self.power.step();
            }
        }
        self.power.set_voltage(voltage);
    }

    /// Delays every command by `latency` seconds (0 for none).
    pub fn with_latency(mut self, latency: f64) -> Self {
        self.power = self.power.with_latency(latency);
        self
    }

    /// The rotor thrusts the motors produce now (N).
    pub fn thrusts(&self) -> [f64; 4] {
        self.power.thrusts()
    }

    /// Sets the motors' state and command (N): the rotors produce `thrusts` from the next
    /// step on, without the first-order lag — for linearisations and replays that take
    /// rotor thrusts as the input.
    pub fn set_motor_thrusts(&mut self, thrusts: [f64; 4]) {
        self.power.set_thrusts(thrusts);
    }

    fn pose(&self) -> Isometry3<f64> {
        self.world
            .link_pose(BASE)
            .unwrap_or_else(Isometry3::identity)
    }

    /// World positions of the whole body's COM and of the base link's COM (where the
    /// engine applies the wrench), and the whole body's COM velocity.
    fn centres(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let pose = self.pose();
        let c_all = pose.translation.vector + pose.rotation * self.com_body;
        let c_base = Vector3::from(self.world.link_center_of_mass(BASE).unwrap_or([0.0; 3]));
        let (v, w) = self
            .world
            .link_velocity(BASE)
            .unwrap_or(([0.0; 3], [0.0; 3]));
        let v_all = Vector3::from(v) + Vector3::from(w).cross(&(c_all - c_base));
        (c_all, c_base, v_all)
    }
}

impl Plant for PhysicsQuadrotor {
    fn state(&self) -> DVector<f64> {
        let (v, w) = self
            .world
            .link_velocity(BASE)
            .unwrap_or(([0.0; 3], [0.0; 3]));
        let c_base = Vector3::from(self.world.link_center_of_mass(BASE).unwrap_or([0.0; 3]));
        measured_state(
            &self.pose(),
            &self.com_body,
            &c_base,
            &Vector3::from(v),
            &Vector3::from(w),
            self.power.voltage(),
        )
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        self.power.send([u[0], u[1], u[2], u[3]]);
    }
    fn step(&mut self) {
        // Latency, first-order motors (eq. 6) and the battery's thrust scaling.
        let produced = self.power.step().map(|f| f * self.thrust_scale);
        let pose = self.pose();
        let r = pose.rotation;
        let zb = r * Vector3::z();
        let (c_all, c_base, v) = self.centres();
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for ((thrust, position), spin) in produced.iter().zip(&self.rotor_positions).zip(SPIN) {
            let f = *thrust * zb;
            let at = pose.translation.vector + r * position;
            force += f;
            torque += (at - c_base).cross(&f) + spin * self.rotor.kappa(*thrust) * *thrust * zb;
        }
        // Rotor drag (eq. 8) and its torques (eqs. 10, 12) act at the whole body's COM;
        // the engine applies forces at the base link's COM, so move it there with its
        // moment.
        let (_, w) = self
            .world
            .link_velocity(BASE)
            .unwrap_or(([0.0; 3], [0.0; 3]));
        let (drag, drag_torque) = rotor_drag(&self.drag, self.mass, &r, &v, &Vector3::from(w));
        force += drag;
        torque += (c_all - c_base).cross(&drag);
        torque += drag_torque;
        self.world.set_link_wrench(
            BASE,
            [force.x, force.y, force.z],
            [torque.x, torque.y, torque.z],
        );
        self.world.step();
    }
    fn world(&self) -> Option<&MultibodyWorld> {
        Some(&self.world)
    }
    fn link_poses(&self) -> LinkPoses {
        twinlab_sim::kinematics::forward_kinematics(&self.urdf, self.pose(), |_| None)
    }
    /// The attitude as roll, pitch and yaw.
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        super::state::attitude(&self.state())
    }
    fn fault(&self) -> Option<String> {
        self.power.fault()
    }
}

/// The state vector ([`super::state::STATES`]) of a body whose base link has frame `pose`,
/// centre of mass `c_base` moving at `v_base` (world) and angular velocity `w` (world),
/// with the whole body's centre of mass at `com_body` in the base frame and the battery
/// at `voltage`.
pub fn measured_state(
    pose: &Isometry3<f64>,
    com_body: &Vector3<f64>,
    c_base: &Vector3<f64>,
    v_base: &Vector3<f64>,
    w: &Vector3<f64>,
    voltage: f64,
) -> DVector<f64> {
    let c = pose.translation.vector + pose.rotation * com_body;
    let v = v_base + w.cross(&(c - c_base));
    let wb = pose.rotation.inverse() * w;
    let q = pose.rotation.quaternion();
    DVector::from_vec(vec![
        c.x, c.y, c.z, v.x, v.y, v.z, q.w, q.i, q.j, q.k, wb.x, wb.y, wb.z, voltage,
    ])
}

/// Rotor drag at the whole body's centre of mass, world frame: the force
/// `−m R D Rᵀ v + m k_h v_h² z_B` (eqs. 8, 13) and the torque `R (−A Rᵀ v − B ω_B)`
/// (eqs. 10, 12), for attitude `rotation`, centre-of-mass velocity `v` and angular
/// velocity `w` (world).
pub fn rotor_drag(
    drag: &super::params::DragSection,
    mass: f64,
    rotation: &nalgebra::UnitQuaternion<f64>,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let d = nalgebra::Matrix3::from_diagonal(&Vector3::from(drag.d));
    let rm = rotation.to_rotation_matrix().into_inner();
    let zb = rotation * Vector3::z();
    let body_v = rm.transpose() * v;
    let vh = body_v.x + body_v.y;
    let force = -mass * rm * d * body_v + mass * drag.kh * vh * vh * zb;
    let wb = rm.transpose() * w;
    let [a01, a10] = drag.torque_a;
    let b = drag.torque_b;
    let tau_body = -Vector3::new(
        a01 * body_v.y + b[0] * wb.x,
        a10 * body_v.x + b[1] * wb.y,
        b[2] * wb.z,
    );
    (force, rm * tau_body)
}

/// The rotors' drive of `cfg` at step `dt`, the motors at `thrust` each, commands delayed
/// by `latency` (s).
pub fn powertrain(
    cfg: &QuadrotorConfig,
    dt: f64,
    thrust: f64,
    latency: f64,
) -> super::powertrain::Powertrain {
    super::powertrain::Powertrain::new(cfg.motor.time_constant, dt, [thrust; 4])
        .with_thrust_limits(cfg.rotor.thrust_limits)
        .with_battery(cfg.battery.clone(), cfg.battery.full_voltage)
        .with_latency(latency)
}
