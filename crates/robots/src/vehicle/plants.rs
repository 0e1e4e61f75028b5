//! The Rapier car: its links and joints, the geometry read from its URDF, the Ackermann
//! steering and the drive that turn the commands into joint efforts.

use super::scenario::VehicleScenario;
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion};
use std::sync::Arc;
use twinlab_lab::twin::Plant;
use twinlab_sim::urdf_rs::JointType;
use twinlab_sim::{JointDof, MultibodyWorld, SimError, UrdfModel, WorldOptions};

/// The chassis link (its frame is the rear-axle centre).
pub const CHASSIS: &str = "chassis";
/// Driven wheels.
pub const REAR_WHEELS: [&str; 2] = ["rear_left_wheel", "rear_right_wheel"];
/// Steering joints, left then right.
pub const STEER: [&str; 2] = ["front_left_steer", "front_right_steer"];
/// Front wheel spin joints.
pub const FRONT_WHEELS: [&str; 2] = ["front_left_wheel", "front_right_wheel"];

/// Geometry read from the URDF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleGeometry {
    /// Wheelbase L (m): rear axle to steering axes.
    pub wheelbase: f64,
    /// Track between the steering axes (m).
    pub track: f64,
    /// Wheel radius (m), from the wheel collision sphere.
    pub wheel_radius: f64,
    /// Steering limit (rad), the model's φmax.
    pub max_steer: f64,
}

/// The car's geometry from its URDF: wheelbase, track, wheel radius, steering limit.
pub fn geometry(urdf: &UrdfModel) -> Result<VehicleGeometry, SimError> {
    let why = "the vehicle needs it";
    let rear = urdf.joint_of_type(
        REAR_WHEELS[0],
        &[JointType::Continuous, JointType::Revolute],
        why,
    )?;
    let left = urdf.joint_of_type(STEER[0], &[JointType::Revolute], why)?;
    let right = urdf.joint_of_type(STEER[1], &[JointType::Revolute], why)?;
    for j in REAR_WHEELS.iter().chain(&FRONT_WHEELS) {
        urdf.joint_of_type(j, &[JointType::Continuous, JointType::Revolute], why)?;
    }
    let wheel = urdf.link(&rear.child.link, why)?;
    let radius = wheel
        .collision
        .iter()
        .find_map(|c| match c.geometry {
            twinlab_sim::urdf_rs::Geometry::Sphere { radius } => Some(radius),
            twinlab_sim::urdf_rs::Geometry::Cylinder { radius, .. } => Some(radius),
            _ => None,
        })
        .ok_or_else(|| SimError::Missing {
            path: urdf.path.clone(),
            element: "link",
            name: format!("{} <collision> sphere or cylinder", rear.child.link),
            why: "the wheel radius".into(),
        })?;
    Ok(VehicleGeometry {
        wheelbase: left.origin.xyz.0[0] - rear.origin.xyz.0[0],
        track: left.origin.xyz.0[1] - right.origin.xyz.0[1],
        wheel_radius: radius,
        max_steer: left.limit.upper.min(-left.limit.lower),
    })
}

/// Ackermann angles `(left, right)` of the two front wheels for bicycle angle φ.
pub fn ackermann(g: &VehicleGeometry, phi: f64) -> (f64, f64) {
    if phi.abs() < 1e-9 {
        return (0.0, 0.0);
    }
    let r = g.wheelbase / phi.tan();
    (
        (g.wheelbase / (r - g.track / 2.0)).atan(),
        (g.wheelbase / (r + g.track / 2.0)).atan(),
    )
}

/// Steering servo: stiffness (N·m/rad) and damping (N·m·s/rad) on each steering joint.
const STEER_KP: f64 = 2.0;
const STEER_KD: f64 = 0.05;
/// Drive: total axle torque per m/s of speed error (N·m·s/m).
const DRIVE_GAIN: f64 = 2.0;

/// The Rapier car: input `[v, φ]` (commanded speed and bicycle steering angle) is turned,
/// every physics step, into steering torques (a PD servo to the Ackermann angles) and a
/// rear-axle torque split equally (an open differential) from the speed error of the
/// driven wheels. State `[px, py, θ]` of the rear-axle centre.
pub struct PhysicsVehicle {
    /// The world.
    pub world: MultibodyWorld,
    geometry: VehicleGeometry,
    rear: [JointDof; 2],
    steer: [JointDof; 2],
    drive_limit: f64,
    command: [f64; 2],
    /// Heading unwrapped across ±π, so that it is continuous like the model's.
    heading: f64,
}

impl PhysicsVehicle {
    /// The car of `urdf` on the ground, under scenario `s`'s step, friction and drive.
    pub fn new(
        urdf: Arc<UrdfModel>,
        s: &VehicleScenario,
        geometry: VehicleGeometry,
    ) -> Result<Self, SimError> {
        let options = WorldOptions {
            dt: s.dt,
            substeps: s.substeps,
            fixed_root: false,
            friction: s.friction,
            ground: true,
            // Wheels resting on the ground, with 0.1 mm of clearance to start without impact.
            root_position: [0.0, 0.0, geometry.wheel_radius + 1e-4],
            ..Default::default()
        };
        let world = MultibodyWorld::new(urdf, options)?;
        let rear = [world.joint(REAR_WHEELS[0])?, world.joint(REAR_WHEELS[1])?];
        let steer = [world.joint(STEER[0])?, world.joint(STEER[1])?];
        let mut plant = Self {
            world,
            geometry,
            rear,
            steer,
            drive_limit: s.drive_torque_limit,
            command: [0.0; 2],
            heading: 0.0,
        };
        plant.heading = plant.chassis_yaw();
        Ok(plant)
    }

    /// Moves the car, at rest and before its first step, so that its rear-axle centre is
    /// at `(x, y)` with heading `heading` (rad): the same start as a run's, turned and
    /// shifted on the flat ground.
    pub fn place_at_rest(&mut self, x: f64, y: f64, heading: f64) {
        let z = self.chassis_pose().translation.z;
        let pose = Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(0.0, 0.0, heading),
        );
        self.world.set_root_state(&pose, [0.0; 3], [0.0; 3]);
        self.heading = heading;
    }

    fn chassis_pose(&self) -> Isometry3<f64> {
        self.world
            .link_pose(CHASSIS)
            .unwrap_or_else(Isometry3::identity)
    }

    fn chassis_yaw(&self) -> f64 {
        self.chassis_pose().rotation.euler_angles().2
    }
}

impl Plant for PhysicsVehicle {
    fn state(&self) -> DVector<f64> {
        let p = self.chassis_pose();
        DVector::from_vec(vec![p.translation.x, p.translation.y, self.heading])
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        self.command = [u[0], u[1]];
    }
    fn step(&mut self) {
        let (left, right) = ackermann(&self.geometry, self.command[1]);
        for (j, target) in self.steer.clone().iter().zip([left, right]) {
            let tau = steering_torque(target, self.world.position(j), self.world.velocity(j));
            self.world.set_effort(j, tau);
        }
        let speeds = [
            self.world.velocity(&self.rear[0]),
            self.world.velocity(&self.rear[1]),
        ];
        let torque = drive_torque(&self.geometry, self.command[0], speeds, self.drive_limit);
        for j in self.rear.clone().iter() {
            self.world.set_effort(j, 0.5 * torque);
        }
        self.world.step();
        self.heading = unwrap_heading(self.heading, self.chassis_yaw());
    }
    fn world(&self) -> Option<&MultibodyWorld> {
        Some(&self.world)
    }
}

/// The steering servo's torque (N·m): a PD on the steering joint's angle `q` (rad) and rate
/// `rate` towards `target`.
pub fn steering_torque(target: f64, q: f64, rate: f64) -> f64 {
    STEER_KP * (target - q) - STEER_KD * rate
}

/// The drive's total torque on the rear axle (N·m, split evenly): proportional to the
/// speed error of the rear wheels' mean rim speed (`speeds` in rad/s), within `limit`.
pub fn drive_torque(g: &VehicleGeometry, command: f64, speeds: [f64; 2], limit: f64) -> f64 {
    let wheel_speed = g.wheel_radius * 0.5 * (speeds[0] + speeds[1]);
    (DRIVE_GAIN * (command - wheel_speed)).clamp(-limit, limit)
}

/// The heading continued from `heading` to the chassis yaw `yaw` (rad, any branch): the
/// step between them wrapped to (−π, π].
pub fn unwrap_heading(heading: f64, yaw: f64) -> f64 {
    let mut d = yaw - heading.rem_euclid(std::f64::consts::TAU);
    d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    heading + d
}
