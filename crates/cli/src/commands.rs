//! The subcommands.

use crate::args::{build_scenario, Command, ScenarioArgs};
use crate::output::{
    check_writable, matrix, max_diff, say, write_csv, write_figure, write_parquet,
};
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use twinlab_lab::{LabRobot, LinearizationSource, Registry};

pub fn dispatch(cmd: Command, registry: &Registry) -> Result<()> {
    match cmd {
        Command::Run {
            robot,
            scenario,
            out,
            csv,
            parquet,
            seed,
            json,
            list_keys,
        } => run(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &ScenarioArgs {
                set: scenario
                    .set
                    .iter()
                    .cloned()
                    .chain(seed.map(|s| format!("seed={s}")))
                    .collect(),
                ..scenario
            },
            out,
            (csv, parquet),
            json,
            list_keys,
        ),
        Command::Validate {
            robot,
            out,
            quiet,
            json,
            seed,
        } => validate(registry, &robot, &out, seed, (quiet || json, json)),
        Command::Sweep {
            robot,
            over,
            steps,
            sample,
            design,
            seed,
            shard,
            scenario,
            out,
            threads,
            quiet,
            json,
            format,
        } => crate::sweep::sweep(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &scenario,
            &crate::sweep::SweepRequest {
                over: &over,
                steps,
                sample,
                design: design.parse().map_err(|e: String| anyhow!(e))?,
                seed,
                shard: shard.as_deref(),
                threads,
                out: &out,
                quiet,
                json,
                parquet: format == "parquet",
            },
        ),
        Command::Merge {
            parts,
            out,
            allow_partial,
            json,
        } => crate::merge::merge(&parts, &out, allow_partial, json),
        Command::Linearize {
            robot,
            source,
            json,
            scenario,
        } => linearize(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &source,
            json,
            &scenario,
        ),
        Command::Bench {
            robot,
            scenario,
            json,
            repeat,
            worlds,
            ..
        } if worlds != 1 => bench_worlds(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &scenario,
            worlds,
            repeat,
            json,
        ),
        Command::Bench {
            robot,
            scenario,
            json,
            repeat,
            no_recorded_run,
            ..
        } => bench(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &scenario,
            json,
            repeat,
            !no_recorded_run,
        ),
        Command::GenerateUrdf { params, out, ideal } => generate_urdf(&params, &out, ideal),
        Command::Identify {
            robot,
            log,
            fit,
            against,
            holdout,
            segment,
            add_noise,
            seed,
            max_iterations,
            stride,
            no_first_guess,
            out,
            quiet,
            json,
            scenario,
        } => {
            let robot = registry.get(&robot).map_err(|e| anyhow!(e))?;
            let settings = twinlab_lab::identify::Settings {
                keys: fit,
                against: if against == "model" {
                    twinlab_lab::twin::Role::Model("model")
                } else {
                    twinlab_lab::twin::Role::Physics
                },
                holdout,
                segment,
                max_iterations,
                stride,
                first_guess: !no_first_guess,
            };
            let sc = build_scenario(robot, &scenario)?;
            crate::identify::identify(
                robot,
                &sc,
                &log,
                &settings,
                add_noise.map(|s| (s, seed)),
                &out,
                quiet,
                json,
            )
        }
        Command::Export {
            robot,
            scenario,
            out,
            ..
        } => export_mjcf(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &scenario,
            &out,
        ),
    }
}

/// `export mjcf`: the robot's MJCF document to a file or standard output.
fn export_mjcf(robot: &dyn LabRobot, args: &ScenarioArgs, out: &std::path::Path) -> Result<()> {
    let text = robot.export_mjcf(&build_scenario(robot, args)?)?;
    write_text_or_print(&text, out, &format!("{} MJCF", robot.name()))
}

/// Writes `text` to `out`, or prints it when `out` is `-`; says what was written.
fn write_text_or_print(text: &str, out: &std::path::Path, what: &str) -> Result<()> {
    if out == std::path::Path::new("-") {
        print!("{text}");
    } else {
        std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {} ({what})", out.display());
    }
    Ok(())
}

fn flat(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, sub) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flat(&p, sub, out);
            }
        }
        other => out.push(format!("{prefix} = {other}")),
    }
}

fn run(
    robot: &dyn LabRobot,
    args: &ScenarioArgs,
    out: Option<PathBuf>,
    (csv, parquet): (Option<PathBuf>, Option<PathBuf>),
    json: bool,
    list_keys: bool,
) -> Result<()> {
    let name = robot.name();
    if list_keys {
        let mut lines = Vec::new();
        flat("", &robot.default_scenario(), &mut lines);
        say(&lines.join("\n"));
        return Ok(());
    }
    let sc = build_scenario(robot, args)?;
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{name}.rrd")));
    // Every output is checked before the run, so that a bad path fails at once.
    let summary = out.with_extension("summary.json");
    check_writable(&summary, "summary")?;
    for (table, what) in [(&csv, "--csv"), (&parquet, "--parquet")] {
        if let Some(path) = table {
            check_writable(path, what)?;
        }
    }
    // From here a first signal is graceful: the run stops at its next control tick (after
    // its first, if it comes during set-up) and everything below is written.
    let _scope = twinlab_lab::twin::simulating();
    eprintln!("run: {name}, recording into {}", out.display());
    let result = robot.run(&sc, Some(&out))?;
    std::fs::write(&summary, serde_json::to_string_pretty(&result.json)?)
        .with_context(|| format!("writing {}", summary.display()))?;
    if let Some(csv) = &csv {
        write_csv(csv, &result.series)?;
    }
    if let Some(path) = &parquet {
        let units = signal_units(&result.json);
        let unit_of = |column: &str| {
            if column == "t" {
                return Some("s".to_string());
            }
            let signal = column.split_once('.').map_or(column, |(_, s)| s);
            units.get(signal).cloned()
        };
        write_parquet(
            path,
            &result.series,
            &unit_of,
            &[
                ("twinlab.scenario", toml::to_string(&sc)?),
                ("twinlab.provenance", result.json["provenance"].to_string()),
                ("twinlab.robot", name.to_string()),
            ],
        )?;
    }
    if json {
        say(&serde_json::to_string_pretty(&result.json)?);
    } else {
        say(&result.markdown);
        if let Some(reason) = result.json["thinned"]["reason"].as_str() {
            say(&format!("note: {reason}"));
        }
        say(&format!(
            "wrote {} (open with `rerun {}`), {}",
            out.display(),
            out.display(),
            summary.display()
        ));
        for table in csv.iter().chain(&parquet) {
            say(&format!("wrote {}", table.display()));
        }
    }
    Ok(())
}

/// The units of a summary's state and input signals, by name.
fn signal_units(summary: &serde_json::Value) -> std::collections::HashMap<String, String> {
    ["states", "inputs"]
        .iter()
        .filter_map(|k| summary["signals"][k].as_array())
        .flatten()
        .filter_map(|s| {
            Some((
                s["name"].as_str()?.to_string(),
                s["unit"].as_str()?.to_string(),
            ))
        })
        .collect()
}

fn validate(
    registry: &Registry,
    which: &str,
    out: &Path,
    seed: Option<u64>,
    (quiet, json): (bool, bool),
) -> Result<()> {
    let started = std::time::Instant::now();
    let mut done = Vec::new();
    let robots: Vec<&dyn LabRobot> = if which == "all" {
        registry.robots().iter().map(|r| r.as_ref()).collect()
    } else {
        vec![registry.get(which).map_err(|e| anyhow!(e))?]
    };
    let _scope = twinlab_lab::twin::simulating();
    if !quiet {
        let names: Vec<&str> = robots.iter().map(|r| r.name()).collect();
        eprintln!("validate: {} into {}", names.join(", "), out.display());
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut index = format!(
        "# twinlab validation report\n\nMade by `{}` ({}). Every run is deterministic — fixed steps, and the only random numbers come from {}: the quadrotor's sensor noise and its ten random initial states; no other run draws any — so running the command again gives the same numbers. Parameters are each robot's default scenario (listed per section) and its built-in assets.\n\n",
        twinlab_lab::provenance::command_line().join(" "),
        twinlab_lab::provenance::markdown(),
        match seed {
            Some(s) => format!("seed {s} (`--seed`)"),
            None => "fixed seeds (the sensor's scenario key `seed` = 7; the initial states' 2026)".into(),
        }
    );
    let index_path = out.join("index.md");
    // Written after every robot and at an interruption, so a cut validation leaves a
    // partial report.
    let write_index = |index: &str| {
        std::fs::write(&index_path, index)
            .with_context(|| format!("writing {}", index_path.display()))
    };
    for r in &robots {
        if twinlab_lab::twin::interrupt_requested() {
            index.push_str(&format!(
                "\n**Interrupted**: `{}` and the robots after it were not validated.\n",
                r.name()
            ));
            write_index(&index)?;
            break;
        }
        if !quiet {
            // Progress on stderr: stdout stays the summary (or the JSON).
            eprintln!(
                "[{}/{}] validating {} …",
                done.len() + 1,
                robots.len(),
                r.name()
            );
        }
        let robot_started = std::time::Instant::now();
        let section = match seed {
            Some(s) => r.validate_seeded(s),
            None => r.validate(),
        };
        let section = match section {
            Ok(section) => section,
            // Runs cut short by the signal can leave a validation without the data it needs:
            // that is the interruption, not a failure of the validation.
            Err(e) if twinlab_lab::twin::interrupt_requested() => {
                index.push_str(&format!(
                    "\n**Interrupted** during `{}` (its validation could not finish: {e}); it and the robots after it were not validated.\n",
                    r.name()
                ));
                write_index(&index)?;
                break;
            }
            Err(e) => return Err(e.into()),
        };
        let mut files = Vec::new();
        let heading = if twinlab_lab::twin::interrupt_requested() {
            format!(
                "{} (interrupted: its runs were cut short, the numbers below are not valid)",
                section.title
            )
        } else {
            section.title.clone()
        };
        index.push_str(&format!("## {heading}\n\n{}\n", section.markdown));
        for f in &section.figures {
            let file = write_figure(out, f)?;
            index.push_str(&format!("\n![{file}]({file})\n"));
            files.push(file);
        }
        for (stem, cols) in &section.tables {
            let file = format!("{stem}.csv");
            write_csv(&out.join(&file), cols)?;
            index.push_str(&format!("\nRaw numbers: [{file}]({file})\n"));
            files.push(file);
        }
        let mut lines = Vec::new();
        flat("", &r.default_scenario(), &mut lines);
        index.push_str(&format!(
            "\n<details><summary>scenario</summary>\n\n```toml\n{}\n```\n</details>\n\n",
            lines.join("\n")
        ));
        write_index(&index)?;
        let seconds = robot_started.elapsed().as_secs_f64();
        if !quiet {
            eprintln!(
                "[{}/{}] {} done in {seconds:.1} s ({:.0} s so far)",
                done.len() + 1,
                robots.len(),
                r.name(),
                started.elapsed().as_secs_f64()
            );
        }
        done.push(serde_json::json!({ "robot": r.name(), "seconds": seconds, "files": files }));
    }
    if json {
        say(&serde_json::to_string_pretty(&serde_json::json!({
            "report": index_path.display().to_string(),
            "robots": done,
            "interrupted": twinlab_lab::twin::interrupt_requested(),
            "provenance": twinlab_lab::provenance::json(),
        }))?);
    } else if !quiet {
        say(&format!("wrote {}", index_path.display()));
    }
    Ok(())
}

fn linearize(robot: &dyn LabRobot, source: &str, json: bool, args: &ScenarioArgs) -> Result<()> {
    let sc = build_scenario(robot, args)?;
    let sources: Vec<LinearizationSource> = match source {
        "analytic" => vec![LinearizationSource::Analytic],
        "seed" => vec![LinearizationSource::Seed],
        "physics" => vec![LinearizationSource::Physics],
        _ => robot.linearization_sources(),
    };
    let outs = robot.linearizations(&sc, &sources)?;
    let reference = &outs[0];
    // Only sources with the same states and inputs are compared; otherwise the reason is
    // given instead of numbers (e.g. the ballbot's physics takes a torque where its
    // models take an acceleration reference).
    let diffs: Vec<serde_json::Value> = outs
        .iter()
        .skip(1)
        .map(|o| {
            if o.states != reference.states || o.inputs != reference.inputs {
                return serde_json::json!({
                    "source": o.source, "against": reference.source, "comparable": false,
                    "why": format!(
                        "different state or input: {:?} {:?} vs {:?} {:?}",
                        o.states, o.inputs, reference.states, reference.inputs
                    ),
                });
            }
            let mut d = serde_json::json!({
                "source": o.source, "against": reference.source, "comparable": true,
                "max_abs_diff_a": max_diff(&o.a, &reference.a),
                "max_abs_diff_b": max_diff(&o.b, &reference.b),
            });
            if let (Some(a), Some(b)) = (&o.k, &reference.k) {
                d["max_abs_diff_k"] = serde_json::json!(max_diff(a, b));
            }
            d
        })
        .collect();
    if json {
        say(&serde_json::to_string_pretty(
            &serde_json::json!({ "linearizations": outs, "differences": diffs }),
        )?);
        return Ok(());
    }
    for o in &outs {
        say(&format!(
            "== {} (states {:?}, inputs {:?})\nA =\n{}\nB =\n{}",
            o.source,
            o.states,
            o.inputs,
            matrix(&o.a),
            matrix(&o.b)
        ));
        if let Some(label) = o.gain_label() {
            say(&label);
        }
        if let Some(k) = &o.k {
            say(&format!("K =\n{}", matrix(k)));
        }
        if let Some(p) = &o.closed_loop_poles {
            say(&format!(
                "closed-loop poles: {}",
                p.iter()
                    .map(|[r, i]| format!("{r:.4}{i:+.4}i"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        say("");
    }
    for d in &diffs {
        let (source, against) = (
            d["source"].as_str().unwrap_or(""),
            d["against"].as_str().unwrap_or(""),
        );
        if d["comparable"] == false {
            say(&format!(
                "{source} vs {against}: not compared, {}",
                d["why"].as_str().unwrap_or("")
            ));
            continue;
        }
        let mut line = format!(
            "{source} vs {against}: max |ΔA| = {:.3e}, max |ΔB| = {:.3e}",
            d["max_abs_diff_a"].as_f64().unwrap_or(f64::NAN),
            d["max_abs_diff_b"].as_f64().unwrap_or(f64::NAN),
        );
        if let Some(k) = d["max_abs_diff_k"].as_f64() {
            line.push_str(&format!(", max |ΔK| = {k:.3e}"));
        }
        say(&line);
    }
    Ok(())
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
            "{}\n  simulated {:.1} s, {} physics steps in {:.3} s wall\n  closed loop: {:.0} physics steps/s, real-time factor {:.1}x\n  engine alone: {:.0} steps/s ({:.2} µs per step); controller {:.2} µs per physics step",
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

fn generate_urdf(params: &std::path::Path, out: &std::path::Path, ideal: bool) -> Result<()> {
    let p = twinlab_robots::ballbot::params::BallbotParams::load(params)
        .map_err(|e| anyhow::anyhow!(e))?;
    let text = if ideal {
        twinlab_robots::ballbot::generator::ideal_urdf(&p)
    } else {
        twinlab_robots::ballbot::generator::urdf(&p)
    };
    write_text_or_print(&text, out, &format!("from {}", params.display()))
}
