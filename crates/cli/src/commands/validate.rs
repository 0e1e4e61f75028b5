//! `twinlab validate`: every robot's model-vs-physics report section, written as one
//! report (Markdown, SVG figures, CSV tables), the index rewritten after every robot so
//! that an interrupted validation leaves a partial report.

use crate::args::flat_keys;
use crate::output::{say, write_csv, write_figure};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use twinlab_lab::twin::interrupt_requested;
use twinlab_lab::{LabRobot, Registry, ReportSection};

/// `twinlab validate [ROBOT|all]`.
#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// Robot name, or `all`.
    #[arg(default_value = "all")]
    pub robot: String,
    /// Report directory.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Print what was written, per robot, as JSON (files, seconds, provenance).
    #[arg(long)]
    pub json: bool,
    /// Draw the reports' random numbers from this seed instead of the fixed ones (each
    /// robot's report says which it draws).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// The report's opening: the command, the build, and the seeds every report draws from.
fn header(robots: &[&dyn LabRobot], seed: Option<u64>) -> String {
    let drawn: Vec<String> = robots
        .iter()
        .filter_map(|r| {
            let seeds = r.report_seeds(seed);
            let list: Vec<String> = seeds
                .iter()
                .map(|(what, s)| format!("{what} {s}"))
                .collect();
            (!list.is_empty()).then(|| format!("{}'s {}", r.name(), list.join(", ")))
        })
        .collect();
    let seeds = match (drawn.is_empty(), seed) {
        (true, _) => "nowhere: no run draws any".to_string(),
        (false, Some(s)) => format!(
            "seed {s} (`--seed`): {}; no other run draws any",
            drawn.join("; ")
        ),
        (false, None) => format!("fixed seeds: {}; no other run draws any", drawn.join("; ")),
    };
    format!(
        include_str!("../../templates/validate_header.md"),
        command = twinlab_lab::provenance::command_line().join(" "),
        provenance = twinlab_lab::provenance::markdown(),
        seeds = seeds,
    )
}

/// One robot's section into the index, its figures and tables into `out`: the files written.
fn write_section(
    index: &mut String,
    robot: &dyn LabRobot,
    section: &ReportSection,
    out: &Path,
) -> Result<Vec<String>> {
    let mut files = Vec::new();
    let heading = if interrupt_requested() {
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
    index.push_str(&format!(
        "\n<details><summary>scenario</summary>\n\n```toml\n{}\n```\n</details>\n\n",
        flat_keys(&robot.default_scenario()).join("\n")
    ));
    Ok(files)
}

impl ValidateArgs {
    /// Validates the robots asked, one after the other.
    pub fn run(self, registry: &Registry) -> Result<()> {
        let (out, quiet, json) = (&self.out, self.quiet || self.json, self.json);
        let started = std::time::Instant::now();
        let mut done = Vec::new();
        let robots: Vec<&dyn LabRobot> = if self.robot == "all" {
            registry.robots().iter().map(|r| r.as_ref()).collect()
        } else {
            vec![registry.robot(&self.robot)?]
        };
        let _scope = twinlab_lab::twin::simulating();
        if !quiet {
            let names: Vec<&str> = robots.iter().map(|r| r.name()).collect();
            eprintln!("validate: {} into {}", names.join(", "), out.display());
        }
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let mut index = header(&robots, self.seed);
        let index_path = out.join("index.md");
        let write_index = |index: &str| {
            std::fs::write(&index_path, index)
                .with_context(|| format!("writing {}", index_path.display()))
        };
        for (i, r) in robots.iter().enumerate() {
            let (n, name) = (robots.len(), r.name());
            if interrupt_requested() {
                index.push_str(&format!(
                    "\n**Interrupted**: `{name}` and the robots after it were not validated.\n"
                ));
                write_index(&index)?;
                break;
            }
            if !quiet {
                // Progress on stderr: stdout stays the summary (or the JSON).
                eprintln!("[{}/{n}] validating {name} …", i + 1);
            }
            let robot_started = std::time::Instant::now();
            let section = match self.seed {
                Some(s) => r.validate_seeded(s),
                None => r.validate(),
            };
            let section = match section {
                Ok(section) => section,
                // Runs cut short by the signal can leave a validation without the data it
                // needs: that is the interruption, not a failure of the validation.
                Err(e) if interrupt_requested() => {
                    index.push_str(&format!(
                        "\n**Interrupted** during `{name}` (its validation could not finish: {e}); it and the robots after it were not validated.\n"
                    ));
                    write_index(&index)?;
                    break;
                }
                Err(e) => return Err(e.into()),
            };
            let files = write_section(&mut index, *r, &section, out)?;
            write_index(&index)?;
            let seconds = robot_started.elapsed().as_secs_f64();
            if !quiet {
                let total = started.elapsed().as_secs_f64();
                eprintln!(
                    "[{}/{n}] {name} done in {seconds:.1} s ({total:.0} s so far)",
                    i + 1
                );
            }
            done.push(serde_json::json!({ "robot": name, "seconds": seconds, "files": files }));
        }
        if json {
            say(&serde_json::to_string_pretty(&serde_json::json!({
                "report": index_path.display().to_string(),
                "robots": done,
                "interrupted": interrupt_requested(),
                "provenance": twinlab_lab::provenance::json(),
            }))?);
        } else if !quiet {
            say(&format!("wrote {}", index_path.display()));
        }
        Ok(())
    }
}
