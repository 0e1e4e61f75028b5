//! [`Export`]: the robot for a second engine.

use crate::engine::EngineStage;
use crate::error::RobotResult;
use twinlab_sim::mjcf::MjcfOptions;
use twinlab_sim::UrdfModel;

/// The robot as a peer engine runs it: its physics' URDF with what an MJCF export adds, and
/// the stage between the controller's input and the engine ([`crate::engine`]).
pub trait Export: Sync {
    /// The URDF the physics plant loads (the nominal one with the scenario's `physics.*`
    /// scales applied).
    fn physics_urdf(&self) -> &UrdfModel;
    /// What `export mjcf` adds to [`Export::physics_urdf`] (actuators, floor, contact
    /// classes; the solver step is the robot's timing).
    fn mjcf_options(&self) -> RobotResult<MjcfOptions>;
    /// The physics plant's own stage between its input and the rigid-body engine (motors,
    /// servos, rotor drag, pushes) and its reading of the engine's state.
    fn engine_stage(&self) -> RobotResult<Box<dyn EngineStage>>;
}
