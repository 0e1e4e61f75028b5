//! `twinlab linearize`: A, B, the gain and the closed-loop poles from each source, side by
//! side, and how far the sources differ.

use crate::args::{build_scenario, ScenarioArgs};
use crate::output::{matrix, max_diff, say};
use anyhow::Result;
use twinlab_lab::{LinearizationSource, Registry};

/// `twinlab linearize ROBOT`.
#[derive(clap::Args, Debug)]
pub struct LinearizeArgs {
    /// Robot name.
    pub robot: String,
    /// analytic, seed, physics or all.
    #[arg(long, default_value = "all", value_parser = ["analytic", "seed", "physics", "all"])]
    pub source: String,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

impl LinearizeArgs {
    /// Prints (or writes as JSON) every asked linearisation and their differences.
    pub fn run(self, registry: &Registry) -> Result<()> {
        let robot = registry.robot(&self.robot)?;
        let (source, json) = (self.source.as_str(), self.json);
        let sc = build_scenario(robot, &self.scenario)?;
        let sources: Vec<LinearizationSource> = match source {
            "analytic" => vec![LinearizationSource::Analytic],
            "seed" => vec![LinearizationSource::Seed],
            "physics" => vec![LinearizationSource::Physics],
            _ => robot.linearization_sources(),
        };
        let outs = robot.linearizations(&sc, &sources)?;
        let reference = &outs[0];
        // Only sources with the same states and inputs are compared; otherwise the reason is
        // given instead of numbers (a physics that takes a torque where its models take an
        // acceleration reference, say).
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
            if let Some(label) = o.gain_label() {
                say(&label);
            }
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
}
