//! The vehicle twin (the course notes §5.3): `cargo run --release --example vehicle -- --help`.
//!
//! A Rapier car (driven rear wheels, Ackermann-steered front wheels, Coulomb tyre
//! friction) driving a circle at the commanded speed and steering angle, beside the
//! kinematic bicycle of eq. 5.9 under the same commands. Writes `vehicle.rrd` and
//! `vehicle.summary.json`. The same as `twinlab run vehicle`; try
//! `--set speed=4 --set steer=0.35` to pass the friction limit.

fn main() -> std::process::ExitCode {
    twinlab_cli::example_main("vehicle")
}
