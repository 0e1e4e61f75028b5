//! No import circle inside a crate: every module's `crate::…`, `super::…` and `self::…`
//! paths (in `use` lines and in code) are read, each resolved to the module file it names,
//! and the graph of "file A names something of file B" must have no cycle. A circle is
//! reported with its files, so that CI keeps the layout as the architecture says: a robot
//! folder's files import each other one way, the lab core never imports itself back, and
//! the command line's modules stand in layers.
//!
//! A parent module naming its own child by a bare path (`mod x;`, `x::f()`, `pub use
//! x::Y`) is a declaration, not an import, and a child reaching an item *defined* in its
//! parent (`super::Item`) is an edge to the parent: so a parent that re-exports a child
//! and a child that takes an item defined in the parent make a circle, and are refused.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The module path of a source file relative to its crate's `src` (`["ballbot", "plants"]`
/// for `ballbot/plants.rs`, `["ballbot"]` for `ballbot/mod.rs`, `[]` for `lib.rs`).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without comments and string literals (which may quote paths), and
/// without its `#[cfg(test)]` module, whose `use super::*` is a test's, not the module's.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// Every path the code names that starts with `crate`, `super` or `self`, with the
/// segments of a `use` tree expanded (`use super::{a::X, b}` gives `super::a::X` and
/// `super::b`).
fn named_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let chars: Vec<char> = code.chars().collect();
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut i = 0;
    while i < chars.len() {
        let starts = ["crate::", "super::", "self::"]
            .iter()
            .find(|p| chars[i..].iter().take(p.len()).copied().eq(p.chars()));
        let boundary = i == 0 || !(ident(chars[i - 1]) || chars[i - 1] == ':');
        match starts {
            Some(p) if boundary => {
                let (paths, end) = parse_tree(&chars, i);
                out.extend(paths);
                i = end.max(i + p.len());
            }
            _ => i += 1,
        }
    }
    out
}

/// Parses a path (possibly a `use` tree) starting at `at`: the expanded paths and where it
/// ends.
fn parse_tree(chars: &[char], at: usize) -> (Vec<Vec<String>>, usize) {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut prefix = Vec::new();
    let mut i = at;
    loop {
        let start = i;
        while i < chars.len() && ident(chars[i]) {
            i += 1;
        }
        if i > start {
            prefix.push(chars[start..i].iter().collect::<String>());
        }
        if chars[i..].starts_with(&[':', ':']) {
            i += 2;
            if chars.get(i) == Some(&'{') {
                // A group: split on top-level commas.
                i += 1;
                let mut paths = Vec::new();
                loop {
                    while chars.get(i).is_some_and(|c| c.is_whitespace() || *c == ',') {
                        i += 1;
                    }
                    if chars.get(i) == Some(&'}') || i >= chars.len() {
                        i += 1;
                        break;
                    }
                    let (sub, end) = parse_tree(chars, i);
                    for s in sub {
                        let mut p = prefix.clone();
                        p.extend(s);
                        paths.push(p);
                    }
                    i = end;
                    // Skip `as name` and anything up to the next separator.
                    while chars.get(i).is_some_and(|c| *c != ',' && *c != '}') {
                        i += 1;
                    }
                }
                return (paths, i);
            }
            continue;
        }
        return (vec![prefix], i);
    }
}

/// The module file a path from module `from` names: the longest prefix of its resolved
/// module path that is a file of the crate.
fn resolve(
    from: &[String],
    path: &[String],
    modules: &BTreeSet<Vec<String>>,
) -> Option<Vec<String>> {
    let mut abs: Vec<String> = Vec::new();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => rest = &path[1..],
        Some("self") => {
            abs = from.to_vec();
            rest = &path[1..];
        }
        Some("super") => {
            abs = from.to_vec();
            while rest.first().map(String::as_str) == Some("super") {
                abs.pop();
                rest = &rest[1..];
            }
        }
        _ => return None,
    }
    abs.extend(rest.iter().cloned());
    (0..=abs.len())
        .rev()
        .map(|n| abs[..n].to_vec())
        .find(|m| modules.contains(m))
}

/// The import graph of one crate: module → the modules it names.
fn graph(src: &Path) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(src, f)).collect();
    let mut g = BTreeMap::new();
    for f in &files {
        let from = module_of(src, f);
        let code = code_of(&std::fs::read_to_string(f).unwrap());
        let targets: BTreeSet<Vec<String>> = named_paths(&code)
            .iter()
            .filter_map(|p| resolve(&from, p, &modules))
            .filter(|t| *t != from)
            .collect();
        g.insert(from, targets);
    }
    g
}

/// One cycle of the graph, if it has any (depth-first search).
fn find_cycle(g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Option<Vec<Vec<String>>> {
    fn visit(
        n: &Vec<String>,
        g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        state: &mut BTreeMap<Vec<String>, u8>,
        stack: &mut Vec<Vec<String>>,
    ) -> Option<Vec<Vec<String>>> {
        state.insert(n.clone(), 1);
        stack.push(n.clone());
        for m in g.get(n).into_iter().flatten() {
            match state.get(m).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == m).unwrap();
                    return Some(stack[at..].to_vec());
                }
                0 => {
                    if let Some(c) = visit(m, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

fn show(m: &[String]) -> String {
    if m.is_empty() {
        "(crate root)".into()
    } else {
        m.join("::")
    }
}

#[test]
fn the_parser_sees_a_circle_through_a_use_group_and_an_inline_path() {
    let code = code_of("use super::{a::X, b::{Y, Z as W}};\nfn f() { crate::c::g(); }\n// super::d::h\n\"super::e\"");
    let paths = named_paths(&code);
    let flat: Vec<String> = paths.iter().map(|p| p.join("::")).collect();
    assert_eq!(
        flat,
        ["super::a::X", "super::b::Y", "super::b::Z", "crate::c::g"]
    );
    let modules: BTreeSet<Vec<String>> = [
        vec![],
        vec!["r".into()],
        vec!["r".into(), "a".into()],
        vec!["r".into(), "b".into()],
    ]
    .into_iter()
    .collect();
    let from = vec!["r".to_string(), "b".to_string()];
    assert_eq!(
        resolve(&from, &paths[0], &modules),
        Some(vec!["r".into(), "a".into()])
    );
    let mut g = BTreeMap::new();
    g.insert(
        vec!["a".to_string()],
        [vec!["b".to_string()]].into_iter().collect(),
    );
    g.insert(
        vec!["b".to_string()],
        [vec!["a".to_string()]].into_iter().collect(),
    );
    assert!(find_cycle(&g).is_some(), "a two-file circle is found");
    g.insert(vec!["b".to_string()], BTreeSet::new());
    assert!(find_cycle(&g).is_none());
}

#[test]
fn no_crate_of_the_workspace_has_an_import_circle() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates");
    let mut checked = 0;
    let mut circles = Vec::new();
    for entry in std::fs::read_dir(&crates).unwrap() {
        let src = entry.unwrap().path().join("src");
        if !src.is_dir() {
            continue;
        }
        let mut g = graph(&src);
        checked += g.len();
        // Every circle, one at a time: report it, cut its last edge, look again.
        while let Some(c) = find_cycle(&g) {
            let names: Vec<String> = c.iter().map(|m| show(m)).collect();
            circles.push(format!("{}: {}", src.display(), names.join(" -> ")));
            let (last, first) = (c.last().unwrap().clone(), c[0].clone());
            g.get_mut(&last).unwrap().remove(&first);
        }
    }
    assert!(checked > 100, "read only {checked} modules");
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
}
