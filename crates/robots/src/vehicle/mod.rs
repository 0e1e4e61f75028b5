//! The vehicle twin (the course notes §5.3): a Rapier car — chassis, two driven rear wheels, two
//! steered front wheels, tyre contacts with Coulomb friction — against the kinematic
//! bicycle of eq. 5.9 under the same commanded speed and steering angle.

mod export;
pub mod lab;
pub mod robustness;
mod validation;
pub use validation::{SPEEDS, STEERS};

use crate::metrics::largest;
use crate::recording::{PlotSpec, TwinRecording};
use crate::robot::Robot as _;
use crate::scenario::{check, ScenarioError};
use crate::twin::{LinkPoses, ModelPlant, Plant, Trajectory, Twin, TwinTimings};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use twinlab_control::Controller;
use twinlab_models::vehicle::KinematicBicycle;
use twinlab_record::Recorder;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::mjcf::MjcfOptions;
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

/// What drives the vehicle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleController {
    /// The command profile: the speed ramp and the constant steering angle.
    #[default]
    Command,
    /// No controller: zero speed and steering commands.
    None,
}

/// Everything that defines a vehicle run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleScenario {
    /// What drives it: `command` or `none` (zero commands).
    pub controller: VehicleController,
    /// The robot description (default: built-in `assets/vehicle.urdf`).
    pub urdf: PathBuf,
    /// Simulated duration (s).
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// Command period (s), a whole multiple of `dt`.
    pub control_period: f64,
    /// Commanded speed v (m/s), reached by a linear ramp.
    pub speed: f64,
    /// Commanded (bicycle) steering angle φ (rad).
    pub steer: f64,
    /// Ramp time of the speed command (s).
    pub ramp_time: f64,
    /// Largest commanded speed (m/s), the model's v_max.
    pub max_speed: f64,
    /// Tyre–ground Coulomb friction coefficient μ.
    pub friction: f64,
    /// Largest total drive torque on the rear axle (N·m).
    pub drive_torque_limit: f64,
    /// Recorded sample period (s).
    pub record_period: f64,
    /// The physics plant's body relative to the URDF's (the kinematic model has no mass).
    pub physics: VehiclePhysics,
}

/// How the physics car's body differs from the URDF's (1: as the URDF says).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehiclePhysics {
    /// The chassis's mass (and its inertia with it), as a factor on the URDF's.
    pub chassis_mass_scale: f64,
}

impl Default for VehiclePhysics {
    fn default() -> Self {
        Self {
            chassis_mass_scale: 1.0,
        }
    }
}

impl Default for VehicleScenario {
    fn default() -> Self {
        Self {
            urdf: twinlab_sim::assets::builtin("vehicle.urdf"),
            duration: 6.0,
            dt: 1e-3,
            substeps: 4,
            control_period: 1e-3,
            speed: 2.0,
            steer: 0.3,
            ramp_time: 1.0,
            controller: VehicleController::Command,
            max_speed: 10.0,
            friction: 0.9,
            drive_torque_limit: 1.0,
            record_period: 0.01,
            physics: VehiclePhysics::default(),
        }
    }
}

impl VehicleScenario {
    /// Range checks of every key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        crate::robot::scenario_timing!(self).check()?;
        let fin = |v: f64| v.is_finite();
        check(
            fin(self.max_speed) && self.max_speed > 0.0 && self.max_speed <= 30.0,
            "max_speed",
            self.max_speed,
            "0 < max_speed <= 30 m/s",
        )?;
        check(
            fin(self.speed) && self.speed.abs() <= self.max_speed,
            "speed",
            self.speed,
            "|speed| <= max_speed",
        )?;
        check(
            fin(self.steer) && self.steer.abs() < 1.5,
            "steer",
            self.steer,
            "|steer| < 1.5 rad",
        )?;
        check(
            fin(self.ramp_time) && self.ramp_time >= 0.0,
            "ramp_time",
            self.ramp_time,
            "a finite number >= 0 s",
        )?;
        check(
            fin(self.friction) && self.friction > 0.0 && self.friction <= 5.0,
            "friction",
            self.friction,
            "0 < friction <= 5",
        )?;
        check(
            fin(self.drive_torque_limit) && self.drive_torque_limit > 0.0,
            "drive_torque_limit",
            self.drive_torque_limit,
            "a finite number > 0 N·m",
        )
    }
}

/// Everything that can stop a vehicle experiment.
pub type VehicleError = crate::error::RobotError;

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

fn geometry(urdf: &UrdfModel) -> Result<VehicleGeometry, SimError> {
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
    fn new(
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
            let tau =
                STEER_KP * (target - self.world.position(j)) - STEER_KD * self.world.velocity(j);
            self.world.set_effort(j, tau);
        }
        let r = self.geometry.wheel_radius;
        let wheel_speed =
            r * 0.5 * (self.world.velocity(&self.rear[0]) + self.world.velocity(&self.rear[1]));
        let torque = (DRIVE_GAIN * (self.command[0] - wheel_speed))
            .clamp(-self.drive_limit, self.drive_limit);
        for j in self.rear.clone().iter() {
            self.world.set_effort(j, 0.5 * torque);
        }
        self.world.step();
        let yaw = self.chassis_yaw();
        let mut d = yaw - self.heading.rem_euclid(std::f64::consts::TAU);
        d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        self.heading += d;
    }
    fn time(&self) -> f64 {
        self.world.time()
    }
    fn link_poses(&self) -> LinkPoses {
        self.world.link_poses()
    }
}

/// Speed ramp and constant steering: `u(t) = [v · min(1, t / ramp), φ]`.
#[derive(Clone, Debug)]
pub struct CommandProfile {
    /// Final speed (m/s).
    pub speed: f64,
    /// Steering angle (rad).
    pub steer: f64,
    /// Ramp time (s).
    pub ramp: f64,
}

impl Controller for CommandProfile {
    fn control(&mut self, t: f64, _x: &DVector<f64>) -> DVector<f64> {
        let k = if self.ramp > 0.0 {
            (t / self.ramp).min(1.0)
        } else {
            1.0
        };
        DVector::from_vec(vec![self.speed * k, self.steer])
    }
    fn name(&self) -> &str {
        "command profile"
    }
}

/// The vehicle's plots.
pub const PLOTS: [PlotSpec; 5] = [
    PlotSpec::state("x (m)", "plots/x", 0),
    PlotSpec::state("y (m)", "plots/y", 1),
    PlotSpec::state("heading (rad)", "plots/heading", 2),
    PlotSpec::input("speed command (m/s)", "plots/speed_command", 0),
    PlotSpec::input("steering command (rad)", "plots/steer_command", 1),
];

/// A vehicle experiment.
pub struct VehicleExperiment {
    /// The scenario.
    pub scenario: VehicleScenario,
    /// The URDF.
    pub urdf: Arc<UrdfModel>,
    /// Geometry read from it.
    pub geometry: VehicleGeometry,
    /// The kinematic model.
    pub model: KinematicBicycle,
}

/// Steady-state figures of a run.
#[derive(Clone, Debug, Serialize)]
pub struct VehicleMetrics {
    /// Path curvature of the physics over the steady window (1/m).
    pub physics_curvature: f64,
    /// The kinematic model's curvature tan φ / L (1/m).
    pub model_curvature: f64,
    /// |κ_physics − κ_model| / |κ_model| (or |κ_physics|·L when φ = 0).
    pub curvature_error: f64,
    /// Speed of the physics over the steady window (m/s).
    pub physics_speed: f64,
    /// Lateral acceleration the kinematic model predicts at the commanded speed, v² tan φ / L.
    pub predicted_lateral_acceleration: f64,
    /// Lateral acceleration the physics reached, v_physics² κ_physics.
    pub lateral_acceleration: f64,
    /// Largest distance between the physics and model paths over the run (m).
    pub max_path_error: f64,
    /// Distance the physics travelled (m).
    pub distance: f64,
}

/// What a run produced.
pub struct VehicleRun {
    /// Rapier car.
    pub physics: Trajectory,
    /// Kinematic model.
    pub model: Trajectory,
    /// Figures.
    pub metrics: VehicleMetrics,
    /// Where the wall time went.
    pub timings: TwinTimings,
}

impl crate::robot::RobotRun for VehicleRun {
    fn plants(&self) -> crate::robot::PlantRuns<'_> {
        crate::robot::PlantRuns::physics_and_model(&self.physics, &self.model, self.timings)
    }
}

impl VehicleExperiment {
    /// Validates, loads the URDF and reads the geometry from it.
    pub fn new(scenario: VehicleScenario) -> Result<Self, VehicleError> {
        scenario.validate()?;
        let m = scenario.physics.chassis_mass_scale;
        check(
            m.is_finite() && (0.1..=10.0).contains(&m),
            "physics.chassis_mass_scale",
            m,
            "a factor from 0.1 to 10",
        )?;
        let nominal = UrdfModel::load(&scenario.urdf)?;
        let urdf = Arc::new(if m == 1.0 {
            nominal
        } else {
            nominal.with_link_scaled(CHASSIS, m, 1.0)?
        });
        let geometry = geometry(&urdf)?;
        let model = KinematicBicycle::new(geometry.wheelbase, geometry.max_steer)?;
        check(
            scenario.steer.abs() <= geometry.max_steer,
            "steer",
            scenario.steer,
            "|steer| <= the URDF's steering limit",
        )?;
        Ok(Self {
            scenario,
            urdf,
            geometry,
            model,
        })
    }

    fn command(&self) -> Box<dyn Controller> {
        let s = &self.scenario;
        if s.controller == VehicleController::None {
            return Box::new(twinlab_control::ConstantInput(DVector::zeros(2)));
        }
        Box::new(CommandProfile {
            speed: s.speed,
            steer: s.steer,
            ramp: s.ramp_time,
        })
    }

    fn metrics(&self, physics: &Trajectory, model: &Trajectory) -> VehicleMetrics {
        let s = &self.scenario;
        let start_t = (s.ramp_time + 1.0).max(0.5 * s.duration).min(s.duration);
        let k0 = physics.t.iter().position(|&t| t >= start_t).unwrap_or(0);
        let xs = &physics.x[k0..];
        let arc: f64 = xs
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum();
        // Heading change, unwrapped.
        let dtheta: f64 = xs
            .windows(2)
            .map(|w| {
                let mut d = w[1][2] - w[0][2];
                while d > std::f64::consts::PI {
                    d -= 2.0 * std::f64::consts::PI;
                }
                while d < -std::f64::consts::PI {
                    d += 2.0 * std::f64::consts::PI;
                }
                d
            })
            .sum();
        let window =
            physics.t.last().copied().unwrap_or(0.0) - physics.t.get(k0).copied().unwrap_or(0.0);
        let physics_curvature = if arc > 1e-9 { dtheta / arc } else { 0.0 };
        let model_curvature = self.model.curvature(s.steer);
        let curvature_error = if model_curvature.abs() > 1e-12 {
            (physics_curvature - model_curvature).abs() / model_curvature.abs()
        } else {
            physics_curvature.abs() * self.geometry.wheelbase
        };
        let physics_speed = if window > 0.0 { arc / window } else { 0.0 };
        let path: Vec<f64> = physics
            .x
            .iter()
            .zip(&model.x)
            .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .collect();
        let distance: f64 = physics
            .x
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum();
        VehicleMetrics {
            physics_curvature,
            model_curvature,
            curvature_error,
            physics_speed,
            predicted_lateral_acceleration: s.speed * s.speed * model_curvature,
            lateral_acceleration: physics_speed * physics_speed * physics_curvature,
            max_path_error: largest(path.iter().copied()),
            distance,
        }
    }
}

impl crate::robot::Experiment for VehicleExperiment {
    type Scenario = VehicleScenario;
    type Run = VehicleRun;

    fn build(scenario: VehicleScenario) -> Result<Self, VehicleError> {
        Self::new(scenario)
    }
    /// The Rapier car and, with `models`, the kinematic model, same commands.
    fn twin(&self, models: bool) -> Result<Twin, VehicleError> {
        let physics = PhysicsVehicle::new(self.urdf.clone(), &self.scenario, self.geometry)?;
        let urdf = self.urdf.clone();
        let z = self.geometry.wheel_radius;
        let model = ModelPlant::new(
            self.model,
            DVector::zeros(3),
            self.scenario.dt,
            Box::new(move |x| {
                let root = Isometry3::from_parts(
                    Translation3::new(x[0], x[1], z),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, x[2]),
                );
                forward_kinematics(&urdf, root, |_| None)
            }),
        );
        let model = || Ok(Box::new(model) as Box<dyn Plant>);
        let controller = || Ok(self.command());
        let names = ["x", "y", "heading"];
        Twin::physics_and_model(Box::new(physics), model, controller, models, &names, 1e4)
    }
    /// Runs, recording if asked.
    fn run(&self, recorder: Option<&Recorder>) -> Result<VehicleRun, VehicleError> {
        let mut twin = self.twin(true)?;
        let layout = TwinRecording {
            plots: &PLOTS,
            urdf: &self.urdf,
            labels: vec!["physics".into(), "model".into()],
            extra_views: &[],
            follow: Some("world/physics/chassis"),
        };
        let timing = lab::Vehicle.timing(self);
        let limits = lab::Vehicle.input_limits(self);
        let timings = layout.run(&mut twin, timing, limits, recorder, |_, _| Ok(()))?;
        let [physics, model] = twin.into_trajectories();
        let metrics = self.metrics(&physics, &model);
        Ok(VehicleRun {
            physics,
            model,
            metrics,
            timings,
        })
    }
    fn drawing(&self) -> Option<Arc<UrdfModel>> {
        Some(self.urdf.clone())
    }
    fn mjcf_export(&self) -> Result<Option<(&UrdfModel, MjcfOptions)>, VehicleError> {
        Ok(Some((&self.urdf, self.mjcf_options()?)))
    }
}
