//! The particle twin (the course notes §5.1): `cargo run --release --example particle -- --help`.
//!
//! A 1 kg mass on a frictionless Rapier prismatic joint, moved from 0 to 1 m by the PD law
//! of eq. 5.5 (or pushed by a constant force, eq. 5.3–5.4, with `--set mode=constant_force`),
//! beside the RK4 model and the closed form. Writes `particle.rrd` and
//! `particle.summary.json`. The same as `twinlab run particle`.

fn main() -> std::process::ExitCode {
    twinlab_cli::example_main("particle")
}
