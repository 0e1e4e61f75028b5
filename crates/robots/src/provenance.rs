//! Where an output came from: the twinlab version, the git commit it was built from and
//! the command line, written into every summary and report.

/// The twinlab version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit the library was built from (`unknown` outside a checkout).
pub const GIT_COMMIT: &str = env!("TWINLAB_GIT_COMMIT");

/// The provenance of this process's outputs as JSON: version, commit, command line.
pub fn json() -> serde_json::Value {
    serde_json::json!({
        "twinlab_version": VERSION,
        "git_commit": GIT_COMMIT,
        "command_line": std::env::args().collect::<Vec<_>>(),
    })
}

/// The same as one Markdown line, for report headers.
pub fn markdown() -> String {
    format!("twinlab {VERSION}, commit `{GIT_COMMIT}`")
}
