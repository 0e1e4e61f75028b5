//! [`Drawing`]: what a recording shows of a robot beyond its signals.

use crate::recording::{PlotSpec, View};
use crate::run::Run;
use std::sync::Arc;
use twinlab_record::{RecordError, Recorder};
use twinlab_sim::UrdfModel;

/// What a recording draws of the robot.
pub trait Drawing: Sync {
    /// The recording's plots (none: one per state and input, from the robot's signals).
    fn plots(&self) -> &'static [PlotSpec] {
        &[]
    }
    /// Time-series views over telemetry signals (every signal is recorded all the same,
    /// under `telemetry/`).
    fn views(&self) -> &'static [View] {
        &[]
    }
    /// An entity a second 3D view follows, for a robot that travels far.
    fn follow(&self) -> Option<&'static str> {
        None
    }
    /// The URDF the recording draws in 3D (the nominal one, which the models read), and an
    /// environment renders.
    fn urdf(&self) -> Option<&Arc<UrdfModel>> {
        None
    }
    /// What the recording shows of the robot's own at the end of a run (a reference path,
    /// a flown trail), beside the shared layout; called after a failed run too.
    fn draw(&self, _rec: &Recorder, _run: &Run) -> Result<(), RecordError> {
        Ok(())
    }
}

/// A robot drawn as its URDF alone: the default plots, and the URDF in 3D.
impl Drawing for Arc<UrdfModel> {
    fn urdf(&self) -> Option<&Arc<UrdfModel>> {
        Some(self)
    }
}
