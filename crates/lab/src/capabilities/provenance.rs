//! [`Provenance`]: the files an experiment is built from and the seeds it draws from.

use std::path::PathBuf;

/// What an experiment is made of, named in every summary and sweep manifest.
pub trait Provenance: Sync {
    /// The files the experiment was built from (URDF, parameter files), named in the
    /// summary with their content hash.
    fn assets(&self) -> Vec<PathBuf>;
    /// The seeds of the run's random numbers, by what they draw (none: the run is
    /// deterministic without any).
    fn seeds(&self) -> Vec<(String, u64)> {
        Vec::new()
    }
}

/// An experiment built from its URDF alone: the file it was read from.
impl Provenance for std::sync::Arc<twinlab_sim::UrdfModel> {
    fn assets(&self) -> Vec<PathBuf> {
        vec![self.path.clone()]
    }
}
