//! `twinlab run`: one scenario, its recording, summary and tables.

use crate::args::{build_scenario, flat_keys, ScenarioArgs};
use crate::output::{check_writable, say, write_csv, write_parquet};
use anyhow::{Context, Result};
use std::path::PathBuf;
use twinlab_lab::Registry;

/// `twinlab run ROBOT`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Robot name.
    pub robot: String,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Recording to write (default `<robot>.rrd`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the time series as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Also write the time series as Parquet (units in the field metadata, the
    /// scenario and provenance in the schema's).
    #[arg(long)]
    pub parquet: Option<PathBuf>,
    /// The seed of the run's random numbers (`--set seed=…`, for robots that draw any).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print the summary as JSON instead of Markdown.
    #[arg(long)]
    pub json: bool,
    /// Print every scenario key with its default and exit.
    #[arg(long)]
    pub list_keys: bool,
    /// Keep every control tick in the tables (`--csv`, `--parquet`) however long the run:
    /// past 131,072 ticks a run thins them to keep its memory flat, and this keeps them
    /// whole (memory grows with the duration).
    #[arg(long)]
    pub whole: bool,
}

impl RunArgs {
    /// Runs the scenario: every output is checked before the run, so that a bad path fails
    /// at once, and written after it (a recording also when the run fails).
    pub fn run(self, registry: &Registry) -> Result<()> {
        let robot = registry.robot(&self.robot)?;
        let name = robot.name();
        if self.list_keys {
            say(&flat_keys(&robot.default_scenario()).join("\n"));
            return Ok(());
        }
        let scenario = ScenarioArgs {
            set: (self.scenario.set.iter().cloned())
                .chain(self.seed.map(|s| format!("seed={s}")))
                .collect(),
            ..self.scenario
        };
        let sc = build_scenario(robot, &scenario)?;
        let (csv, parquet, json) = (self.csv, self.parquet, self.json);
        let out = self
            .out
            .unwrap_or_else(|| PathBuf::from(format!("{name}.rrd")));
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
        let history = match self.whole {
            true => twinlab_lab::history::History::Whole,
            false => twinlab_lab::history::History::default(),
        };
        let result = robot.run_keeping(&sc, Some(&out), history)?;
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
