//! The `twinlab` command-line lab: `cargo run --release --bin twinlab -- --help`.

/// mimalloc instead of the system allocator: the engine allocates small matrices every step.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    twinlab_cli::main()
}
