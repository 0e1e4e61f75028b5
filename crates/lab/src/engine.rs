//! A robot's controller and actuators without Rapier: what it takes to fly the robot's MJCF
//! export (or any other engine) with the controller `run` uses.
//!
//! A physics plant is two things: the rigid-body engine (Rapier: integration, joints,
//! contacts) and the robot's own stage between the controller's input and the engine —
//! motors, speed loops, servos, rotor drag, a scheduled push. An [`EngineDrive`] is the
//! physics member's controller (the one `run` builds, with its references, sensor model and
//! inner loops) and that stage ([`EngineStage`]), so that a second engine only has to
//! integrate the rigid bodies. The loop a second engine runs is [`crate::twin::Twin::run`]'s:
//! every control period the controller reads the state and its input, saturated, is held;
//! every physics step the stage turns the held input and the engine's readings into the
//! engine's commands.

use crate::twin::Saturation;
use nalgebra::{DVector, Isometry3, Vector3};
use twinlab_control::Controller;
use twinlab_sim::MultibodyWorld;

/// Where an external wrench acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrenchPoint {
    /// At the named link's own centre of mass (Rapier's `set_link_wrench`).
    LinkCentreOfMass,
    /// At the centre of mass of the named link and every link welded or jointed below it
    /// (a quadrotor's whole body).
    SubtreeCentreOfMass,
}

/// A force and torque (world frame; N, N·m) an engine applies to a link for one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Wrench {
    /// The URDF link.
    pub link: String,
    /// Where the force acts.
    pub point: WrenchPoint,
    /// Force (N, world frame).
    pub force: [f64; 3],
    /// Torque (N·m, world frame), besides the moment of the force about the point.
    pub torque: [f64; 3],
}

/// What an engine applies during one physics step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EngineCommand {
    /// The controls of the export's actuators, in the export's order.
    pub controls: Vec<f64>,
    /// External wrenches.
    pub wrenches: Vec<Wrench>,
}

/// What an engine measures of one link: its frame, its centre of mass and the velocity
/// there (world frame), Rapier's `link_pose`, `link_center_of_mass` and `link_velocity`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkReading {
    /// The link frame's pose.
    pub pose: Isometry3<f64>,
    /// The link's centre of mass (m).
    pub centre_of_mass: Vector3<f64>,
    /// Velocity of the centre of mass (m/s).
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity (rad/s).
    pub angular_velocity: Vector3<f64>,
}

/// What an engine measures for a stage: each of [`EngineStage::links`] and
/// `[position, velocity]` of each of [`EngineStage::joints`], in their order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EngineReadings {
    /// The links' readings.
    pub links: Vec<LinkReading>,
    /// The joints' positions (rad or m) and velocities.
    pub joints: Vec<[f64; 2]>,
}

impl EngineReadings {
    /// The readings of `links` and `joints` from a Rapier world (a link or joint the world
    /// does not have reads as NaN).
    pub fn from_world(world: &MultibodyWorld, links: &[String], joints: &[String]) -> Self {
        let nan = Vector3::from_element(f64::NAN);
        let links = links
            .iter()
            .map(|name| {
                let (v, w) = world
                    .link_velocity(name)
                    .map_or((nan, nan), |(v, w)| (v.into(), w.into()));
                LinkReading {
                    pose: world.link_pose(name).unwrap_or_else(Isometry3::identity),
                    centre_of_mass: world.link_center_of_mass(name).map_or(nan, Vector3::from),
                    linear_velocity: v,
                    angular_velocity: w,
                }
            })
            .collect();
        let joints = joints
            .iter()
            .map(|name| match world.joint(name) {
                Ok(j) => [world.position(&j), world.velocity(&j)],
                Err(_) => [f64::NAN; 2],
            })
            .collect();
        Self { links, joints }
    }
}

/// The robot's stage between the controller's input and the engine, run every physics
/// step, and its reading of the engine's state as the controller's state vector.
pub trait EngineStage: Send {
    /// The links [`EngineReadings::links`] holds, in order (URDF names).
    fn links(&self) -> Vec<String> {
        Vec::new()
    }
    /// The joints [`EngineReadings::joints`] holds, in order (URDF names).
    fn joints(&self) -> Vec<String> {
        Vec::new()
    }
    /// The state vector the controller reads (the physics plant's `state`), from the
    /// engine's readings.
    fn state(&mut self, readings: &EngineReadings) -> DVector<f64>;
    /// Takes the input the controller chose (saturated), held until the next call.
    fn set_input(&mut self, u: &DVector<f64>);
    /// One physics step starting at time `t` from `readings`: the engine's commands for it.
    fn step(&mut self, t: f64, readings: &EngineReadings) -> EngineCommand;
    /// A fault the robot cannot go on from (an empty battery).
    fn fault(&self) -> Option<String> {
        None
    }
}

/// Where an engine starts: every link of the physics plant's world (pose, and velocity at
/// its centre of mass) and every joint's position and velocity, at time 0.
#[derive(Clone, Debug, Default)]
pub struct EngineStart {
    /// Links by URDF name.
    pub links: Vec<(String, LinkReading)>,
    /// Joints with a degree of freedom, by URDF name: `[position, velocity]`.
    pub joints: Vec<(String, [f64; 2])>,
}

impl EngineStart {
    /// The state of `world`.
    pub fn of_world(world: &MultibodyWorld) -> Self {
        let names: Vec<String> = world.link_poses().into_iter().map(|(n, _)| n).collect();
        let readings = EngineReadings::from_world(world, &names, &[]);
        let links = names.into_iter().zip(readings.links).collect();
        let joints = world
            .urdf()
            .robot
            .joints
            .iter()
            .filter_map(|j| {
                let dof = world.joint(&j.name).ok()?;
                Some((j.name.clone(), [world.position(&dof), world.velocity(&dof)]))
            })
            .collect();
        Self { links, joints }
    }
}

/// The physics member's controller and the stage it drives the engine through.
pub struct EngineDrive {
    /// The controller `run` drives the physics plant with.
    pub controller: Box<dyn Controller>,
    /// The input saturation `run` applies.
    pub saturation: Saturation,
    /// The stage between the input and the engine.
    pub stage: Box<dyn EngineStage>,
    /// Where the engine starts.
    pub start: EngineStart,
    /// The controller's state vector, in order, with units.
    pub states: &'static [crate::signal::Signal],
    /// The input vector, in order, with units.
    pub inputs: &'static [crate::signal::Signal],
}

/// The stage of a joint-space plant ([`crate::joint_plant::JointSpacePlant`]): its state is
/// the joints' positions then velocities, and its input goes straight to the export's
/// actuators (the cart-pole's force, the particle's).
pub struct JointSpaceStage {
    joints: Vec<String>,
    input: DVector<f64>,
}

impl JointSpaceStage {
    /// The stage of a plant whose state is `joints`, with `inputs` actuators at zero.
    pub fn new(joints: &[&str], inputs: usize) -> Self {
        Self {
            joints: joints.iter().map(|j| j.to_string()).collect(),
            input: DVector::zeros(inputs),
        }
    }
}

impl EngineStage for JointSpaceStage {
    fn joints(&self) -> Vec<String> {
        self.joints.clone()
    }
    fn state(&mut self, readings: &EngineReadings) -> DVector<f64> {
        let q = readings.joints.iter().map(|j| j[0]);
        let v = readings.joints.iter().map(|j| j[1]);
        DVector::from_iterator(2 * readings.joints.len(), q.chain(v))
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        self.input.clone_from(u);
    }
    fn step(&mut self, _t: f64, _readings: &EngineReadings) -> EngineCommand {
        EngineCommand {
            controls: self.input.iter().copied().collect(),
            wrenches: Vec::new(),
        }
    }
}
