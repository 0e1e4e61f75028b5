//! The ballbot twin (the thesis): `cargo run --release --example ballbot -- --help`.
//!
//! Starts leaning 0.1 rad in both planes, balances, drives 1 m out and back and a circle,
//! rejects a push; the Rapier ballbot (three omniwheels with jointed rollers on a free ball)
//! and the thesis's planar model each under its own LQ + speed-PID controller. Writes
//! `ballbot.rrd` and `ballbot.summary.json`. The same as `twinlab run ballbot`; try
//! `--set design=thesis` or `--set initial.lean_x=0.3`.

fn main() -> std::process::ExitCode {
    twinlab_cli::example_main("ballbot")
}
