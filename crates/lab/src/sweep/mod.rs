//! Sweeps as data: their axes ([`axis`]), which points they run ([`design`]), how they split
//! across machines ([`shard`]) and the manifest each part writes beside its table
//! ([`manifest`]). Running the points and merging the parts is the command line's job
//! (`twinlab sweep`, `twinlab merge`).

pub mod axis;
pub mod design;
pub mod manifest;
pub mod shard;

pub use axis::{Axis, AxisValues};
pub use design::{Design, Sampling};
pub use manifest::{FailedPoint, Manifest, UndefinedValue};
pub use shard::Shard;
