//! The one generic run of a robot: its twin over its timing, every member's trajectory and
//! telemetry collected, and recorded through the shared layout when a recorder is given.

use crate::drawing::visual_shapes;
use crate::error::RobotError;
use crate::history::Keep;
use crate::outputs::Column;
use crate::recording::{plots, TwinRecording};
use crate::robot::Robot;
use crate::run::{PlantRun, Run};
use crate::twin::{Member, Saturation, Twin, TwinTimings};
use nalgebra::DVector;
use twinlab_record::Recorder;

/// One member's telemetry over the ticks kept so far.
struct TelemetryLog {
    columns: Vec<Column>,
    rows: usize,
}

impl TelemetryLog {
    fn new() -> Self {
        Self {
            columns: Vec::new(),
            rows: 0,
        }
    }

    /// Takes one tick's values as `keep` says (as the trajectories took the tick), skipping
    /// the names in `skip` and a repeated name.
    fn push(&mut self, keep: Keep, values: &[(&'static str, f64)], skip: &[&str]) {
        if keep == Keep::Skip {
            return;
        }
        for c in &mut self.columns {
            keep.make_room(&mut c.values);
        }
        self.rows = keep.len_after_room(self.rows);
        for (name, v) in values {
            if skip.contains(name) {
                continue;
            }
            let column = match self.columns.iter().position(|c| c.name == *name) {
                Some(i) => &mut self.columns[i],
                None => {
                    self.columns.push(Column {
                        name: name.to_string(),
                        values: vec![f64::NAN; self.rows],
                    });
                    self.columns.last_mut().expect("just pushed")
                }
            };
            if column.values.len() == self.rows {
                column.values.push(*v);
            }
        }
        self.rows += 1;
        for c in &mut self.columns {
            c.values.resize(self.rows, f64::NAN);
        }
    }
}

/// Every member's plant and controller telemetry, as the twin holds it now.
fn telemetry_now(members: &[Member]) -> Vec<Vec<(&'static str, f64)>> {
    members
        .iter()
        .map(|m| {
            let mut t = m.plant.telemetry();
            t.extend(m.controller.telemetry());
            t
        })
        .collect()
}

/// The run of `twin` as a [`Run`]: its members' trajectories with their telemetry.
fn collect(twin: Twin, logs: Vec<TelemetryLog>, timings: TwinTimings) -> Run {
    let plants = twin
        .members
        .into_iter()
        .zip(logs)
        .map(|(m, log)| PlantRun {
            role: m.role,
            label: m.label,
            trajectory: m.trajectory,
            telemetry: log.columns,
        })
        .collect();
    Run { plants, timings }
}

/// Runs every plant of `robot` (its whole twin) over its timing within its input limits,
/// recording through the shared layout if a recorder is given: its set-up first, then every
/// `record_period` the members' samples, telemetry and poses, and at the end what the
/// robot draws of its own ([`crate::capabilities::Drawing::draw`], also after a run that failed, so that the
/// recording shows what was computed).
pub fn run<R: Robot>(robot: &R, recorder: Option<&Recorder>) -> Result<Run, RobotError> {
    run_keeping(robot, recorder, crate::history::History::default())
}

/// [`run`], its members keeping the ticks `history` says (every tick with `History::Whole`:
/// a long run's tables whole, memory growing with the duration).
pub fn run_keeping<R: Robot>(
    robot: &R,
    recorder: Option<&Recorder>,
    history: crate::history::History,
) -> Result<Run, RobotError> {
    let mut twin = robot.twin(true)?;
    twin.history = history;
    let timing = robot.timing();
    let drawing = robot.capabilities().drawing;
    let layout = TwinRecording {
        plots: plots(drawing.map_or(&[], |d| d.plots()), R::STATES, R::INPUTS),
        views: drawing.map_or(&[], |d| d.views()),
        shapes: drawing.and_then(|d| d.urdf()).map(|u| visual_shapes(u)),
        labels: twin.members.iter().map(|m| m.label.clone()).collect(),
        follow: drawing.and_then(|d| d.follow()),
    };
    if let Some(rec) = recorder {
        layout.setup(rec)?;
    }
    let skip: Vec<&str> = R::STATES.iter().chain(R::INPUTS).map(|s| s.name).collect();
    let mut logs: Vec<TelemetryLog> = twin.members.iter().map(|_| TelemetryLog::new()).collect();
    let every = timing.control_ticks_per_record();
    let limits = Saturation(DVector::from_vec(robot.input_limits()));
    let result = twin.run(&timing, &limits, |tick| {
        let telemetry = telemetry_now(tick.members);
        for (log, values) in logs.iter_mut().zip(&telemetry) {
            log.push(tick.keep, values, &skip);
        }
        match recorder.filter(|_| tick.step % every == 0) {
            Some(rec) => layout
                .log_tick(rec, tick, &telemetry)
                .map_err(|e| e.to_string()),
            None => Ok(()),
        }
    });
    let run = collect(
        twin,
        logs,
        *result.as_ref().unwrap_or(&TwinTimings::default()),
    );
    if let (Some(rec), Some(drawing)) = (recorder, drawing) {
        drawing.draw(rec, &run)?;
    }
    result?;
    Ok(run)
}

/// The generic run as a method of every robot: `experiment.run(None)` is [`run`]`(experiment,
/// None)`. Implemented once for every [`Robot`], so no robot can write a run of its own.
pub trait Runs: Robot {
    /// Runs every plant of the experiment, recording if a recorder is given ([`run`]).
    fn run(&self, recorder: Option<&Recorder>) -> Result<Run, RobotError> {
        run(self, recorder)
    }
}

impl<R: Robot> Runs for R {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn telemetry_columns_stay_aligned_with_the_ticks() {
        let mut log = TelemetryLog::new();
        log.push(Keep::Push, &[("a", 1.0)], &[]);
        log.push(Keep::Push, &[("a", 2.0), ("b", 3.0), ("x", 9.0)], &["x"]);
        log.push(Keep::Push, &[("b", 4.0), ("b", 5.0)], &[]);
        assert_eq!(log.columns.len(), 2, "the skipped name has no column");
        assert_eq!(log.columns[0].values[..2], [1.0, 2.0]);
        assert!(log.columns[0].values[2].is_nan(), "a tick without `a`");
        assert!(
            log.columns[1].values[0].is_nan(),
            "`b` before it first appeared"
        );
        assert_eq!(
            log.columns[1].values[1..],
            [3.0, 4.0],
            "a repeated name keeps the first"
        );
        // The halving the trajectories make: the first and third ticks stay.
        log.push(Keep::HalveThenPush, &[("a", 6.0)], &[]);
        assert_eq!(log.columns[0].values.len(), 3);
        assert_eq!(log.columns[0].values[..1], [1.0]);
        assert!(log.columns[0].values[1].is_nan());
        assert_eq!(log.columns[0].values[2], 6.0);
        assert_eq!(log.columns[1].values[1], 4.0);
        assert!(log.columns[1].values[2].is_nan());
        log.push(Keep::Skip, &[("a", 7.0)], &[]);
        assert_eq!(
            log.columns[0].values.len(),
            3,
            "a skipped tick adds nothing"
        );
    }
}
