//! `bench`: a robot's closed loop timed with recording off, then recorded.

use crate::outputs::{lab_err, peak_rss_mib, BenchOutput, LabError};
use crate::timing::Timing;
use crate::twin::TwinTimings;

/// Benchmark figures from a physics-only run with recording off (`off`, taking `wall`
/// seconds) and a full recorded run (`recorded`, for the recording cost per step).
pub fn bench_output(
    description: String,
    simulated: f64,
    off: &TwinTimings,
    wall: f64,
    recorded: &TwinTimings,
) -> BenchOutput {
    let steps = off.physics_steps.max(1) as f64;
    BenchOutput {
        description,
        simulated,
        physics_steps: off.physics_steps,
        wall,
        steps_per_second: steps / wall,
        real_time_factor: simulated / wall,
        physics_us_per_step: 1e6 * off.physics / steps,
        controller_us_per_step: 1e6 * off.controller / steps,
        recording_us_per_step: 1e6 * recorded.observer / recorded.physics_steps.max(1) as f64,
        final_state: Vec::new(),
        peak_rss_mib: peak_rss_mib(),
    }
}

/// A robot's benchmark both ways: `twin` (the physics member alone) run over `timing`
/// with recording off, then `recorded_run` writing a scratch recording, for what the
/// recording costs per step (skipped when `record` is false, or past 600 s of simulated
/// time: the recording cost is then NaN).
pub fn bench_twin<E: std::fmt::Display>(
    robot: &'static str,
    description: String,
    mut twin: crate::twin::Twin,
    timing: &Timing,
    limits: &crate::twin::Saturation,
    record: bool,
    recorded_run: impl FnOnce(&twinlab_record::Recorder) -> Result<TwinTimings, E>,
) -> Result<BenchOutput, LabError> {
    // Keep only the latest sample: memory stays flat however long the run.
    twin.history = crate::history::History::Latest;
    let started = std::time::Instant::now();
    let off = twin
        .run(timing, limits, |_| Ok(()))
        .map_err(|e| lab_err(robot)(&e))?;
    let wall = started.elapsed().as_secs_f64();
    let final_state = twin
        .members
        .first()
        .and_then(|m| m.trajectory.x.last())
        .map(|x| {
            twin.state_names
                .iter()
                .cloned()
                .zip(x.iter().copied())
                .collect()
        })
        .unwrap_or_default();
    // Peak memory of the physics run alone, before a recorded run adds its buffers.
    let peak = peak_rss_mib();
    let duration = timing.duration;
    let recorded = if record && duration <= 600.0 {
        let scratch = ScratchRecording::new(robot);
        let rec = twinlab_record::Recorder::create("twinlab_bench", &scratch.0)
            .map_err(|e| lab_err(robot)(&e))?;
        let t = recorded_run(&rec).map_err(|e| lab_err(robot)(&e))?;
        rec.finish().map_err(|e| lab_err(robot)(&e))?;
        Some(t)
    } else {
        None
    };
    let mut out = bench_output(
        description,
        duration,
        &off,
        wall,
        recorded.as_ref().unwrap_or(&TwinTimings::default()),
    );
    if recorded.is_none() {
        out.recording_us_per_step = f64::NAN;
    }
    out.final_state = final_state;
    out.peak_rss_mib = peak;
    Ok(out)
}

/// A scratch recording path in the temporary directory, removed when dropped.
pub struct ScratchRecording(pub std::path::PathBuf);

impl ScratchRecording {
    /// A new scratch path for `robot`.
    pub fn new(robot: &str) -> Self {
        Self(std::env::temp_dir().join(format!("twinlab_bench_{robot}_{}.rrd", std::process::id())))
    }
}

impl Drop for ScratchRecording {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
