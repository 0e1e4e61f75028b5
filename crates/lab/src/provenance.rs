//! Where an output came from: the twinlab version, the git commit it was built from and
//! the command line, written into every summary and report.

/// The twinlab version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit the library was built from (`unknown` outside a checkout).
pub const GIT_COMMIT: &str = env!("TWINLAB_GIT_COMMIT");

/// The provenance of this process's outputs as JSON: version, commit, command line (the
/// program by its file name, not by where it was installed; the arguments as given).
pub fn json() -> serde_json::Value {
    serde_json::json!({
        "twinlab_version": VERSION,
        "git_commit": GIT_COMMIT,
        "command_line": command_line(),
    })
}

/// The process's command line with the program named by its file name.
pub fn command_line() -> Vec<String> {
    let mut args: Vec<String> = std::env::args().collect();
    if let Some(program) = args.first_mut() {
        if let Some(name) = std::path::Path::new(program.as_str()).file_name() {
            *program = name.to_string_lossy().into_owned();
        }
    }
    args
}

/// The same as one Markdown line, for report headers.
pub fn markdown() -> String {
    format!("twinlab {VERSION}, commit `{GIT_COMMIT}`")
}
