//! The `twinlab` command-line lab: `cargo run --release --bin twinlab -- --help`.

fn main() -> std::process::ExitCode {
    twinlab_cli::main()
}
