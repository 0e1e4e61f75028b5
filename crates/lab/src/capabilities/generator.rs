//! [`UrdfGenerator`]: a robot whose URDF is written from a parameter file.

use crate::error::RobotResult;
use std::path::{Path, PathBuf};

/// The URDF of a robot made from a parameter file (`twinlab generate-urdf`), in its default
/// variant or one of [`UrdfGenerator::variants`].
pub trait UrdfGenerator: Sync {
    /// The parameter file it reads by default (a path of the repository's `assets/`).
    fn default_params(&self) -> PathBuf;
    /// The URDF it writes by default for `variant` (none: the default variant).
    fn default_out(&self, variant: Option<&str>) -> PathBuf;
    /// The variants besides the default, each with one line on what it is.
    fn variants(&self) -> &'static [(&'static str, &'static str)] {
        &[]
    }
    /// The URDF text of `variant` (none: the default) from the parameter file `params`.
    fn urdf(&self, params: &Path, variant: Option<&str>) -> RobotResult<String>;
}
