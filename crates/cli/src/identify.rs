//! `twinlab identify`: the fit and its output directory.
//!
//! `DIR/index.md` is written last, through a rename: a directory whose fit failed or was cut
//! short has no `index.md` (a stale one from an earlier fit is removed before the fit
//! starts), so it never looks complete.

use crate::output::{say, write_atomically, write_figure};
use anyhow::{Context, Result};
use std::io::IsTerminal;
use std::path::Path;
use twinlab_lab::identify::{Report, Settings};
use twinlab_lab::{Figure, LabRobot};

fn number(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.5}")
    } else {
        "—".into()
    }
}

/// The Markdown report.
pub fn markdown(report: &Report, log: &Path, command: &str) -> String {
    let flight = report.noise.is_empty() && report.cost[0].is_nan();
    let mut md = if flight {
        format!(
            "# identify {}: {}\n\n`{command}`\n\nLog: `{}`; {} airborne samples fitted, {} held out; the latency on a 5 ms grid of {} values (its first guess, the commands' cross-correlation with the specific force, in the `nominal` column), the rest by linear least squares ({} degrees of freedom). `nominal` of the hover command: the mean airborne command.\n\n",
            report.robot,
            report.against,
            log.display(),
            report.samples[0],
            report.samples[1],
            report.iterations,
            report.dof
        )
    } else {
        format!(
        "# identify {}: {} against the log\n\n`{command}`\n\nLog: `{}`; {} samples fitted in {} segments, {} held out in {}; {} residuals, {} degrees of freedom; {} iterations, {} replays of the fitted part; weighted cost {:.4e} at the start → {:.4e}.\n\n",
        report.robot,
        report.against,
        log.display(),
        report.samples[0],
        report.segments[0],
        report.samples[1],
        report.segments[1],
        report.residuals,
        report.dof,
        report.iterations,
        report.evaluations,
        report.cost[0],
        report.cost[1],
        )
    };
    let guessed = report.parameters.iter().any(|p| p.first_guess.is_some());
    md += if guessed {
        "| key | nominal | first guess | fitted | 95% interval | identifiable |\n|---|---|---|---|---|---|\n"
    } else {
        "| key | nominal | fitted | 95% interval | identifiable |\n|---|---|---|---|---|\n"
    };
    for p in &report.parameters {
        let (fitted, interval) = if p.identifiable {
            (
                number(p.fitted),
                format!("{} – {}", number(p.interval[0]), number(p.interval[1])),
            )
        } else {
            ("—".into(), "—".into())
        };
        let guess = match (guessed, p.first_guess) {
            (false, _) => String::new(),
            (true, Some(g)) => format!(" {} |", number(g)),
            (true, None) => " — |".into(),
        };
        md += &format!(
            "| `{}` ({}) | {} |{guess} {} | {} | {} |\n",
            p.key,
            p.unit,
            number(p.nominal),
            fitted,
            interval,
            p.reason.as_deref().unwrap_or("yes")
        );
    }
    md += if flight {
        "\nSingular values of the vertical fit's regressors, scaled to one unit of command per rotor and 1 m/s: "
    } else {
        "\nSingular values of the Jacobian, each column scaled by its key's range: "
    };
    md += &report
        .singular_values
        .iter()
        .map(|s| format!("{s:.3e}"))
        .collect::<Vec<_>>()
        .join(", ");
    md += ".\n\nCorrelation of the fitted keys:\n\n| | ";
    let correlated = report.correlation.len();
    md += &report
        .parameters
        .iter()
        .take(correlated)
        .map(|p| format!("`{}`", p.key))
        .collect::<Vec<_>>()
        .join(" | ");
    md += " |\n|---|";
    md += &"---|".repeat(correlated);
    md += "\n";
    for (p, row) in report.parameters.iter().zip(&report.correlation) {
        md += &format!(
            "| `{}` | {} |\n",
            p.key,
            row.iter()
                .map(|c| format!("{c:.3}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    let held_out = if flight {
        "Held out (not fitted): the body-z specific force, a hover model (f = g) before and the fit after"
    } else {
        "Held out (not fitted)"
    };
    for (title, scores) in [(held_out, &report.holdout)] {
        if scores.is_empty() {
            continue;
        }
        let how = if flight {
            ""
        } else {
            ": prediction error of the replayed segments (each from its start state estimated from its own samples, the keys held), before → after the fit"
        };
        md += &format!(
            "\n{title}{how}\n\n| signal | RMSE before | RMSE after | R² before | R² after |\n|---|---|---|---|---|\n"
        );
        for s in scores {
            md += &format!(
                "| {} ({}) | {:.4e} | {:.4e} | {:.4} | {:.4} |\n",
                s.signal, s.unit, s.rmse_before, s.rmse_after, s.r2_before, s.r2_after
            );
        }
    }
    if !report.noise.is_empty() {
        md += "\nNoise level of each measured state (second differences of the log): ";
        md += &report
            .noise
            .iter()
            .map(|(n, s)| format!("{n} {s:.3e}"))
            .collect::<Vec<_>>()
            .join(", ");
        md += ".\n";
    }
    if let Some(floor) = &report.engine_floor {
        md += &format!(
            "\nEngine floor: this plant is replayed from rest at the log's start, as one segment, and {} replays from starts moved by a thousandth of the noise differ from the fitted one by RMS ",
            floor.replays
        );
        md += &floor
            .spread
            .iter()
            .map(|(n, s)| format!("{n} {s:.3e}"))
            .collect::<Vec<_>>()
            .join(", ");
        md += "; the keys' intervals include what that moves them by (standard error ";
        md += &report
            .parameters
            .iter()
            .zip(&floor.std_error)
            .map(|(p, s)| format!("`{}` {s:.3e}", p.key))
            .collect::<Vec<_>>()
            .join(", ");
        md += ").\n";
        let above = floor
            .spread
            .iter()
            .any(|(n, s)| report.noise.iter().any(|(m, level)| m == n && s > level));
        // On a replay from rest the residuals are the noise plus the floor once the keys
        // are right: a residual variance far above 1 means the fit stopped elsewhere.
        if report.s2 > 4.0 {
            md += &format!(
                "\n**The fit does not reach the log's noise** (residual variance s² = {:.1} in units of the noise). The replay from rest ends far from the log with these keys: the fit has stopped in a local minimum, or this plant cannot follow this log. Its intervals describe that minimum, not the truth.\n",
                report.s2
            );
        }
        if above {
            md += "\n**The floor is above the log's noise.** This replay hangs on contact events that rounding decides (a tyre gripping or slipping), and the intervals, which treat the floor as a small linear disturbance, may be too narrow. A log that keeps away from such events (for the vehicle, a skid pad beyond the grip limit) identifies better.\n";
        }
    }
    md += "\n![held out: logged and predicted](identify.svg)\n";
    md
}

/// A PX4 flight log against the quadrotor's rotor model: the report and the scenario with
/// the one figure that maps onto the twin, the latency.
fn flight_log(
    robot: &dyn LabRobot,
    scenario: &toml::Value,
    log: &Path,
    settings: &Settings,
) -> Result<(Report, toml::Value)> {
    if robot.name() != "quadrotor" {
        anyhow::bail!(
            "--log {}: a PX4 flight log fits the quadrotor, not the {}",
            log.display(),
            robot.name()
        );
    }
    if !settings.keys.is_empty() {
        anyhow::bail!(
            "--fit: a PX4 flight log fits its own set (thrust curve over mass, hover command, drag per mass, latency); leave --fit out"
        );
    }
    let gravity = scenario
        .get("gravity")
        .and_then(|g| g.as_float())
        .unwrap_or(9.81);
    let fit = twinlab_robots::quadrotor::flight_log::identify(log, settings.holdout, gravity)?;
    // Of what the log gives, only the latency maps onto the twin (its rotor count, mass
    // and thrust curve are not this vehicle's).
    let latency_known = fit
        .report
        .parameters
        .iter()
        .any(|p| p.key == "latency" && p.identifiable);
    let calibrated = if latency_known {
        twinlab_lab::identify::with_values(scenario, &["latency".to_string()], &[fit.latency])?
    } else {
        scenario.clone()
    };
    Ok((fit.report, calibrated))
}

/// Runs the fit and writes its directory.
#[allow(clippy::too_many_arguments)]
pub fn identify(
    robot: &dyn LabRobot,
    scenario: &toml::Value,
    log: &Path,
    settings: &Settings,
    noise: Option<(f64, u64)>,
    out: &Path,
    quiet: bool,
    json: bool,
) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("--out {}", out.display()))?;
    let index = out.join("index.md");
    if index.exists() {
        std::fs::remove_file(&index).with_context(|| format!("removing {}", index.display()))?;
    }
    let terminal = std::io::stderr().is_terminal();
    let mut progress = |line: &str| {
        if quiet {
            return;
        }
        if terminal {
            eprint!("\r\x1b[2K{line}");
        } else {
            eprintln!("{line}");
        }
    };
    let ulog = log
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ulg"));
    let result = if ulog {
        flight_log(robot, scenario, log, settings)
    } else {
        robot
            .identify(scenario, log, settings, noise, &mut progress)
            .map_err(anyhow::Error::from)
    };
    if terminal && !quiet {
        eprintln!();
    }
    let (report, calibrated) = result?;
    let command: Vec<String> = std::env::args().collect();
    let command = command.join(" ");
    std::fs::write(
        out.join("calibrated.toml"),
        format!(
            "# {} scenario with the keys `twinlab identify` could identify set to their fitted values\n# ({command})\n{}",
            robot.name(),
            toml::to_string(&calibrated)?
        ),
    )
    .with_context(|| format!("writing {}", out.join("calibrated.toml").display()))?;
    let json_text = serde_json::to_string_pretty(&serde_json::json!({
        "report": report,
        "provenance": {
            "command": command,
            "log": log.display().to_string(),
            "log_bytes": std::fs::metadata(log).map(|m| m.len()).unwrap_or(0),
            "twinlab": env!("CARGO_PKG_VERSION"),
            "noise_added": noise.map(|(s, seed)| serde_json::json!({"sigma": s, "seed": seed})),
        }
    }))?;
    write_atomically(&out.join("identify.json"), &json_text)?;
    if let Some(trace) = report.traces.first() {
        write_figure(
            out,
            &Figure::Lines {
                name: "identify".into(),
                title: format!(
                    "{}: held-out {}, logged and predicted",
                    robot.name(),
                    trace.signal
                ),
                x_label: "t (s)".into(),
                y_label: trace.signal.clone(),
                x: trace.t.clone(),
                series: vec![
                    ("logged".into(), trace.logged.clone()),
                    ("before the fit".into(), trace.before.clone()),
                    ("after the fit".into(), trace.after.clone()),
                ],
                log_y: false,
                thresholds: Vec::new(),
            },
        )?;
    }
    let md = markdown(&report, log, &command);
    write_atomically(&index, &md)?;
    if json {
        say(&json_text);
    } else {
        say(&md);
        say(&format!("wrote {}", out.display()));
    }
    Ok(())
}
