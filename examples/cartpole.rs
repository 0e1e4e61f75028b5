//! The cart-pole twin end to end: `cargo run --release --example cartpole -- --help`.
//!
//! Loads `assets/cartpole.urdf` into Rapier, balances it from a tilted start with an LQR
//! designed on the analytic model (or a cascaded PID), runs the analytic model beside it
//! under the same controller, writes `cartpole.rrd` (open with `rerun cartpole.rrd`) and
//! `cartpole.summary.json`, and prints the summary. `--sweep` adds the table of where the
//! linearisation stops holding.

use anyhow::{Context, Result};
use clap::Parser;
use std::path::PathBuf;
use twinlab::robots::cartpole::{
    first_angle_exceeding, linearisation_sweep, recoverable_angle, summary_markdown, sweep_table,
    CartPoleScenario, ControllerKind, Experiment, SweepSettings,
};
use twinlab::robots::scenario;

#[derive(Parser, Debug)]
#[command(about = "Cart-pole digital twin: Rapier physics vs the analytic model under LQR or PID")]
#[command(
    after_help = "Examples:\n  cargo run --release --example cartpole\n  cargo run --release --example cartpole -- --theta0 0.4 --force-limit 20\n  cargo run --release --example cartpole -- --controller pid --out pid.rrd\n  cargo run --release --example cartpole -- --set lqr.q=[1,50,1,1] --set lqr.r=0.5\n  cargo run --release --example cartpole -- --sweep"
)]
struct Args {
    /// Scenario file (TOML); flags below override it.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Override any scenario key, e.g. `--set initial.theta_dot=0.5` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Initial pole angle from upright (rad).
    #[arg(long)]
    theta0: Option<f64>,
    /// Initial cart position (m).
    #[arg(long)]
    x0: Option<f64>,
    /// Simulated duration (s).
    #[arg(long)]
    duration: Option<f64>,
    /// Force limit (N).
    #[arg(long)]
    force_limit: Option<f64>,
    /// Controller: lqr or pid.
    #[arg(long, value_parser = ["lqr", "pid"])]
    controller: Option<String>,
    /// Output recording.
    #[arg(long, default_value = "cartpole.rrd")]
    out: PathBuf,
    /// Also print (and store in the summary) the linearisation-validity sweep.
    #[arg(long)]
    sweep: bool,
    /// Print the valid scenario keys and exit.
    #[arg(long)]
    list_keys: bool,
}

/// Prints to stdout; a closed pipe (e.g. `| head`) ends printing quietly instead of
/// panicking.
fn say(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{text}");
}

fn main() -> std::process::ExitCode {
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<()> {
    let mut sc: CartPoleScenario = match &args.scenario {
        Some(p) => scenario::load(p)?,
        None => CartPoleScenario::default(),
    };
    if args.list_keys {
        say(&scenario::valid_keys(&sc).join("\n"));
        return Ok(());
    }
    for s in &args.set {
        sc = scenario::apply_override(&sc, s)?;
    }
    if let Some(v) = args.theta0 {
        sc.initial.theta = v;
    }
    if let Some(v) = args.x0 {
        sc.initial.x = v;
    }
    if let Some(v) = args.duration {
        sc.duration = v;
    }
    if let Some(v) = args.force_limit {
        sc.force_limit = v;
    }
    if let Some(c) = &args.controller {
        sc.controller = if c == "pid" {
            ControllerKind::Pid
        } else {
            ControllerKind::Lqr
        };
    }
    let exp = Experiment::new(sc.clone())?;
    let rec = twinlab::record::Recorder::create("twinlab_cartpole", &args.out)?;
    let result = exp.run_plants(Some(&rec), true);
    // Flush what was recorded even if the run stopped early.
    let path = rec.finish()?;
    let result = result?;
    say(&summary_markdown(&result.summary));
    let mut json = serde_json::to_value(&result.summary)?;
    if args.sweep {
        let settings = SweepSettings::default();
        let angles: Vec<f64> = (1..=60).map(|a| a as f64).collect();
        let rows = linearisation_sweep(&sc, &angles, &settings)?;
        say(&format!(
            "\nWhere the linearisation stops holding (LQR, force limit {} N):\n",
            sc.force_limit
        ));
        say(&sweep_table(&rows));
        let first = first_angle_exceeding(&rows, 0.10);
        let rec_angle = recoverable_angle(&sc, &settings, 1.0, 89.0, 0.1)?;
        let deg = |v: Option<f64>| v.map(|a| format!("{a:.1}°")).unwrap_or_else(|| "—".into());
        say(&format!(
            "linear-model error first exceeds 10% at θ0 = {}",
            deg(first)
        ));
        say(&format!(
            "largest initial angle the LQR recovers on the physics: {}",
            deg(rec_angle)
        ));
        json["sweep"] = serde_json::json!({
            "settings": settings,
            "rows": rows,
            "first_angle_linear_error_over_10_percent_deg": first,
            "recoverable_angle_deg": rec_angle,
        });
    }
    let summary_path = path.with_extension("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("writing {}", summary_path.display()))?;
    say(&format!(
        "\nwrote {} (open with `rerun {}`) and {}",
        path.display(),
        path.display(),
        summary_path.display()
    ));
    Ok(())
}
