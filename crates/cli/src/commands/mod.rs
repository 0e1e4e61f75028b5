//! The subcommands: one file each, its clap arguments with its own `run`.

mod bench;
mod export;
mod generate_urdf;
mod identify;
mod linearize;
mod merge;
mod run;
mod sweep;
mod validate;

pub use identify::NotConverged;

use anyhow::Result;
use clap::{Parser, Subcommand};
use twinlab_lab::Registry;

/// The `twinlab` command line.
#[derive(Parser, Debug)]
#[command(
    name = "twinlab",
    version,
    about = "Digital twins of textbook robots: Rapier physics vs the textbook models",
    after_help = include_str!("../../help/twinlab.txt")
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands and their arguments.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run one scenario: physics and models in lockstep, a Rerun recording, a summary.
    #[command(after_help = include_str!("../../help/run.txt"))]
    Run(run::RunArgs),
    /// Run every model-vs-physics comparison and write a report (Markdown, SVG, CSV).
    #[command(after_help = include_str!("../../help/validate.txt"))]
    Validate(validate::ValidateArgs),
    /// Sweep scenario keys on a grid or a sampled design; write CSV, a manifest, figures.
    #[command(after_help = include_str!("../../help/sweep.txt"))]
    Sweep(sweep::SweepArgs),
    /// Join the shards of a sweep (their output directories or manifests) into its table.
    #[command(after_help = include_str!("../../help/merge.txt"))]
    Merge(merge::MergeArgs),
    /// A, B, K and closed-loop poles from one or all sources, side by side.
    #[command(after_help = include_str!("../../help/linearize.txt"))]
    Linearize(linearize::LinearizeArgs),
    /// Write a robot's URDF from its parameter file (the robots whose URDF is generated; the
    /// committed URDF is this output, and a test checks it).
    #[command(name = "generate-urdf", after_help = include_str!("../../help/generate_urdf.txt"))]
    GenerateUrdf(generate_urdf::GenerateUrdfArgs),
    /// Write a robot for a peer engine: `mjcf` is MuJoCo's format (the same tree, inertials,
    /// joints, limits and actuators as the URDF and scenario).
    #[command(after_help = include_str!("../../help/export.txt"))]
    Export(export::ExportArgs),
    /// Steps per second, real-time factor, time per step in physics, controller, recording.
    #[command(after_help = include_str!("../../help/bench.txt"))]
    Bench(bench::BenchArgs),
    /// Fit scenario keys to a log: fitted values with 95% intervals, what the log cannot
    /// identify and why, held-out scores, and a calibrated scenario for `run --scenario`
    #[command(after_help = include_str!("../../help/identify.txt"))]
    Identify(identify::IdentifyArgs),
}

impl Command {
    /// The robot the command names, if it names one (`validate` may say `all`).
    pub fn robot(&self) -> Option<&str> {
        match self {
            Command::Run(a) => Some(&a.robot),
            Command::Sweep(a) => Some(&a.robot),
            Command::Linearize(a) => Some(&a.robot),
            Command::Bench(a) => Some(&a.robot),
            Command::Export(a) => Some(&a.robot),
            Command::Identify(a) => Some(&a.robot),
            Command::GenerateUrdf(a) => a.robot.as_deref(),
            Command::Validate(a) => Some(a.robot.as_str()).filter(|r| *r != "all"),
            Command::Merge(_) => None,
        }
    }

    /// Runs the command over the robots of `registry`.
    pub fn run(self, registry: &Registry) -> Result<()> {
        match self {
            Command::Run(a) => a.run(registry),
            Command::Validate(a) => a.run(registry),
            Command::Sweep(a) => a.run(registry),
            Command::Merge(a) => a.run(),
            Command::Linearize(a) => a.run(registry),
            Command::GenerateUrdf(a) => a.run(registry),
            Command::Export(a) => a.run(registry),
            Command::Bench(a) => a.run(registry),
            Command::Identify(a) => a.run(registry),
        }
    }
}

/// `text` written to `out`, or printed when `out` is `-`; says what was written.
fn write_text_or_print(text: &str, out: &std::path::Path, what: &str) -> Result<()> {
    use anyhow::Context;
    if out == std::path::Path::new("-") {
        print!("{text}");
    } else {
        std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {} ({what})", out.display());
    }
    Ok(())
}
