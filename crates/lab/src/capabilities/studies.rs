//! [`Studies`]: what the lab measures of a robot beyond one run.

use crate::error::RobotResult;
use crate::outputs::{LinearizationOutput, LinearizationSource, ReportSection};

/// Linearisations, the validation report, and what sweeps and benchmarks need to know.
pub trait Studies: Sync {
    /// The linearisation sources the robot has, in the order `linearize` lists them.
    fn linearization_sources(&self) -> &'static [LinearizationSource] {
        &[]
    }
    /// The linearisation from `source`, or `None` where the robot has no such source.
    fn linearize(&self, _source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        Ok(None)
    }
    /// The robot's section of the validation report (deterministic), its random numbers
    /// drawn from `seed` where one is given (`twinlab validate --seed`); none: the robot has
    /// no report.
    fn validate(&self, _seed: Option<u64>) -> RobotResult<Option<ReportSection>> {
        Ok(None)
    }
    /// The seeds the report draws from, by what they draw, with `seed` in place of the
    /// fixed ones where it is given (none: the report draws no random numbers).
    fn report_seeds(&self, _seed: Option<u64>) -> Vec<(String, u64)> {
        Vec::new()
    }
    /// Figures of merit of the scenario for a sweep, where they need more than one run of
    /// the twin (each plant run on its own, say); `None` means the robot's metrics of one
    /// run without recording.
    fn evaluate(&self) -> RobotResult<Option<Vec<(String, f64)>>> {
        Ok(None)
    }
    /// Why a metric can be NaN at a point that did not fail, per metric name (a summary and
    /// a sweep's manifest quote it for every such value).
    fn metric_notes(&self) -> &'static [(&'static str, &'static str)] {
        &[]
    }
    /// What `bench` ran, in one line (none: the robot's name and timing).
    fn bench_description(&self) -> Option<String> {
        None
    }
}
