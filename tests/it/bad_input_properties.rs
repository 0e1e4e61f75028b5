//! Property-based tests of the loaders (stable toolchain, `proptest`): whatever a URDF or a
//! scenario is mutated into, loading it either succeeds or fails with an error that names
//! the file or the key — it never panics, and what loads also runs without a panic.
//!
//! The mutations: one number of the cart-pole URDF replaced by any value (finite, huge,
//! negative, NaN, infinite, not a number at all); the file truncated anywhere; any one line
//! deleted; any scenario key set to any value of any TOML type.

use proptest::prelude::*;
use std::path::Path;
use twinlab::lab::scenario::{apply_override, valid_keys};
use twinlab::lab::Robot as _;
use twinlab::robots::cartpole::{CartPoleExperiment, CartPoleScenario};

/// `cases` cases from a fixed seed, so that CI runs the same inputs every time; set
/// `PROPTEST_RNG_SEED` (and `PROPTEST_CASES`) to explore others.
fn config(cases: u32) -> ProptestConfig {
    let from_env = ProptestConfig::default();
    let cases = if std::env::var_os("PROPTEST_CASES").is_some() {
        from_env.cases
    } else {
        cases
    };
    let rng_seed = match from_env.rng_seed {
        proptest::test_runner::RngSeed::Random => proptest::test_runner::RngSeed::Fixed(20261215),
        fixed => fixed,
    };
    ProptestConfig {
        cases,
        rng_seed,
        failure_persistence: None,
        ..from_env
    }
}

fn asset_text() -> String {
    twinlab::sim::assets::builtin_text("cartpole.urdf")
        .unwrap()
        .to_string()
}

/// Byte ranges of every number inside an attribute value of the URDF.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut in_quotes = false;
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'"' {
            in_quotes = !in_quotes;
            i += 1;
            continue;
        }
        let starts_number = c.is_ascii_digit()
            || (c == b'-' && i + 1 < bytes.len() && bytes[i + 1].is_ascii_digit());
        if in_quotes && starts_number && (i == 0 || matches!(bytes[i - 1], b'"' | b' ')) {
            let start = i;
            i += 1;
            while i < bytes.len()
                && (bytes[i].is_ascii_alphanumeric() || matches!(bytes[i], b'.' | b'-' | b'+'))
            {
                i += 1;
            }
            spans.push((start, i));
            continue;
        }
        i += 1;
    }
    spans
}

/// Any replacement text for a number.
fn any_number_text() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        (-10.0..10.0f64).prop_map(|v| v.to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e400".to_string()),
        Just("0".to_string()),
        Just("".to_string()),
        "[a-z]{1,4}",
    ]
}

/// Loads `text` as the cart-pole's URDF; if it loads, runs it for 0.3 s. Errors must name
/// the file.
fn load_and_run(dir: &Path, text: &str) -> Result<(), TestCaseError> {
    let path = dir.join("mutant.urdf");
    std::fs::write(&path, text).unwrap();
    let scenario = CartPoleScenario {
        urdf: path.clone(),
        duration: 0.3,
        ..Default::default()
    };
    let result = CartPoleExperiment::build(scenario);
    match result {
        Ok(exp) => {
            // A run may end in a divergence error (that is loud and fine); it must not panic.
            let _ = twinlab::lab::Runs::run(&exp, None);
        }
        Err(e) => {
            let msg = format!("{e:#}");
            // Loader errors name the file; a robot that loads but cannot be balanced (an
            // LQR design without a stabilising solution) says which design failed.
            prop_assert!(
                msg.contains("mutant.urdf") || msg.contains("design"),
                "the error names the file: {msg}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn any_number_of_the_urdf_replaced_by_anything_never_panics(pick in any::<prop::sample::Index>(), value in any_number_text()) {
        let text = asset_text();
        let spans = number_spans(&text);
        prop_assume!(!spans.is_empty());
        let (a, b) = spans[pick.index(spans.len())];
        let mutant = format!("{}{}{}", &text[..a], value, &text[b..]);
        let dir = tempfile::tempdir().unwrap();
        load_and_run(dir.path(), &mutant)?;
    }

    #[test]
    fn a_truncated_urdf_is_rejected_with_the_file_named(cut in any::<prop::sample::Index>()) {
        let text = asset_text();
        let end = text.rfind("</robot>").unwrap();
        let at = cut.index(end);
        prop_assume!(text.is_char_boundary(at));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("mutant.urdf");
        std::fs::write(&path, &text[..at]).unwrap();
        let result = CartPoleExperiment::build(CartPoleScenario { urdf: path, ..Default::default() });
        match result {
            Ok(_) => prop_assert!(false, "a URDF cut at byte {at} of {end} was accepted"),
            Err(e) => {
                let msg = format!("{e:#}");
                prop_assert!(msg.contains("mutant.urdf"), "{msg}");
            }
        }
    }

    #[test]
    fn a_urdf_with_any_line_deleted_never_panics(pick in any::<prop::sample::Index>()) {
        let text = asset_text();
        let lines: Vec<&str> = text.lines().collect();
        let drop = pick.index(lines.len());
        let mutant: String = lines
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != drop)
            .map(|(_, l)| format!("{l}\n"))
            .collect();
        let dir = tempfile::tempdir().unwrap();
        load_and_run(dir.path(), &mutant)?;
    }

    #[test]
    fn any_scenario_key_set_to_any_value_never_panics(pick in any::<prop::sample::Index>(), value in prop_oneof![
        any::<f64>().prop_map(|v| if v.is_finite() { format!("{v:e}") } else { "nan".into() }),
        (-5.0..5.0f64).prop_map(|v| v.to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
        any::<bool>().prop_map(|v| v.to_string()),
        "\"[a-z]{0,6}\"",
        Just("[1.0, -2.0]".to_string()),
        Just("{ a = 1 }".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
    ]) {
        let base = CartPoleScenario { duration: 0.3, ..Default::default() };
        let keys = valid_keys(&base);
        let key = &keys[pick.index(keys.len())];
        let assignment = format!("{key}={value}");
        match apply_override(&base, &assignment) {
            Err(e) => prop_assert!(e.to_string().contains(key.split('.').next_back().unwrap()) || e.to_string().contains("--set"), "{assignment}: {e}"),
            Ok(sc) => match CartPoleExperiment::build(sc.clone()) {
                // Out-of-range values name the key and range; values in range that make
                // the design impossible (an LQR weight of 1e17) say which design failed; a
                // file that cannot be read is named.
                Err(e) => {
                    let msg = e.to_string();
                    prop_assert!(
                        msg.contains("expected") || msg.contains("design") || msg.contains("cannot read"),
                        "{assignment}: {msg}"
                    );
                }
                Ok(exp) => {
                    // Accepted values are in range: the run cannot take longer than its
                    // (validated) duration at its (validated) step; it may diverge loudly.
                    if sc.duration / sc.dt <= 2.0e5 {
                        let _ = twinlab::lab::Runs::run(&exp, None);
                    }
                }
            },
        }
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// Any number of the ballbot's parameter file replaced by anything: the file is refused
    /// with its name and the key, or every value is in range — and then the generator's URDF
    /// passes the URDF loader's own checks (valid parameters always make a valid robot).
    #[test]
    fn ballbot_parameters_are_refused_or_make_a_valid_urdf(pick in any::<prop::sample::Index>(), value in any_number_text()) {
        use twinlab::robots::ballbot::{generator, params::BallbotParams};
        let text = twinlab::sim::assets::builtin_text("ballbot.toml").unwrap().to_string();
        // Numbers after `=` or inside `[...]` on non-comment lines.
        let mut spans = Vec::new();
        let mut offset = 0;
        for line in text.split_inclusive('\n') {
            let code = line.split('#').next().unwrap();
            if let Some(eq) = code.find('=') {
                let bytes = code.as_bytes();
                let mut i = eq + 1;
                while i < bytes.len() {
                    if bytes[i].is_ascii_digit() || bytes[i] == b'-' {
                        let start = i;
                        while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || matches!(bytes[i], b'.' | b'-' | b'+')) {
                            i += 1;
                        }
                        spans.push((offset + start, offset + i));
                    }
                    i += 1;
                }
            }
            offset += line.len();
        }
        prop_assume!(!spans.is_empty());
        let (a, b) = spans[pick.index(spans.len())];
        let mutant = format!("{}{}{}", &text[..a], value, &text[b..]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("mutant.toml");
        std::fs::write(&path, &mutant).unwrap();
        match BallbotParams::load(&path) {
            Err(e) => prop_assert!(e.contains("mutant.toml"), "{e}"),
            Ok(p) => {
                let urdf = generator::urdf(&p);
                let parsed = twinlab::sim::urdf::UrdfModel::parse(&urdf, "generated.urdf");
                prop_assert!(parsed.is_ok(), "`{}` -> `{}` made a bad URDF: {:?}", &text[a..b], value, parsed.err());
            }
        }
    }
}
