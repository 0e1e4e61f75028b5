//! `twinlab sweep`: the points of a sweep definition (or of one shard of it), run in
//! parallel, written as a table with a manifest beside it, and drawn.

use crate::args::{build_scenario, ScenarioArgs};
use crate::output::{draw, host_name, now, say, write_atomically, write_csv, write_table_parquet};
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use std::path::Path;
use twinlab_lab::scenario::{apply_override_value, valid_keys};
use twinlab_lab::sweep::{Axis, Design, FailedPoint, Manifest, Sampling, Shard};
use twinlab_lab::{Column, LabRobot};

/// One point's figures of merit, or why its run failed.
type PointResult = Result<Vec<(String, f64)>, String>;

/// What the command line asks of a sweep.
pub struct SweepRequest<'a> {
    /// `--over`, as given.
    pub over: &'a [String],
    /// `--steps`: values of a range axis without its own count.
    pub steps: usize,
    /// `--sample N`: a sampled design instead of the grid.
    pub sample: Option<usize>,
    /// `--design`.
    pub design: Sampling,
    /// `--seed`.
    pub seed: u64,
    /// `--shard K/N`, else the scheduler's environment, else the whole sweep.
    pub shard: Option<&'a str>,
    /// `--threads`.
    pub threads: Option<usize>,
    /// `--out`.
    pub out: &'a Path,
    /// `--quiet`: no progress bar, no summary.
    pub quiet: bool,
    /// `--json`: the manifest on stdout instead of the summary.
    pub json: bool,
    /// `--format parquet`: the table as Parquet too.
    pub parquet: bool,
}

/// The shard this process runs: the argument, else the scheduler's environment.
fn chosen_shard(arg: Option<&str>) -> Result<Shard> {
    if let Some(s) = arg {
        return Shard::parse(s, "--shard").map_err(|e| anyhow!(e));
    }
    Ok(Shard::from_env(|k| std::env::var(k).ok())
        .map_err(|e| anyhow!(e))?
        .unwrap_or(Shard::WHOLE))
}

pub fn sweep(robot: &dyn LabRobot, args: &ScenarioArgs, req: &SweepRequest) -> Result<()> {
    let started = now();
    let name = robot.name();
    if let Some(n) = req.threads.filter(|n| !(1..=1024).contains(n)) {
        bail!("--threads {n}: expected 1..=1024 (or leave it out for all cores)");
    }
    if !(1..=10_000).contains(&req.steps) {
        bail!("--steps {}: expected 1..=10000", req.steps);
    }
    let base = build_scenario(robot, args)?;
    let axes: Vec<Axis> = req
        .over
        .iter()
        .map(|s| Axis::parse(s).map_err(|e| anyhow!(e)))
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
    let design = match req.sample {
        Some(points) => Design::Sampled {
            sampling: req.design,
            points,
            seed: req.seed,
        },
        None => Design::Grid {
            default_count: req.steps,
        },
    };
    let points = design.points(&axes).map_err(|e| anyhow!(e))?;
    let shard = chosen_shard(req.shard)?;
    let owned: Vec<usize> = (0..points.len()).filter(|&i| shard.owns(i)).collect();
    // Check every point's scenario before starting (bad ranges fail fast).
    let scenarios: Vec<toml::Value> = owned
        .iter()
        .map(|&i| {
            let mut v = base.clone();
            for (a, x) in axes.iter().zip(&points[i]) {
                v = apply_override_value(&v, &format!("{}={x}", a.key))?;
            }
            robot
                .check_scenario(&v)
                .map_err(|e| anyhow!("point {i}: {e}"))?;
            Ok(v)
        })
        .collect::<Result<_>>()?;
    let assets = robot.assets(&base)?;
    std::fs::create_dir_all(req.out).with_context(|| format!("creating {}", req.out.display()))?;
    let _scope = twinlab_lab::twin::simulating();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads.unwrap_or(0))
        .build()?;
    let bar = if req.quiet || req.json {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(scenarios.len() as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} points, {elapsed} elapsed, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // `None`: not computed (an interruption was requested before or during its run).
    let results: Vec<Option<PointResult>> = pool.install(|| {
        scenarios
            .par_iter()
            .map(|sc| {
                if twinlab_lab::twin::interrupt_requested() {
                    return None;
                }
                let r = robot.evaluate(sc).map_err(|e| e.to_string());
                bar.inc(1);
                if twinlab_lab::twin::interrupt_requested() {
                    return None;
                }
                Some(r)
            })
            .collect()
    });
    bar.finish_and_clear();
    let metric_names: Vec<String> = results
        .iter()
        .flatten()
        .find_map(|r| r.as_ref().ok())
        .map(|m| m.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    let done: Vec<(usize, &PointResult)> = owned
        .iter()
        .zip(&results)
        .filter_map(|(&i, r)| r.as_ref().map(|r| (i, r)))
        .collect();
    let mut cols = vec![Column {
        name: "point".into(),
        values: done.iter().map(|(i, _)| *i as f64).collect(),
    }];
    for (k, a) in axes.iter().enumerate() {
        cols.push(Column {
            name: a.key.clone(),
            values: done.iter().map(|(i, _)| points[*i][k]).collect(),
        });
    }
    for (k, m) in metric_names.iter().enumerate() {
        cols.push(Column {
            name: m.clone(),
            values: done
                .iter()
                .map(|(_, r)| {
                    r.as_ref()
                        .ok()
                        .and_then(|v| v.get(k))
                        .map(|x| x.1)
                        .unwrap_or(f64::NAN)
                })
                .collect(),
        });
    }
    let table = Manifest::table_name(name, &shard);
    let table_path = req.out.join(&table);
    write_csv(&table_path, &cols)?;
    let missing: Vec<usize> = owned
        .iter()
        .zip(&results)
        .filter(|(_, r)| r.is_none())
        .map(|(i, _)| *i)
        .collect();
    let interrupted = twinlab_lab::twin::interrupt_requested();
    // The design's seed, and the robot's for the base scenario (a swept `seed` key gives
    // each point its own: the table has it).
    let mut seeds = match design {
        Design::Sampled { seed, .. } => vec![("design".to_string(), seed)],
        Design::Grid { .. } => Vec::new(),
    };
    seeds.extend(robot.seeds(&base)?);
    let manifest = Manifest {
        format: twinlab_lab::sweep::manifest::MANIFEST_FORMAT,
        robot: name.into(),
        axes: axes.clone(),
        design: design.clone(),
        total_points: points.len(),
        shard,
        base_scenario: base.clone(),
        twinlab_version: twinlab_lab::provenance::VERSION.into(),
        git_commit: twinlab_lab::provenance::GIT_COMMIT.into(),
        assets,
        seeds,
        command_line: twinlab_lab::provenance::command_line(),
        host: host_name(),
        started,
        finished: now(),
        table: table.clone(),
        metrics: metric_names.clone(),
        points_done: done.len(),
        failed: done
            .iter()
            .filter_map(|(i, r)| {
                r.as_ref().err().map(|e| FailedPoint {
                    point: *i,
                    error: e.clone(),
                })
            })
            .collect(),
        partial: !missing.is_empty() || interrupted,
        interrupted: interrupted.then(|| "interrupted by a signal (SIGINT or SIGTERM)".into()),
        missing,
    };
    let manifest_path = req.out.join(Manifest::file_name(&shard));
    write_atomically(&manifest_path, &serde_json::to_string_pretty(&manifest)?)?;
    let mut files = vec![
        table_path.display().to_string(),
        manifest_path.display().to_string(),
    ];
    if req.parquet {
        files.push(write_table_parquet(&table_path, &cols, &manifest)?);
    }
    if shard.is_whole() {
        files.extend(draw(name, &manifest, &cols, req.out)?);
    }
    if req.json {
        say(&serde_json::to_string_pretty(&manifest)?);
    } else if !req.quiet {
        say(&format!(
            "{} of {} points{} ({} failed) on {} thread(s)",
            manifest.points_done,
            points.len(),
            if shard.is_whole() {
                String::new()
            } else {
                format!(", shard {}/{}", shard.index, shard.count)
            },
            manifest.failed.len(),
            pool.current_num_threads()
        ));
        for f in manifest.failed.iter().take(3) {
            say(&format!("  failed: point {}: {}", f.point, f.error));
        }
        say(&format!("wrote {}", files.join(", ")));
    }
    Ok(())
}
