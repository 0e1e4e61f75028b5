//! `twinlab export mjcf`: a robot for a peer engine.

use super::write_text_or_print;
use crate::args::{build_scenario, ScenarioArgs};
use anyhow::Result;
use std::path::PathBuf;
use twinlab_lab::Registry;

/// `twinlab export FORMAT ROBOT`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// The format.
    #[arg(value_parser = ["mjcf"])]
    pub format: String,
    /// Robot name.
    pub robot: String,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// File to write (`-`, the default, for standard output).
    #[arg(long, default_value = "-")]
    pub out: PathBuf,
}

impl ExportArgs {
    /// Writes the robot's MJCF document to a file or standard output.
    pub fn run(self, registry: &Registry) -> Result<()> {
        let robot = registry.robot(&self.robot)?;
        let text = robot.export_mjcf(&build_scenario(robot, &self.scenario)?)?;
        write_text_or_print(&text, &self.out, &format!("{} MJCF", robot.name()))
    }
}
