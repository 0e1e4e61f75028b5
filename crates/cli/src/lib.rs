//! The `twinlab` command-line lab.
//!
//! `twinlab run | validate | sweep | linearize | bench` over every robot of a
//! [`Registry`]: the built-in ones ([`twinlab_robots::registry::builtin`]) and any a
//! downstream crate adds ([`main_with_registry`]). Scenarios are TOML; any key can be set with
//! `--set key=value`; an unknown key or a value out of range is rejected with the valid
//! keys or the expected range.

#![warn(missing_docs)]

mod args;
mod commands;
mod output;
pub mod svg;

pub use args::ScenarioArgs;
use clap::{CommandFactory, FromArgMatches};
pub use commands::{Cli, Command};
use std::process::ExitCode;
pub use twinlab_lab::Registry;

/// The command line's grammar with the registry's robots in its help.
fn grammar(registry: &Registry) -> clap::Command {
    let list: Vec<String> = registry
        .robots()
        .iter()
        .map(|r| format!("  {:<10} {}", r.name(), r.describe()))
        .collect();
    let cmd = Cli::command();
    let examples = cmd
        .get_after_help()
        .map(|s| s.to_string())
        .unwrap_or_default();
    cmd.after_help(format!("Robots:\n{}\n\n{examples}", list.join("\n")))
}

/// Runs the command line `args` (including the program name) over the built-in robots.
/// See [`main_with_registry`].
pub fn main_with(args: impl IntoIterator<Item = String>) -> ExitCode {
    main_with_registry(args, &twinlab_robots::registry::builtin())
}

/// Runs the command line `args` (including the program name) over the robots of
/// `registry`; errors are printed. A usage error (an unknown flag, subcommand or robot)
/// exits with 2, a fit that did not converge (`identify`) with 3. Ctrl-C (SIGINT) or SIGTERM stops a running simulation at its next control
/// tick: what was computed is written as usual (recording, summary, CSV, report), the
/// command says it was interrupted and exits with code 130. A signal outside a simulation
/// (while a file is still being opened) or a second signal ends the process at once (130).
pub fn main_with_registry(args: impl IntoIterator<Item = String>, registry: &Registry) -> ExitCode {
    // A second handler cannot be installed (e.g. in tests calling this twice): ignore.
    let _ = ctrlc::set_handler(twinlab_lab::twin::on_signal);
    let mut grammar = grammar(registry);
    let cli = match grammar
        .try_get_matches_from_mut(args)
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    if let Some(name) = cli.command.robot() {
        if let Err(unknown) = registry.robot(name) {
            let e = grammar.error(clap::error::ErrorKind::InvalidValue, unknown);
            let _ = e.print();
            return ExitCode::from(2);
        }
    }
    let result = cli.command.run(registry);
    if twinlab_lab::twin::interrupt_requested() {
        if let Err(e) = &result {
            eprintln!("error: {e:#}");
        }
        eprintln!(
            "interrupted: the runs stopped early; everything computed up to then was written (see above)"
        );
        return ExitCode::from(130);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<commands::NotConverged>().is_some() => {
            eprintln!("error: {e:#}");
            ExitCode::from(commands::NotConverged::EXIT)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Runs `std::env::args()`.
pub fn main() -> ExitCode {
    main_with(std::env::args())
}

/// The `run` subcommand for one robot with the process's arguments after the program
/// name, as the examples use it: `cargo run --release --example <robot> -- --set key=value`.
pub fn example_main(robot: &str) -> ExitCode {
    let mut args: Vec<String> = vec!["twinlab".into(), "run".into(), robot.into()];
    args.extend(std::env::args().skip(1));
    main_with(args)
}

/// The lab for one robot of `registry`, as a downstream example uses it: the process's
/// arguments are a lab command without the robot's name (`-- validate --out report/`,
/// `-- linearize --json`, `-- bench`, `-- sweep --over …`), or `run`'s flags alone (no
/// arguments: `run`).
pub fn robot_main(registry: &Registry, robot: &str) -> ExitCode {
    main_with_registry(robot_args(robot, std::env::args().skip(1)), registry)
}

/// The full command line [`robot_main`] runs for `args` (after the program name).
pub fn robot_args(robot: &str, args: impl IntoIterator<Item = String>) -> Vec<String> {
    const TAKES_A_ROBOT: [&str; 5] = ["run", "validate", "sweep", "linearize", "bench"];
    let mut args: Vec<String> = args.into_iter().collect();
    // `export` takes its format first: `-- export mjcf` becomes `export mjcf <robot>`.
    if args.first().map(String::as_str) == Some("export") && args.len() >= 2 {
        let mut out: Vec<String> = vec!["twinlab".into(), args.remove(0), args.remove(0)];
        out.push(robot.into());
        out.extend(args);
        return out;
    }
    let mut out: Vec<String> = vec!["twinlab".into()];
    match args.first().map(String::as_str) {
        Some(sub) if TAKES_A_ROBOT.contains(&sub) => {
            out.push(args.remove(0));
            out.push(robot.into());
        }
        Some("help" | "--help" | "-h" | "--version" | "-V") => {}
        _ => {
            out.push("run".into());
            out.push(robot.into());
        }
    }
    out.extend(args);
    out
}
