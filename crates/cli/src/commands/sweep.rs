//! `twinlab sweep`: the points of a sweep definition (or of one shard of it), run in
//! parallel, written as a table with a manifest beside it, and drawn.

use crate::args::{build_scenario, ScenarioArgs};
use crate::output::{draw, host_name, now, say, write_atomically, write_table_parquet};
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use std::path::Path;
use std::path::PathBuf;
use twinlab_lab::scenario::{apply_override_value, valid_keys};
use twinlab_lab::sweep::{Axis, Design, FailedPoint, Manifest, Sampling, Shard, UndefinedValue};
use twinlab_lab::Registry;
use twinlab_lab::{Column, LabRobot};

/// One point's figures of merit, or why its run failed.
type PointResult = Result<Vec<(String, f64)>, String>;

/// `twinlab sweep ROBOT --over …`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Robot name.
    pub robot: String,
    /// An axis, repeatable: `key=start..end:count`, `key=start..end` (`--steps`
    /// values, or a range for `--sample`) or `key=[v1, v2, …]`.
    #[arg(long, required = true, value_name = "AXIS")]
    pub over: Vec<String>,
    /// Values of a range axis given without `:count`.
    #[arg(long, default_value_t = 11)]
    pub steps: usize,
    /// Run N points sampled over the axes' ranges instead of the grid.
    #[arg(long, value_name = "N")]
    pub sample: Option<usize>,
    /// The sampled design: lhs (Latin hypercube), sobol (scrambled) or uniform.
    #[arg(long, default_value = "lhs", value_parser = ["lhs", "sobol", "uniform"])]
    pub design: String,
    /// Seed of the sampled design.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only shard K of N (1-based); default: the SLURM array task or Kubernetes
    /// Indexed Job index from the environment, else the whole sweep.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output directory.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and no summary.
    #[arg(long)]
    pub quiet: bool,
    /// Print the manifest as JSON instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// The table's format: csv, or parquet (written beside the CSV, which merge reads).
    #[arg(long, default_value = "csv", value_parser = ["csv", "parquet"])]
    pub format: String,
}

impl SweepArgs {
    /// Runs the sweep (or its shard).
    pub fn run(self, registry: &Registry) -> Result<()> {
        let robot = registry.robot(&self.robot)?;
        let request = SweepRequest {
            over: &self.over,
            steps: self.steps,
            sample: self.sample,
            design: self.design.parse().map_err(|e: String| anyhow!(e))?,
            seed: self.seed,
            shard: self.shard.as_deref(),
            threads: self.threads,
            out: &self.out,
            quiet: self.quiet,
            json: self.json,
            parquet: self.format == "parquet",
        };
        sweep(robot, &self.scenario, &request)
    }
}

/// What the command line asks of a sweep.
struct SweepRequest<'a> {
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

/// The scenario of one point: the base with every axis's value of the point set.
fn point_scenario(base: &toml::Value, axes: &[Axis], values: &[f64]) -> Result<toml::Value> {
    let mut v = base.clone();
    for (a, x) in axes.iter().zip(values) {
        v = apply_override_value(&v, &format!("{}={x}", a.key))?;
    }
    Ok(v)
}

/// The points whose scenarios are checked before any point runs (a bad range fails fast):
/// the first point, and for every axis the points where it takes its smallest and its
/// largest value. The other points are checked as they run (a failure is that point's).
fn probe_points(points: &[Vec<f64>], axes: usize) -> Vec<usize> {
    let mut probe = vec![0];
    for k in 0..axes {
        let by = |a: &&Vec<f64>, b: &&Vec<f64>| a[k].total_cmp(&b[k]);
        let lo = points.iter().enumerate().min_by(|a, b| by(&a.1, &b.1));
        let hi = points.iter().enumerate().max_by(|a, b| by(&a.1, &b.1));
        probe.extend(lo.into_iter().chain(hi).map(|(i, _)| i));
    }
    probe.sort_unstable();
    probe.dedup();
    probe
}

/// Points run together: enough to keep every thread busy, few enough that a result is
/// written within seconds and that memory does not grow with the sweep.
const CHUNK_PER_THREAD: usize = 8;

/// The sweep's table as it is written: a header-only table until the first results name
/// the metrics, then rows appended (and flushed) chunk by chunk, in point order. At every
/// moment the file is a valid table of the points done so far.
struct TableWriter {
    path: std::path::PathBuf,
    header: Vec<String>,
    writer: Option<csv::Writer<std::fs::File>>,
}

impl TableWriter {
    /// The table of `axes` at `path`, header only (`point` and the axes).
    fn start(path: std::path::PathBuf, axes: &[Axis]) -> Result<Self> {
        let header: Vec<String> = std::iter::once("point".to_string())
            .chain(axes.iter().map(|a| a.key.clone()))
            .collect();
        let table = Self {
            path,
            header,
            writer: None,
        };
        table.rewrite(&[])?;
        Ok(table)
    }

    /// Writes the whole file anew (header and `rows`) through a temporary file.
    fn rewrite(&self, rows: &[Vec<String>]) -> Result<()> {
        let tmp = self.path.with_extension("csv.partial");
        let mut w =
            csv::Writer::from_path(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        w.write_record(&self.header)?;
        for r in rows {
            w.write_record(r)?;
        }
        w.flush()
            .with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &self.path)
            .with_context(|| format!("writing {}", self.path.display()))
    }

    /// Appends rows (the first call, with the metrics' names, writes the full header).
    fn append(&mut self, metrics: &[String], rows: &[Vec<String>]) -> Result<()> {
        if rows.is_empty() {
            return Ok(());
        }
        if self.writer.is_none() {
            self.header.extend(metrics.iter().cloned());
            self.rewrite(rows)?;
            let file = std::fs::OpenOptions::new()
                .append(true)
                .open(&self.path)
                .with_context(|| format!("opening {}", self.path.display()))?;
            self.writer = Some(csv::Writer::from_writer(file));
            return Ok(());
        }
        let w = self.writer.as_mut().expect("opened above");
        for r in rows {
            w.write_record(r)?;
        }
        w.flush()
            .with_context(|| format!("writing {}", self.path.display()))
    }
}

/// A table's columns read back (for the figures and the Parquet copy of a finished sweep).
fn read_columns(path: &Path) -> Result<Vec<Column>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let mut cols: Vec<Column> = r
        .headers()?
        .iter()
        .map(|h| Column {
            name: h.to_string(),
            values: Vec::new(),
        })
        .collect();
    for row in r.records() {
        for (c, cell) in cols.iter_mut().zip(row?.iter()) {
            c.values.push(cell.parse().unwrap_or(f64::NAN));
        }
    }
    Ok(cols)
}

/// The number as the table writes it.
fn cell(v: f64) -> String {
    format!("{v}")
}

fn sweep(robot: &dyn LabRobot, args: &ScenarioArgs, req: &SweepRequest) -> Result<()> {
    let started = now();
    let name = robot.name();
    if let Some(n) = req.threads.filter(|n| !(1..=1024).contains(n)) {
        bail!("--threads {n}: expected 1..=1024 (or leave it out for all cores)");
    }
    if !(1..=10_000).contains(&req.steps) {
        bail!("--steps {}: expected 1..=10000", req.steps);
    }
    let base = build_scenario(robot, args)?;
    // From here, once the input is read, a first signal is graceful however early it
    // comes: the set-up below runs no simulation and ends quickly, the manifest and table
    // header are written, the loop takes no more points, and the final manifest names
    // every point not computed. (Before, while reading the input, a signal ends the process
    // at once: it has written nothing yet and may be blocked on a FIFO.)
    let _scope = twinlab_lab::twin::simulating();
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
    for i in probe_points(&points, axes.len()) {
        let v = point_scenario(&base, &axes, &points[i])?;
        robot
            .check_scenario(&v)
            .map_err(|e| anyhow!("point {i}: {e}"))?;
    }
    let assets = robot.assets(&base)?;
    // The design's seed, and the robot's for the base scenario (a swept `seed` key gives
    // each point its own: the table has it).
    let mut seeds = match design {
        Design::Sampled { seed, .. } => vec![("design".to_string(), seed)],
        Design::Grid { .. } => Vec::new(),
    };
    seeds.extend(robot.seeds(&base)?);
    std::fs::create_dir_all(req.out).with_context(|| format!("creating {}", req.out.display()))?;
    let table = Manifest::table_name(name, &shard);
    let table_path = req.out.join(&table);
    let manifest_path = req.out.join(Manifest::file_name(&shard));
    let mut manifest = Manifest {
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
        finished: String::new(),
        table: table.clone(),
        metrics: Vec::new(),
        points_done: 0,
        failed: Vec::new(),
        undefined: Vec::new(),
        partial: true,
        interrupted: None,
        missing: owned.clone(),
    };
    // Before any point runs: a partial manifest (every point missing) and an empty table,
    // so that a shard stopped now is told apart from one that never started.
    let mut writer = TableWriter::start(table_path.clone(), &axes)?;
    write_atomically(&manifest_path, &serde_json::to_string_pretty(&manifest)?)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads.unwrap_or(0))
        .build()?;
    if !req.quiet && !req.json {
        eprintln!(
            "sweep: {} of {} points of {name} on {} thread(s), into {}",
            owned.len(),
            points.len(),
            pool.current_num_threads(),
            req.out.display()
        );
    }
    let bar = if req.quiet || req.json {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(owned.len() as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} points, {elapsed} elapsed, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut missing = Vec::new();
    let chunk = CHUNK_PER_THREAD * pool.current_num_threads().max(1);
    for part in owned.chunks(chunk) {
        // `None`: not computed (an interruption was requested before or during its run).
        let results: Vec<Option<PointResult>> = pool.install(|| {
            part.par_iter()
                .map(|&i| {
                    if twinlab_lab::twin::interrupt_requested() {
                        return None;
                    }
                    let r = point_scenario(&base, &axes, &points[i])
                        .map_err(|e| e.to_string())
                        .and_then(|sc| robot.evaluate(&sc).map_err(|e| e.to_string()));
                    bar.inc(1);
                    if twinlab_lab::twin::interrupt_requested() {
                        return None;
                    }
                    Some(r)
                })
                .collect()
        });
        if manifest.metrics.is_empty() {
            if let Some(m) = results.iter().flatten().find_map(|r| r.as_ref().ok()) {
                manifest.metrics = m.iter().map(|(n, _)| n.clone()).collect();
            }
        }
        let mut rows = Vec::new();
        let notes = robot.metric_notes();
        for (&i, r) in part.iter().zip(&results) {
            let Some(r) = r else {
                missing.push(i);
                continue;
            };
            let mut row = vec![cell(i as f64)];
            row.extend(points[i].iter().map(|x| cell(*x)));
            for (k, metric) in manifest.metrics.iter().enumerate() {
                let v = r.as_ref().ok().and_then(|v| v.get(k)).map(|x| x.1);
                if let Some(v) = v.filter(|v| !v.is_finite()) {
                    let note = notes.iter().find(|(m, _)| m == metric);
                    let reason = match note {
                        Some((_, why)) if v.is_nan() => why.to_string(),
                        _ => format!("the robot's value was {v}, not a finite number"),
                    };
                    manifest.undefined.push(UndefinedValue {
                        point: i,
                        metric: metric.clone(),
                        reason,
                    });
                }
                row.push(cell(v.filter(|v| v.is_finite()).unwrap_or(f64::NAN)));
            }
            if let Err(e) = r {
                manifest.failed.push(FailedPoint {
                    point: i,
                    error: e.clone(),
                });
            }
            rows.push(row);
        }
        manifest.points_done += rows.len();
        writer.append(&manifest.metrics, &rows)?;
    }
    bar.finish_and_clear();
    let interrupted = twinlab_lab::twin::interrupt_requested();
    manifest.finished = now();
    manifest.partial = !missing.is_empty() || interrupted;
    manifest.interrupted =
        interrupted.then(|| "interrupted by a signal (SIGINT or SIGTERM)".into());
    manifest.missing = missing;
    write_atomically(&manifest_path, &serde_json::to_string_pretty(&manifest)?)?;
    let mut files = vec![
        table_path.display().to_string(),
        manifest_path.display().to_string(),
    ];
    let whole_grid = shard.is_whole() && matches!(design, Design::Grid { .. });
    if req.parquet || whole_grid {
        let cols = read_columns(&table_path)?;
        if req.parquet {
            files.push(write_table_parquet(&table_path, &cols, &manifest)?);
        }
        if whole_grid {
            files.extend(draw(name, &manifest, &cols, req.out)?);
        }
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
