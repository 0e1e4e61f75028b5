//! The vehicle twin (the course notes §5.3): a Rapier car — chassis, two driven rear wheels, two
//! steered front wheels, tyre contacts with Coulomb friction — against the kinematic
//! bicycle of eq. 5.9 under the same commanded speed and steering angle.

mod controller;
pub mod engine;
mod experiment;
mod export;
mod plants;
mod robot;
pub mod robustness;
mod scenario;
mod validation;

pub use controller::CommandProfile;
pub use experiment::{VehicleExperiment, VehicleMetrics, STATES};
pub use plants::{
    ackermann, geometry, PhysicsVehicle, VehicleGeometry, CHASSIS, FRONT_WHEELS, REAR_WHEELS, STEER,
};
pub use scenario::{VehicleController, VehiclePhysics, VehicleScenario};
pub use validation::{SPEEDS, STEERS};
