//! `twinlab bench`: steps per second of a robot's closed loop, the time in engine,
//! controller and recording; or the batch throughput of many closed loops on all cores.

use crate::args::{build_scenario, ScenarioArgs};
use crate::output::say;
use anyhow::{bail, Result};
use rayon::prelude::*;
use twinlab_lab::{LabRobot, Registry};

/// `twinlab bench ROBOT`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Robot name.
    pub robot: String,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
    /// Run the benchmark this many times and report the median run (and every run's
    /// steps/s): wall-clock figures on a shared machine scatter from run to run.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Skip the second, recorded run (what recording costs is then not measured): for
    /// timing the closed loop alone, under a profiler or beside a peer engine.
    #[arg(long)]
    pub no_recorded_run: bool,
    /// Batch throughput instead: this many independent copies of the closed loop, run
    /// one after the other and then side by side on every core; prints both aggregate
    /// rates and their ratio (no recorded run; with `--repeat`, the two alternate and
    /// the medians are reported).
    #[arg(long, default_value_t = 1)]
    pub worlds: usize,
}

impl BenchArgs {
    /// The plain benchmark, or with `--worlds` the batch throughput.
    pub fn run(self, registry: &Registry) -> Result<()> {
        let robot = registry.robot(&self.robot)?;
        if self.worlds != 1 {
            return bench_worlds(robot, &self.scenario, self.worlds, self.repeat, self.json);
        }
        bench(
            robot,
            &self.scenario,
            self.json,
            self.repeat,
            !self.no_recorded_run,
        )
    }
}

/// Batch throughput: `worlds` independent copies of the closed loop (each built and run as
/// `bench` does, with no recorded run), first one after the other on one thread, then side
/// by side on every core. Both rates are total physics steps over the wall time of the
/// whole batch, set-up included, so that the ratio is the scaling a sweep of such runs sees.
/// With `repeat` rounds the two alternate, and each rate is the median of its rounds.
fn bench_worlds(
    robot: &dyn LabRobot,
    args: &ScenarioArgs,
    worlds: usize,
    repeat: usize,
    json: bool,
) -> Result<()> {
    if !(2..=4096).contains(&worlds) {
        bail!("--worlds {worlds}: expected 2..=4096 independent closed loops (1, the default, is the plain benchmark)");
    }
    if !(1..=100).contains(&repeat) {
        bail!("--repeat {repeat}: expected 1..=100");
    }
    let sc = build_scenario(robot, args)?;
    let _scope = twinlab_lab::twin::simulating();
    let batch = |parallel: bool| -> Result<(u64, f64)> {
        let started = std::time::Instant::now();
        let runs: Vec<_> = if parallel {
            (0..worlds)
                .into_par_iter()
                .map(|_| robot.bench(&sc, false))
                .collect::<Result<_, _>>()?
        } else {
            (0..worlds)
                .map(|_| robot.bench(&sc, false))
                .collect::<Result<_, _>>()?
        };
        let steps = runs.iter().map(|r| r.physics_steps).sum();
        Ok((steps, started.elapsed().as_secs_f64()))
    };
    let mut serial_walls = Vec::new();
    let mut parallel_walls = Vec::new();
    let mut steps = 0;
    for _ in 0..repeat {
        let (n, wall) = batch(false)?;
        serial_walls.push(wall);
        parallel_walls.push(batch(true)?.1);
        steps = n;
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (serial_wall, parallel_wall) = (median(serial_walls), median(parallel_walls));
    let threads = rayon::current_num_threads();
    let serial = steps as f64 / serial_wall;
    let parallel = steps as f64 / parallel_wall;
    if json {
        say(&serde_json::to_string_pretty(&serde_json::json!({
            "robot": robot.name(),
            "worlds": worlds,
            "threads": threads,
            "rounds": repeat,
            "physics_steps": steps,
            "serial_steps_per_second": serial,
            "parallel_steps_per_second": parallel,
            "scaling": parallel / serial,
        }))?);
    } else {
        say(&format!(
            "{}: {worlds} independent closed loops, {steps} physics steps in all
  one thread: {serial:.0} steps/s ({serial_wall:.2} s)
  {threads} threads: {parallel:.0} steps/s ({parallel_wall:.2} s), {:.2}x",
            robot.name(),
            parallel / serial
        ));
    }
    Ok(())
}

fn bench(
    robot: &dyn LabRobot,
    args: &ScenarioArgs,
    json: bool,
    repeat: usize,
    recorded_run: bool,
) -> Result<()> {
    if !(1..=100).contains(&repeat) {
        bail!("--repeat {repeat}: expected 1..=100");
    }
    let sc = build_scenario(robot, args)?;
    // Wall-clock figures on a shared machine scatter by tens of percent from run to run:
    // the median of several runs is the figure to quote, the spread says how far to trust it.
    let mut runs = (0..repeat)
        .map(|_| robot.bench(&sc, recorded_run))
        .collect::<Result<Vec<_>, _>>()?;
    runs.sort_by(|a, b| a.steps_per_second.total_cmp(&b.steps_per_second));
    let rates: Vec<f64> = runs.iter().map(|r| r.steps_per_second).collect();
    let b = runs.swap_remove(repeat / 2);
    if json {
        if repeat == 1 {
            say(&serde_json::to_string_pretty(&b)?);
        } else {
            say(&serde_json::to_string_pretty(&serde_json::json!({
                "median_run": b,
                "steps_per_second_of_each_run": rates,
            }))?);
        }
    } else {
        if repeat > 1 {
            let list: Vec<String> = rates.iter().map(|r| format!("{r:.0}")).collect();
            say(&format!(
                "{repeat} runs, closed-loop physics steps/s (slowest to fastest): {}; the median run follows",
                list.join(", ")
            ));
        }
        let per_step = b.physics_us_per_step + b.controller_us_per_step;
        let share = b.recording_us_per_step / (per_step + b.recording_us_per_step);
        say(&format!(
            include_str!("../../templates/bench.md"),
            b.description,
            b.simulated,
            b.physics_steps,
            b.wall,
            b.steps_per_second,
            b.real_time_factor,
            1e6 / b.physics_us_per_step.max(1e-9),
            b.physics_us_per_step,
            b.controller_us_per_step,
        ));
        if b.recording_us_per_step.is_finite() {
            say(&format!(
                "  recording (second run, every recorded sample): {:.2} µs per physics step, {:.1}% of the recorded run",
                b.recording_us_per_step,
                100.0 * share
            ));
        } else {
            say("  recording: not measured (no recorded run)");
        }
        if let Some(m) = b.peak_rss_mib {
            say(&format!("  peak resident memory: {m:.1} MiB"));
        }
        if !b.final_state.is_empty() {
            let s: Vec<String> = b
                .final_state
                .iter()
                .map(|(n, v)| format!("{n} {v:.3e}"))
                .collect();
            say(&format!("  final state: {}", s.join(", ")));
        }
    }
    Ok(())
}
