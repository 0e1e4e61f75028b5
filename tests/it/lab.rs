//! The `twinlab` command-line lab: outputs, determinism, parallel sweeps, errors.

use crate::common::{self, twinlab};

use std::path::Path;
use twinlab_cli::main_with;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn validate_writes_a_report_and_is_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    twinlab(["validate", "particle", "--out", a.to_str().unwrap()]).ok();
    twinlab(["validate", "particle", "--out", b.to_str().unwrap()]).ok();
    for f in ["particle_error.svg", "particle_sweep.csv"] {
        assert!(a.join(f).exists(), "{f} written");
        assert_eq!(
            read(&a.join(f)),
            read(&b.join(f)),
            "{f} identical on a second run"
        );
    }
    let index = read(&a.join("index.md"));
    assert!(
        index.contains("## Particle") && index.contains("![particle_error.svg]"),
        "{index}"
    );
    // The only difference between the two reports is the output path quoted in the header.
    assert_eq!(
        index.replace(a.to_str().unwrap(), "X"),
        read(&b.join("index.md")).replace(b.to_str().unwrap(), "X")
    );
}

#[test]
fn a_sweep_gives_identical_results_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    let args = |out: &Path, threads: &str| {
        vec![
            "sweep".to_string(),
            "cartpole".into(),
            "--over".into(),
            "initial.theta=0.1..0.7".into(),
            "--over".into(),
            "initial.theta_dot=-1..1".into(),
            "--steps".into(),
            "4".into(),
            "--duration".into(),
            "4".into(),
            "--threads".into(),
            threads.into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let mut a = vec!["twinlab".to_string()];
    a.extend(args(&one, "1"));
    assert_eq!(main_with(a), std::process::ExitCode::SUCCESS);
    let mut b = vec!["twinlab".to_string()];
    b.extend(args(&two, "2"));
    assert_eq!(main_with(b), std::process::ExitCode::SUCCESS);
    let csv = read(&one.join("cartpole_sweep.csv"));
    assert_eq!(csv, read(&two.join("cartpole_sweep.csv")));
    assert_eq!(csv.lines().count(), 1 + 16, "header + 4×4 points");
    assert!(one.join("cartpole_physics_recovered.svg").exists());
    // Point 0 (θ0 = 0.1, θ̇0 = −1) recovers, on the physics.
    let first = csv.lines().nth(1).unwrap();
    assert!(first.starts_with("0,0.1,-1,1,"), "{first}");
}

#[test]
fn run_writes_recording_summary_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("p.rrd");
    let csv = dir.path().join("p.csv");
    twinlab([
        "run",
        "particle",
        "--duration",
        "1",
        "--out",
        rrd.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ])
    .ok();
    let contents = twinlab::record::read_back(&rrd).unwrap();
    assert_eq!(
        contents.rows.get("/plots/position/physics").copied(),
        Some(101 + 1)
    );
    assert_eq!(
        contents.rows.get("/summary").copied(),
        Some(1),
        "the lab stores the summary document once"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.path().join("p.summary.json"))).unwrap();
    assert_eq!(summary["robot"], "particle");
    let table = read(&csv);
    assert!(table.starts_with("t,physics.position,physics.velocity,physics.force,"));
    assert_eq!(
        table.lines().count(),
        1 + 1001,
        "1 kHz control over 1 s, t = 0 included"
    );
}

#[test]
fn bad_arguments_fail_with_a_non_zero_exit() {
    twinlab(["run", "nosuchbot"]).fails();
    twinlab(["run", "cartpole", "--set", "lqr.nope=1"]).fails();
    twinlab(["run", "cartpole", "--set", "dt=-1"]).fails();
    twinlab(["sweep", "cartpole", "--over", "initial.theta=0..x"]).fails();
    twinlab(["sweep", "cartpole", "--over", "nokey=0..1"]).fails();
    twinlab(["linearize", "cartpole", "--source", "oracle"]).fails();
    twinlab(["bench"]).fails();
    twinlab(["run", "cartpole", "--scenario", "/does/not/exist.toml"]).fails();
}

#[test]
fn linearize_sources_agree_for_the_cartpole() {
    twinlab(["linearize", "cartpole", "--json"]).ok();
    use twinlab::lab::LinearizationSource;
    let registry = twinlab::robots::registry::builtin();
    let r = registry.get("cartpole").unwrap();
    let sc = r.default_scenario();
    let analytic = r.linearize(&sc, LinearizationSource::Analytic).unwrap();
    let seed = r.linearize(&sc, LinearizationSource::Seed).unwrap();
    let physics = r.linearize(&sc, LinearizationSource::Physics).unwrap();
    let diff = |a: &Vec<Vec<f64>>, b: &Vec<Vec<f64>>| {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    // The corrected seed equation and the project's model are the same function: their
    // Jacobians differ by central-difference round-off only (h = 1e-6: ~1e-9).
    assert!(diff(&seed.a, &analytic.a) < 1e-6);
    // The engine's one-step finite differences carry an O(dt) bias, at most
    // dt·(|A|·|A|)_ij per entry plus 2e-4 of the largest entry for f32 rounding and
    // curvature (derived in cartpole_dynamics, where the same bound is checked on the plant).
    let dt = sc["dt"].as_float().unwrap();
    let matrix = |m: &Vec<Vec<f64>>| {
        nalgebra::DMatrix::from_row_iterator(m.len(), m[0].len(), m.iter().flatten().copied())
    };
    let (a, a_physics) = (matrix(&analytic.a), matrix(&physics.a));
    let bound = a.abs() * a.abs() * dt;
    let gap = (&a_physics - &a).abs();
    let worst = gap.zip_map(&bound, |g, b| g / (b + 2e-4 * a.amax())).max();
    println!(
        "physics vs analytic A: worst entry at {:.0}% of its bound",
        100.0 * worst
    );
    assert!(worst <= 1.0, "A: physics {a_physics} vs analytic {a}");
    // The gains designed on the two agree to the same relative order: a relative error δ
    // in A moves K by about δ (measured 0.11% of max |K| for 0.10% of max |A|); twice the
    // relative gap in A is the bound.
    let (k, k_physics) = (
        matrix(analytic.k.as_ref().unwrap()),
        matrix(physics.k.as_ref().unwrap()),
    );
    let relative_a = gap.max() / a.amax();
    let relative_k = (&k_physics - &k).amax() / k.amax();
    println!("relative gaps: A {relative_a:.2e}, K {relative_k:.2e}");
    assert!(
        relative_k < 2.0 * relative_a,
        "K: physics {k_physics} vs analytic {k}"
    );
}

#[test]
fn sweep_errors_are_finite_where_the_initial_angle_is_zero() {
    // A sweep through θ0 = 0 over initial rates: the relative error divides by
    // max(|θ0|, 0.01 rad), so these points give the largest angle difference over 0.01 rad
    // instead of over zero.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("roa");
    twinlab([
        "sweep",
        "cartpole",
        "--over",
        "initial.theta=0..0.3",
        "--over",
        "initial.theta_dot=-2..2",
        "--steps",
        "3",
        "--out",
        out.to_str().unwrap(),
    ])
    .ok();
    let text = read(&out.join("cartpole_sweep.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let mut at_zero = 0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        if v[col("initial.theta")] == 0.0 {
            at_zero += 1;
            for m in ["linear_error", "model_error"] {
                let e = v[col(m)];
                println!("θ0 = 0, θ̇0 = {}: {m} = {e:.3}", v[col("initial.theta_dot")]);
                assert!(e.is_finite() && e < 10.0, "{m} = {e}");
            }
        }
    }
    assert_eq!(at_zero, 3);
}

#[test]
fn validate_seed_redraws_the_seeded_runs_and_repeats_itself() {
    // The quadrotor's report draws random initial states and sensor noise: `--seed` must
    // change them, and the same seed must give the same numbers again.
    let dir = tempfile::tempdir().unwrap();
    let report = |name: &str, seed: Option<&str>| {
        let out = dir.path().join(name);
        let mut args = vec![
            "validate",
            "quadrotor",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(s) = seed {
            args.extend(["--seed", s]);
        }
        twinlab(&args).ok();
        std::fs::read_to_string(out.join("quadrotor_recovery.csv")).unwrap()
    };
    let (fixed, five, again) = (
        report("fixed", None),
        report("five", Some("5")),
        report("again", Some("5")),
    );
    assert_ne!(fixed, five);
    assert_eq!(five, again);
}

/// `linearize --json` says what its gain and poles are, and says it as the run does: the
/// gain's kind is the run summary's `lqr.kind` (a discrete LQR at the control period), and
/// the poles it prints are ln(z)/T of the closed-loop eigenvalues z the summary lists,
/// computed here from those.
#[test]
fn linearize_labels_its_gain_and_poles_as_the_run_summary_does() {
    let json = |args: &[&str]| -> serde_json::Value {
        serde_json::from_slice(&common::twinlab(args).ok().stdout).unwrap()
    };
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("c.rrd");
    let lin = json(&["linearize", "cartpole", "--json"]);
    let run = json(&[
        "run",
        "cartpole",
        "--duration",
        "0.1",
        "--json",
        "--out",
        rrd.to_str().unwrap(),
    ]);
    let l = &lin["linearizations"][0];
    assert_eq!(l["source"], "analytic");
    assert_eq!(l["k_kind"], run["lqr"]["kind"], "{l}");
    let dt = l["k_kind"]["discrete"]["dt"]
        .as_f64()
        .expect("a discrete design");
    assert!(
        l["k_is"].as_str().unwrap().contains(&format!("T = {dt} s")),
        "{l}"
    );
    assert!(
        l["closed_loop_poles_are"]
            .as_str()
            .unwrap()
            .starts_with("ln(z)/T"),
        "{l}"
    );
    let z = run["lqr"]["closed_loop_eigenvalues"].as_array().unwrap();
    let poles = l["closed_loop_poles"].as_array().unwrap();
    assert_eq!(z.len(), poles.len());
    for (z, p) in z.iter().zip(poles) {
        let (re, im) = (z[0].as_f64().unwrap(), z[1].as_f64().unwrap());
        // ln z = ln|z| + i arg z; the same design in both commands, so to round-off.
        let expected = [(re.hypot(im)).ln() / dt, im.atan2(re) / dt];
        for (e, got) in expected
            .iter()
            .zip([p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        {
            assert!(
                (e - got).abs() < 1e-9 * (1.0 + e.abs()),
                "{expected:?} vs {p}"
            );
        }
    }
}
