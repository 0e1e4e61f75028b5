//! The subcommands.

use crate::output::{matrix, max_diff, say, write_csv, write_figure};
use crate::{Command, ScenarioArgs};
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use twinlab_robots::lab::{Column, LabRobot, LinearizationSource, Registry};
use twinlab_robots::scenario::{apply_override_value, valid_keys};

pub fn dispatch(cmd: Command, registry: &Registry) -> Result<()> {
    match cmd {
        Command::Run {
            robot,
            scenario,
            out,
            csv,
            json,
            list_keys,
        } => run(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &scenario,
            out,
            csv,
            json,
            list_keys,
        ),
        Command::Validate { robot, out } => validate(registry, &robot, &out),
        Command::Sweep {
            robot,
            over,
            steps,
            scenario,
            out,
            threads,
        } => sweep(
            registry.get(&robot).map_err(|e| anyhow!(e))?,
            &over,
            steps,
            &scenario,
            &out,
            threads,
        ),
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

/// Default scenario, then the file, then `--duration`, then every `--set`; validated.
pub fn build_scenario(robot: &dyn LabRobot, args: &ScenarioArgs) -> Result<toml::Value> {
    let mut v = match &args.scenario {
        Some(path) => {
            let text = twinlab_robots::scenario::read_toml_text(path)
                .map_err(|e| anyhow!("{}: cannot read scenario: {e}", path.display()))?;
            robot.parse_scenario(&text, &path.display().to_string())?
        }
        None => robot.default_scenario(),
    };
    if let Some(d) = args.duration {
        v = apply_override_value(&v, &format!("duration={d}"))?;
    }
    for s in &args.set {
        v = apply_override_value(&v, s)?;
    }
    robot.check_scenario(&v)?;
    Ok(v)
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
    csv: Option<PathBuf>,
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
    let _scope = twinlab_robots::twin::simulating();
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{name}.rrd")));
    let result = robot.run(&sc, Some(&out))?;
    let summary = out.with_extension("summary.json");
    std::fs::write(&summary, serde_json::to_string_pretty(&result.json)?)
        .with_context(|| format!("writing {}", summary.display()))?;
    if let Some(csv) = &csv {
        write_csv(csv, &result.series)?;
    }
    if json {
        say(&serde_json::to_string_pretty(&result.json)?);
    } else {
        say(&result.markdown);
        say(&format!(
            "wrote {} (open with `rerun {}`), {}",
            out.display(),
            out.display(),
            summary.display()
        ));
        if let Some(csv) = csv {
            say(&format!("wrote {}", csv.display()));
        }
    }
    Ok(())
}

fn validate(registry: &Registry, which: &str, out: &Path) -> Result<()> {
    let robots: Vec<&dyn LabRobot> = if which == "all" {
        registry.robots().iter().map(|r| r.as_ref()).collect()
    } else {
        vec![registry.get(which).map_err(|e| anyhow!(e))?]
    };
    let _scope = twinlab_robots::twin::simulating();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut index = format!(
        "# twinlab validation report\n\nMade by `twinlab validate {which} --out {}` ({}). Every run is deterministic — fixed steps, and the only random numbers (the quadrotor's sensor noise and random initial states) come from fixed seeds — so running the command again gives the same numbers. Parameters are each robot's default scenario (listed per section) and its built-in assets.\n\n",
        out.display(),
        twinlab_robots::provenance::markdown()
    );
    let index_path = out.join("index.md");
    for r in &robots {
        if twinlab_robots::twin::interrupt_requested() {
            index.push_str(&format!(
                "\n**Interrupted**: `{}` and the robots after it were not validated.\n",
                r.name()
            ));
            std::fs::write(&index_path, &index)
                .with_context(|| format!("writing {}", index_path.display()))?;
            break;
        }
        say(&format!("validating {} …", r.name()));
        let section = r.validate()?;
        if twinlab_robots::twin::interrupt_requested() {
            index.push_str(&format!(
                "## {} (interrupted: its runs were cut short, the numbers below are not valid)\n\n",
                section.title
            ));
        }
        index.push_str(&format!("## {}\n\n{}\n", section.title, section.markdown));
        for f in &section.figures {
            let file = write_figure(out, f)?;
            index.push_str(&format!("\n![{file}]({file})\n"));
        }
        for (stem, cols) in &section.tables {
            let file = format!("{stem}.csv");
            write_csv(&out.join(&file), cols)?;
            index.push_str(&format!("\nRaw numbers: [{file}]({file})\n"));
        }
        let mut lines = Vec::new();
        flat("", &r.default_scenario(), &mut lines);
        index.push_str(&format!(
            "\n<details><summary>scenario</summary>\n\n```toml\n{}\n```\n</details>\n\n",
            lines.join("\n")
        ));
        // Written after every robot, so an interrupted validation leaves a partial report.
        std::fs::write(&index_path, &index)
            .with_context(|| format!("writing {}", index_path.display()))?;
    }
    say(&format!("wrote {}", index_path.display()));
    Ok(())
}

struct Axis {
    key: String,
    values: Vec<f64>,
}

fn parse_axis(spec: &str, steps: usize) -> Result<Axis> {
    let (key, range) = spec
        .split_once('=')
        .ok_or_else(|| anyhow!("--over `{spec}`: expected key=start..end"))?;
    let (a, b) = range
        .split_once("..")
        .ok_or_else(|| anyhow!("--over `{spec}`: expected a range start..end"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| anyhow!("--over `{spec}`: `{s}` is not a number"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if !(a.is_finite() && b.is_finite()) {
        bail!("--over `{spec}`: the range must be finite");
    }
    if !(1..=10_000).contains(&steps) {
        bail!("--steps {steps}: expected 1..=10000");
    }
    let values = if steps == 1 {
        vec![a]
    } else {
        (0..steps)
            .map(|i| a + (b - a) * i as f64 / (steps - 1) as f64)
            .collect()
    };
    Ok(Axis {
        key: key.trim().to_string(),
        values,
    })
}

fn sweep(
    robot: &dyn LabRobot,
    over: &[String],
    steps: usize,
    args: &ScenarioArgs,
    out: &Path,
    threads: Option<usize>,
) -> Result<()> {
    let name = robot.name();
    if let Some(n) = threads.filter(|n| !(1..=1024).contains(n)) {
        bail!("--threads {n}: expected 1..=1024 (or leave it out for all cores)");
    }
    if over.is_empty() || over.len() > 2 {
        bail!("--over: give one or two axes");
    }
    let base = build_scenario(robot, args)?;
    let axes: Vec<Axis> = over
        .iter()
        .map(|s| parse_axis(s, steps))
        .collect::<Result<_>>()?;
    let keys = valid_keys(&base);
    for a in &axes {
        if !keys.contains(&a.key) {
            bail!(
                "--over: unknown scenario key `{}`; valid keys: {}",
                a.key,
                keys.join(", ")
            );
        }
    }
    let points: Vec<Vec<f64>> = match axes.as_slice() {
        [x] => x.values.iter().map(|v| vec![*v]).collect(),
        [x, y] => y
            .values
            .iter()
            .flat_map(|yv| x.values.iter().map(move |xv| vec![*xv, *yv]))
            .collect(),
        _ => unreachable!(),
    };
    // Check every point's scenario before starting (bad ranges fail fast).
    let scenarios: Vec<toml::Value> = points
        .iter()
        .map(|p| {
            let mut v = base.clone();
            for (a, x) in axes.iter().zip(p) {
                v = apply_override_value(&v, &format!("{}={x}", a.key))?;
            }
            robot.check_scenario(&v)?;
            Ok(v)
        })
        .collect::<Result<_>>()?;
    let _scope = twinlab_robots::twin::simulating();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()?;
    let bar = indicatif::ProgressBar::new(scenarios.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} points, {elapsed} elapsed, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let results: Vec<Result<Vec<(String, f64)>, String>> = pool.install(|| {
        scenarios
            .par_iter()
            .map(|sc| {
                // A point that starts or ends with an interruption requested is not
                // computed (its run may have been cut short): it is left out (NaN).
                if twinlab_robots::twin::interrupt_requested() {
                    return Err("not computed: interrupted".to_string());
                }
                let r = robot.evaluate(sc).map_err(|e| e.to_string());
                bar.inc(1);
                if twinlab_robots::twin::interrupt_requested() {
                    return Err("not computed: interrupted".to_string());
                }
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let metric_names: Vec<String> = results
        .iter()
        .find_map(|r| r.as_ref().ok())
        .map(|m| m.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    let failures: Vec<&String> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut cols: Vec<Column> = axes
        .iter()
        .enumerate()
        .map(|(i, a)| Column {
            name: a.key.clone(),
            values: points.iter().map(|p| p[i]).collect(),
        })
        .collect();
    for (k, m) in metric_names.iter().enumerate() {
        cols.push(Column {
            name: m.clone(),
            values: results
                .iter()
                .map(|r| {
                    r.as_ref()
                        .ok()
                        .and_then(|v| v.get(k))
                        .map(|x| x.1)
                        .unwrap_or(f64::NAN)
                })
                .collect(),
        });
    }
    let csv = out.join(format!("{name}_sweep.csv"));
    write_csv(&csv, &cols)?;
    let mut files = vec![csv.display().to_string()];
    for (k, m) in metric_names.iter().enumerate() {
        let z = &cols[axes.len() + k].values;
        let svg = match axes.as_slice() {
            [x] => crate::svg::line_chart(
                &format!("{name}: {m}"),
                &x.key,
                m,
                &x.values,
                &[(m.clone(), z.clone())],
                false,
                &[],
            ),
            [x, y] => {
                let grid: Vec<Vec<f64>> = z.chunks(x.values.len()).map(|c| c.to_vec()).collect();
                crate::svg::heat_map(
                    &format!("{name}: {m}"),
                    &x.key,
                    &y.key,
                    &x.values,
                    &y.values,
                    &grid,
                )
            }
            _ => unreachable!(),
        };
        let file = out.join(format!("{name}_{m}.svg"));
        std::fs::write(&file, svg).with_context(|| format!("writing {}", file.display()))?;
        files.push(file.display().to_string());
    }
    say(&format!(
        "{} points ({} failed) on {} thread(s)",
        points.len(),
        failures.len(),
        pool.current_num_threads()
    ));
    for f in failures.iter().take(3) {
        say(&format!("  failed: {f}"));
    }
    say(&format!("wrote {}", files.join(", ")));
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
    let outs = sources
        .iter()
        .map(|s| robot.linearize(&sc, *s))
        .collect::<Result<Vec<_>, _>>()?;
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
    let _scope = twinlab_robots::twin::simulating();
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
