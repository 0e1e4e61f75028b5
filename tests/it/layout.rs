//! The code's shape, as the architecture says: the command line names no robot (every
//! robot reaches it through the registry and its groups), and no source line carries prose
//! over 200 characters (report text lives in templates, `include_str!`).

use std::path::{Path, PathBuf};

/// The `.rs` files under `dir`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Whether `text` holds `word` as a whole word (case-insensitive; `_` and letters join words).
fn has_word(text: &str, word: &str) -> bool {
    let (text, word) = (text.to_lowercase(), word.to_lowercase());
    let joins = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
    text.match_indices(&word).any(|(i, _)| {
        !joins(text[..i].chars().next_back()) && !joins(text[i + word.len()..].chars().next())
    })
}

#[test]
fn the_command_line_names_no_robot() {
    let names = twinlab::robots::registry::builtin().names();
    assert!(names.len() >= 5, "{names:?}");
    let mut found = Vec::new();
    for file in rust_files(&repository().join("crates/cli/src")) {
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            for name in &names {
                if has_word(line, name) {
                    found.push(format!(
                        "{}:{}: `{name}`: {}",
                        file.display(),
                        n + 1,
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "the command line names robots:\n{}",
        found.join("\n")
    );
    // The check itself: it would see a robot's name where one stands.
    assert!(has_word("if robot.name() == \"ballbot\" {", "ballbot"));
    assert!(!has_word("ballbots_and_more", "ballbot"));
}

#[test]
fn no_source_line_is_longer_than_200_characters() {
    let root = repository();
    let mut long = Vec::new();
    for dir in ["crates", "examples", "src", "tests"] {
        for file in rust_files(&root.join(dir)) {
            let text = std::fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                let chars = line.chars().count();
                if chars > 200 {
                    long.push(format!("{}:{}: {chars} characters", file.display(), n + 1));
                }
            }
        }
    }
    assert!(
        long.is_empty(),
        "lines over 200 characters (prose belongs in templates):\n{}",
        long.join("\n")
    );
}
