//! `twinlab generate-urdf`: a robot's URDF written from its parameter file, for the robots
//! whose URDF is generated.

use super::write_text_or_print;
use anyhow::{bail, Result};
use std::path::PathBuf;
use twinlab_lab::{LabRobot, Registry};

/// `twinlab generate-urdf [ROBOT]`.
#[derive(clap::Args, Debug)]
pub struct GenerateUrdfArgs {
    /// The robot (default: the registry's one robot whose URDF is generated).
    pub robot: Option<String>,
    /// Parameter file (default: the robot's own, under `assets/`).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// URDF to write (`-` for standard output; default: the robot's own, under `assets/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A variant of the robot's URDF (the robot lists its variants in the error for an
    /// unknown one).
    #[arg(long)]
    pub variant: Option<String>,
    /// The `ideal` variant: the same as `--variant ideal`.
    #[arg(long, conflicts_with = "variant")]
    pub ideal: bool,
}

impl GenerateUrdfArgs {
    /// Writes the URDF.
    pub fn run(self, registry: &Registry) -> Result<()> {
        let robot = match &self.robot {
            Some(name) => registry.robot(name)?,
            None => only_generated(registry)?,
        };
        let variant = self.variant.or(self.ideal.then(|| "ideal".to_string()));
        let Some(generated) = robot.generate_urdf(self.params.as_deref(), variant.as_deref())
        else {
            bail!(
                "{}: its URDF is not generated from a parameter file",
                robot.name()
            );
        };
        let generated = generated?;
        let out = self.out.unwrap_or(generated.default_out);
        let what = format!("from {}", generated.params.display());
        write_text_or_print(&generated.text, &out, &what)
    }
}

/// The one robot of `registry` whose URDF is generated.
fn only_generated(registry: &Registry) -> Result<&dyn LabRobot> {
    let generated: Vec<&dyn LabRobot> = registry
        .robots()
        .iter()
        .map(|r| r.as_ref())
        .filter(|r| r.generate_urdf(None, None).is_some())
        .collect();
    match generated[..] {
        [one] => Ok(one),
        [] => bail!("no robot of this lab has a generated URDF"),
        _ => {
            let names: Vec<&str> = generated.iter().map(|r| r.name()).collect();
            bail!(
                "several robots have a generated URDF ({}): name one",
                names.join(", ")
            )
        }
    }
}
