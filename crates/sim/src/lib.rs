//! The physics side of twinlab: a URDF file, validated, becomes a Rapier multibody world
//! stepped at a fixed rate, with generalised forces on joint DOFs and joint-space state.
//!
//! - [`urdf`]: parse and validate a URDF file; errors name the file, line and field.
//! - [`world`]: the Rapier world built from it ([`MultibodyWorld`]), joint access
//!   ([`JointDof`]), stepping, cloning (for finite differences from a copy).
//! - [`contacts`]: the contacts the engine solves, per link ([`ContactSample`]).
//! - [`omniwheel`]: an ideal omniwheel as an engine constraint.
//! - [`preload`]: two links pulled together along the line of their centres.

#![warn(missing_docs)]

pub mod assets;
pub mod contacts;
pub mod error;
pub mod extension;
pub mod kinematics;
pub mod mjcf;
pub mod omniwheel;
pub mod preload;
pub mod roller_surface;
pub mod torsional;
pub mod urdf;
pub mod world;

pub use contacts::ContactSample;
pub use error::{abbreviated, InvalidValue, SimError};
pub use extension::EngineExtension;
pub use omniwheel::Omniwheel;
pub use preload::Preload;
pub use roller_surface::RollerSurfaces;
pub use roller_surface::{RollerSurface, SurfaceContact};
pub use torsional::TorsionalFriction;
pub use urdf::UrdfModel;
pub use world::{
    Assembly, JointDof, JointKind, MultibodyWorld, WorldOptions, DEFAULT_CONTACT_SOFTNESS,
};

/// The urdf-rs crate as rapier3d-urdf links it (one urdf-rs in the tree).
pub use rapier3d_urdf::urdf_rs;

/// The Rapier crate this world is built on (one rapier in the tree), for advanced use.
pub use rapier3d;
