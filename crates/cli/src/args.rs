//! The scenario selection the subcommands share, and the scenario those arguments make.

use anyhow::{anyhow, Result};
use std::path::PathBuf;
use twinlab_lab::scenario::apply_override_value;
use twinlab_lab::LabRobot;

/// Scenario selection shared by the subcommands that run one.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ScenarioArgs {
    /// Scenario file (TOML); keys not in it keep their defaults.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Override a scenario key, e.g. `--set initial.theta=0.3` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Simulated duration (s); the same as `--set duration=…`.
    #[arg(long)]
    pub duration: Option<f64>,
}

/// Default scenario, then the file, then `--duration`, then every `--set` (types and keys
/// checked; ranges are checked by the command that builds the experiment from it, once).
pub fn build_scenario(robot: &dyn LabRobot, args: &ScenarioArgs) -> Result<toml::Value> {
    let mut v = match &args.scenario {
        Some(path) => {
            let text = twinlab_lab::scenario::read_toml_text(path)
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
    Ok(v)
}

/// Every key of a scenario tree as `dotted.key = value`, one line each.
pub fn flat_keys(v: &toml::Value) -> Vec<String> {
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
    let mut out = Vec::new();
    flat("", v, &mut out);
    out
}
