//! `twinlab merge DIR…`: the shards of one sweep joined into its table, checked first —
//! every manifest must agree on the sweep, no point may be missing (unless
//! `--allow-partial`), and a point found twice must have the same row both times. The
//! merged table is the one the same sweep writes unsharded, byte for byte.

use crate::output::{draw, host_name, now, say, write_atomically};
use anyhow::{anyhow, bail, Context, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use twinlab_lab::sweep::{Manifest, Shard};
use twinlab_lab::Column;

/// `twinlab merge DIR…`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard output directories (or manifest files).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Where the merged table, manifest and figures go.
    #[arg(long, default_value = "merged")]
    pub out: PathBuf,
    /// Write the table even if points are missing (the manifest lists them).
    #[arg(long)]
    pub allow_partial: bool,
    /// Print the merged manifest as JSON instead of the summary.
    #[arg(long)]
    pub json: bool,
}

impl MergeArgs {
    /// Joins the shards.
    pub fn run(self) -> Result<()> {
        merge(&self.parts, &self.out, self.allow_partial, self.json)
    }
}

/// The manifests in `paths`: each a manifest file, or a directory holding `manifest*.json`.
fn manifest_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_file() {
            files.push(p.clone());
            continue;
        }
        let entries = std::fs::read_dir(p).with_context(|| format!("reading {}", p.display()))?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|f| {
                f.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("manifest") && n.ends_with(".json"))
            })
            .collect();
        if found.is_empty() {
            bail!(
                "{}: no manifest*.json (is it a sweep's output directory?)",
                p.display()
            );
        }
        found.sort();
        files.append(&mut found);
    }
    Ok(files)
}

/// A manifest's text, read with a bound (64 MiB) like every input.
fn twinlab_sim_read(path: &Path) -> Result<String> {
    twinlab_lab::scenario::read_bounded(path, 64 << 20)
        .map_err(|e| anyhow!("reading {}: {e}", path.display()))
}

fn read_manifest(path: &Path) -> Result<Manifest> {
    let text = twinlab_sim_read(path)?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a sweep manifest", path.display()))
}

/// One table's rows by point index, as the fields were written, every cell checked: the
/// point index a whole number below `total`, every other cell a number (`NaN` allowed), the
/// axis values those of the sweep's design at that point (`expected[point]`, as the sweep
/// writes them), and the file ending with a whole row. Errors name the file, the line and
/// the column.
fn read_rows(
    path: &Path,
    header: &[String],
    expected: &[Vec<String>],
) -> Result<Vec<(usize, Vec<String>)>> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    if !bytes.is_empty() && !bytes.ends_with(b"\n") {
        bail!(
            "{}: the last line is cut short (the file does not end with a whole row): the table was not written to the end",
            path.display()
        );
    }
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    let got: Vec<String> = r
        .headers()
        .with_context(|| format!("{}: line 1", path.display()))?
        .iter()
        .map(String::from)
        .collect();
    if got != header {
        bail!(
            "{}: line 1: columns {:?} differ from the manifest's {:?}",
            path.display(),
            got,
            header
        );
    }
    let mut rows = Vec::new();
    for (k, rec) in r.records().enumerate() {
        let line = k + 2;
        let at = |column: &str| format!("{}: line {line}, column `{column}`", path.display());
        let rec = rec.with_context(|| format!("{}: line {line}", path.display()))?;
        let fields: Vec<String> = rec.iter().map(String::from).collect();
        let point = fields[0]
            .parse::<usize>()
            .ok()
            .filter(|p| *p < expected.len())
            .ok_or_else(|| {
                anyhow!(
                    "{}: `{}` is not a point of the sweep (0 to {})",
                    at("point"),
                    short(&fields[0]),
                    expected.len().saturating_sub(1)
                )
            })?;
        for (c, (name, cell)) in header.iter().zip(&fields).enumerate().skip(1) {
            if cell.parse::<f64>().map_or(true, |v| v.is_infinite()) {
                bail!("{}: `{}` is not a number", at(name), short(cell));
            }
            if let Some(want) = expected[point].get(c - 1) {
                if cell != want {
                    bail!(
                        "{}: point {point} has {name} = {} here, but the sweep's design gives {want}",
                        at(name),
                        short(cell)
                    );
                }
            }
        }
        rows.push((point, fields));
    }
    Ok(rows)
}

/// A cell as quoted in an error: at most 40 characters.
fn short(cell: &str) -> String {
    match cell.char_indices().nth(40) {
        Some((i, _)) => format!("{}… ({} characters)", &cell[..i], cell.chars().count()),
        None => cell.to_string(),
    }
}

/// The table a manifest names, which must be a file beside it (a manifest cannot point a
/// merge at any other file).
fn table_of(manifest_path: &Path, m: &Manifest) -> Result<PathBuf> {
    let name = Path::new(&m.table);
    let plain = name.components().count() == 1
        && matches!(
            name.components().next(),
            Some(std::path::Component::Normal(_))
        );
    if !plain {
        bail!(
            "{}: table `{}` is not a file name beside the manifest",
            manifest_path.display(),
            short(&m.table)
        );
    }
    Ok(manifest_path.parent().unwrap_or(Path::new(".")).join(name))
}

fn merge(paths: &[PathBuf], out: &Path, allow_partial: bool, json: bool) -> Result<()> {
    let files = manifest_files(paths)?;
    let parts: Vec<(PathBuf, Manifest)> = files
        .iter()
        .map(|f| Ok((f.clone(), read_manifest(f)?)))
        .collect::<Result<_>>()?;
    let (first_path, first) = &parts[0];
    for (path, m) in &parts[1..] {
        if let Some(field) = first.mismatch(m) {
            bail!(
                "{} and {} are not parts of one sweep: their {field} differ",
                first_path.display(),
                path.display()
            );
        }
    }
    let metrics = parts
        .iter()
        .map(|(_, m)| &m.metrics)
        .find(|m| !m.is_empty())
        .cloned()
        .unwrap_or_default();
    let mut header: Vec<String> = vec!["point".into()];
    header.extend(first.axes.iter().map(|a| a.key.clone()));
    // Every point's axis values as the sweep writes them, from the design the manifests
    // agree on.
    let expected: Vec<Vec<String>> = first
        .design
        .points(&first.axes)
        .map_err(|e| anyhow!("{}: {e}", first_path.display()))?
        .iter()
        .map(|p| p.iter().map(|v| format!("{v}")).collect())
        .collect();
    if expected.len() != first.total_points {
        bail!(
            "{}: total_points {} is not the design's {} points",
            first_path.display(),
            first.total_points,
            expected.len()
        );
    }
    let mut rows: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    let mut duplicated = Vec::new();
    for (path, m) in &parts {
        if !m.metrics.is_empty() && m.metrics != metrics {
            bail!(
                "{}: metrics {:?} differ from {:?}",
                path.display(),
                m.metrics,
                metrics
            );
        }
        let table = table_of(path, m)?;
        let mut own_header = header.clone();
        own_header.extend(m.metrics.iter().cloned());
        for (point, mut fields) in read_rows(&table, &own_header, &expected)? {
            // A part whose every point failed has no metric columns: NaN, as the sweep writes.
            fields.resize(header.len() + metrics.len(), "NaN".into());
            match rows.get(&point) {
                Some(existing) if *existing != fields => bail!(
                    "point {point} appears twice with different rows (again in {})",
                    table.display()
                ),
                Some(_) => duplicated.push(point),
                None => {
                    rows.insert(point, fields);
                }
            }
        }
    }
    header.extend(metrics.iter().cloned());
    let missing: Vec<usize> = (0..first.total_points)
        .filter(|p| !rows.contains_key(p))
        .collect();
    let list = |v: &[usize]| {
        let shown: Vec<String> = v.iter().take(20).map(|p| p.to_string()).collect();
        format!(
            "{}{}",
            shown.join(", "),
            if v.len() > 20 {
                format!(", … ({} in all)", v.len())
            } else {
                String::new()
            }
        )
    };
    if !duplicated.is_empty() {
        eprintln!(
            "duplicated points (identical rows, kept once): {}",
            list(&duplicated)
        );
    }
    if !missing.is_empty() && !allow_partial {
        bail!(
            "{} of {} points are missing: {} (run their shards again, or merge with --allow-partial)",
            missing.len(),
            first.total_points,
            list(&missing)
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let table = Manifest::table_name(&first.robot, &Shard::WHOLE);
    let table_path = out.join(&table);
    let mut w = csv::Writer::from_path(&table_path)
        .with_context(|| format!("creating {}", table_path.display()))?;
    w.write_record(&header)?;
    for fields in rows.values() {
        w.write_record(fields)?;
    }
    w.flush()
        .with_context(|| format!("writing {}", table_path.display()))?;
    let mut hosts: Vec<String> = parts.iter().map(|(_, m)| m.host.clone()).collect();
    hosts.sort();
    hosts.dedup();
    let mut failed: Vec<_> = parts.iter().flat_map(|(_, m)| m.failed.clone()).collect();
    failed.sort_by_key(|f| f.point);
    failed.dedup_by_key(|f| f.point);
    let mut undefined: Vec<_> = parts
        .iter()
        .flat_map(|(_, m)| m.undefined.clone())
        .collect();
    undefined.sort_by(|a, b| (a.point, &a.metric).cmp(&(b.point, &b.metric)));
    undefined.dedup();
    let merged = Manifest {
        shard: Shard::WHOLE,
        command_line: twinlab_lab::provenance::command_line(),
        host: format!("{} (merged on {})", hosts.join(", "), host_name()),
        started: parts
            .iter()
            .map(|(_, m)| m.started.clone())
            .min()
            .unwrap_or_default(),
        finished: now(),
        table: table.clone(),
        metrics: metrics.clone(),
        points_done: rows.len(),
        failed,
        undefined,
        partial: !missing.is_empty(),
        interrupted: None,
        missing: missing.clone(),
        ..first.clone()
    };
    let manifest_path = out.join(Manifest::file_name(&Shard::WHOLE));
    write_atomically(&manifest_path, &serde_json::to_string_pretty(&merged)?)?;
    // The figures, from the merged values.
    let cols: Vec<Column> = header
        .iter()
        .enumerate()
        .map(|(k, name)| Column {
            name: name.clone(),
            values: rows
                .values()
                .map(|f| f[k].parse::<f64>().unwrap_or(f64::NAN))
                .collect(),
        })
        .collect();
    let mut files = vec![
        table_path.display().to_string(),
        manifest_path.display().to_string(),
    ];
    if parts.iter().any(|(path, m)| {
        path.parent()
            .unwrap_or(Path::new("."))
            .join(&m.table)
            .with_extension("parquet")
            .exists()
    }) {
        files.push(crate::output::write_table_parquet(
            &table_path,
            &cols,
            &merged,
        )?);
    }
    files.extend(draw(&first.robot, &merged, &cols, out)?);
    if json {
        say(&serde_json::to_string_pretty(&merged)?);
    } else {
        say(&format!(
            "merged {} part(s): {} of {} points{}",
            parts.len(),
            rows.len(),
            first.total_points,
            if missing.is_empty() {
                String::new()
            } else {
                format!(", {} missing: {}", missing.len(), list(&missing))
            }
        ));
        say(&format!("wrote {}", files.join(", ")));
    }
    Ok(())
}
