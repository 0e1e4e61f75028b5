//! How a fit ends, as the report, its JSON and the exit status say: a fit cut short by the
//! iteration limit identifies nothing and exits with 3; a noise-free log converges on the
//! truth; a physics the plant does not model is flagged as far from the log's noise.

use crate::common::twinlab;
use std::path::{Path, PathBuf};

/// A cart-pole run with `sets` (its pole 25% heavier), logged to `dir/name.csv`.
fn cartpole_log(dir: &Path, name: &str, sets: &[&str]) -> PathBuf {
    let csv = dir.join(format!("{name}.csv"));
    twinlab(["run", "cartpole", "--set", "physics.pole_mass_scale=1.25"])
        .args(sets.iter().flat_map(|s| ["--set", s]))
        .arg("--csv")
        .arg(&csv)
        .arg("--out")
        .arg(dir.join(format!("{name}.rrd")))
        .ok();
    csv
}

/// `twinlab identify cartpole` of the pole's mass on `log`, into `out`, with `extra`.
fn identify(log: &Path, out: &Path, extra: &[&str]) -> crate::common::Twinlab {
    twinlab([
        "identify",
        "cartpole",
        "--quiet",
        "--fit",
        "physics.pole_mass_scale",
    ])
    .arg("--log")
    .arg(log)
    .arg("--out")
    .arg(out)
    .args(extra)
}

/// The report's JSON in `out`.
fn report(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("identify.json")).unwrap();
    serde_json::from_str::<serde_json::Value>(&text).unwrap()["report"].clone()
}

/// A fit stopped after 1 iteration, or before the first, is not a result: the report says
/// so at its top and in its JSON, marks no key identifiable, and the command exits with 3;
/// `--accept-unconverged` keeps the same report and exits with 0.
#[test]
fn a_fit_stopped_at_the_iteration_limit_identifies_nothing_and_exits_with_3() {
    let dir = tempfile::tempdir().unwrap();
    let log = cartpole_log(dir.path(), "log", &[]);
    for limit in ["0", "1"] {
        let out = dir.path().join(format!("cut{limit}"));
        let err = identify(&log, &out, &["--max-iterations", limit])
            .exits_with(3, "did not converge: it stopped at the iteration limit");
        assert!(err.contains("--accept-unconverged"), "{err}");
        let md = std::fs::read_to_string(out.join("index.md")).unwrap();
        let top: String = md.lines().take(6).collect::<Vec<_>>().join("\n");
        assert!(top.contains("**The fit did not converge**"), "{md}");
        let r = report(&out);
        assert_eq!(r["termination"]["ended"], "iteration_limit", "{r}");
        assert_eq!(r["iterations"], limit.parse::<u64>().unwrap());
        let key = &r["parameters"][0];
        assert_eq!(key["identifiable"], false, "{key}");
        assert!(
            key["reason"].as_str().unwrap().contains("not an optimum"),
            "{key}"
        );
        if limit == "0" {
            assert_eq!(key["fitted"], 1.0, "no iteration leaves the start: {key}");
        }
    }
    let kept = dir.path().join("kept");
    identify(
        &log,
        &kept,
        &["--max-iterations", "1", "--accept-unconverged"],
    )
    .ok();
    assert_eq!(report(&kept)["termination"]["ended"], "iteration_limit");
    assert_eq!(report(&kept)["parameters"][0]["identifiable"], false);
}

/// The noise-free log of a pole 25% heavier: its noise levels, from second differences,
/// are tiny, and the start states' finite-difference steps used to be a tenth of them,
/// below the f32 engine's rounding, so that their Jacobian columns were noise and the fit
/// crept to the iteration limit (50, at 1.24724). With the steps floored at the rounding
/// (√ε of f32), it converges as a noisy fit does, and its interval, which includes the
/// engine floor, holds the truth.
#[test]
fn a_noise_free_cartpole_log_converges_on_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let log = cartpole_log(dir.path(), "log", &[]);
    let out = dir.path().join("fit");
    let o = identify(&log, &out, &[]).ok();
    let r = report(&out);
    println!("{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(
        r["termination"]["ended"], "converged",
        "{}",
        r["termination"]
    );
    // A noisy log of the same run converges in 5 or 6; 15 leaves room for the tolerances.
    assert!(
        r["iterations"].as_u64().unwrap() <= 15,
        "{}",
        r["iterations"]
    );
    let key = &r["parameters"][0];
    let [lo, hi] = [0, 1].map(|i| key["interval"][i].as_f64().unwrap());
    println!("pole_mass_scale {} in [{lo}, {hi}]", key["fitted"]);
    assert_eq!(key["identifiable"], true, "{key}");
    assert!(lo <= 1.25 && 1.25 <= hi, "{key}");
}

/// A cart slider with viscous friction (0.3 N·s/m) the replay does not have: with 1 mm of
/// added noise the fit converges, but its residual variance is far above the noise's
/// (s² > 4), and the report says so. The same log without the friction is not flagged.
#[test]
fn an_unmodelled_friction_leaves_the_fit_flagged_as_far_from_the_noise() {
    let dir = tempfile::tempdir().unwrap();
    let noise = ["--add-noise", "1e-3"];
    for (damping, flagged) in [("0", false), ("0.3", true)] {
        let set = format!("physics.cart_damping={damping}");
        let log = cartpole_log(dir.path(), damping, &[&set, "excitation.amplitude=3"]);
        let out = dir.path().join(format!("fit{damping}"));
        identify(&log, &out, &noise).ok();
        let r = report(&out);
        let s2 = r["s2"].as_f64().unwrap();
        println!("cart damping {damping}: s² = {s2}");
        assert_eq!(
            r["termination"]["ended"], "converged",
            "{}",
            r["termination"]
        );
        assert_eq!(s2 > 4.0, flagged, "s² = {s2}");
        let md = std::fs::read_to_string(out.join("index.md")).unwrap();
        assert_eq!(
            md.contains("**The fit does not reach the log's noise**"),
            flagged,
            "{md}"
        );
    }
}

/// `--quiet` prints one line: where the report went.
#[test]
fn a_quiet_fit_prints_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = cartpole_log(dir.path(), "log", &[]);
    let out = dir.path().join("fit");
    let o = identify(&log, &out, &[]).ok();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(stdout.contains("index.md"), "{stdout}");
}
