//! The cart-pole twin (the course notes §5.2): `cargo run --release --example cartpole -- --help`.
//!
//! Loads `assets/cartpole.urdf` into Rapier, balances it from a tilted start with an LQR
//! designed on the analytic model, runs the nonlinear and the linear model beside it under
//! the same controller, writes `cartpole.rrd` (open with `rerun cartpole.rrd`) and
//! `cartpole.summary.json`, and prints the summary. The same as `twinlab run cartpole`; try
//! `--set initial.theta=0.4`, `--set controller=pid` or `--csv run.csv`.

fn main() -> std::process::ExitCode {
    twinlab_cli::example_main("cartpole")
}
