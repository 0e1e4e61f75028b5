//! The quadrotor twin (the RPG document): `cargo run --release --example quadrotor -- --help`.
//!
//! Takes off, hovers, flies a fast figure-eight (over 5 m/s, where rotor drag matters) and
//! lands, the Rapier quadrotor and the analytic model each flown by the RPG cascade. Writes
//! `quadrotor.rrd` and `quadrotor.summary.json`. The same as `twinlab run quadrotor`; try
//! `--set drag_compensation=false`.

fn main() -> std::process::ExitCode {
    twinlab_cli::example_main("quadrotor")
}
