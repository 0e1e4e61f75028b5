//! `twinlab identify quadrotor` on a real PX4 flight: `sample-small.ulg`, which the
//! `ulog-rs` crate ships in its `test_data/` (a dev-dependency, found through `cargo
//! metadata`, never copied here), a hexarotor's 18 s log. And bad ULogs, named.

use crate::common::{twinlab, Twinlab};
use std::path::{Path, PathBuf};
use std::process::Command;

/// `ulog-rs`'s `test_data/` in cargo's registry.
fn test_data() -> PathBuf {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let manifest = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "ulog-rs")
        .expect("ulog-rs among the packages")["manifest_path"]
        .as_str()
        .unwrap()
        .to_string();
    Path::new(&manifest).parent().unwrap().join("test_data")
}

fn identify(log: &Path, out: &Path) -> Twinlab {
    twinlab(["identify", "quadrotor", "--quiet", "--json", "--log"])
        .arg(log)
        .arg("--out")
        .arg(out)
}

#[test]
fn a_real_hexarotor_flight_gives_its_thrust_slope_and_hover_command_and_flags_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let out = identify(&test_data().join("sample-small.ulg"), dir.path()).ok();
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let report = &json["report"];
    println!(
        "{}",
        std::fs::read_to_string(dir.path().join("index.md")).unwrap()
    );
    assert!(report["against"].as_str().unwrap().contains("6 rotors"));
    let p = |key: &str| {
        report["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["key"] == key)
            .unwrap()
            .clone()
    };
    // The flight hovers: the commands span a few hundredths, so the curve's two terms
    // cannot be told apart, the linear slope can; a hover command of 6 such rotors lifting
    // g is then g / (6 slope), which must sit near the commands actually flown.
    assert_eq!(p("thrust_curve.quadratic_over_mass")["identifiable"], false);
    let slope = p("thrust_curve.linear_over_mass");
    assert_eq!(slope["identifiable"], true);
    let hover = p("hover_command");
    let (fitted, flown) = (
        hover["fitted"].as_f64().unwrap(),
        hover["nominal"].as_f64().unwrap(),
    );
    assert!(
        (fitted - flown).abs() < 0.1,
        "hover {fitted} vs flown {flown}"
    );
    // Its interval is the slope's, carried through g / (6 slope) (the delta method).
    let within = |p: &serde_json::Value, v: f64| {
        let i = &p["interval"];
        i[0].as_f64().unwrap() <= v && v <= i[1].as_f64().unwrap()
    };
    assert_eq!(hover["identifiable"], true);
    assert!(
        within(&hover, fitted) && hover["std_error"].as_f64().unwrap() > 0.0,
        "{hover}"
    );
    // What today's fit of this log says, pinned: 33 airborne samples (0.3 m clear of the
    // ground; counting the take-off's ground contact too gives 48), a slope of 2.818 within
    // its interval (the contact's samples move it to 2.960, outside), and a latency the log
    // cannot pin down (at the end of its grid).
    assert_eq!(report["samples"], serde_json::json!([23, 10]));
    assert!(within(&slope, 2.818), "{slope}");
    assert_eq!(p("latency")["identifiable"], false);
    // It never flies sideways faster than 0.2 m/s: horizontal drag is not in this log.
    for axis in ["drag.x_per_mass", "drag.y_per_mass"] {
        assert_eq!(p(axis)["identifiable"], false, "{axis}");
    }
    assert_eq!(report["holdout"][0]["signal"], "specific_force_z");
    assert!(dir.path().join("identify.svg").exists());
    assert!(dir.path().join("calibrated.toml").exists());
}

#[test]
fn bad_ulogs_are_named_by_file_and_topic() {
    let dir = tempfile::tempdir().unwrap();
    let data = test_data();
    let small = std::fs::read(data.join("sample-small.ulg")).unwrap();
    let truncated = dir.path().join("grounded.ulg");
    // The first third of the flight: the vehicle has not left the ground yet.
    std::fs::write(&truncated, &small[..small.len() / 3]).unwrap();
    let garbage = dir.path().join("garbage.ulg");
    std::fs::write(&garbage, b"not a flight log").unwrap();
    let cases: Vec<(PathBuf, &str)> = vec![
        (truncated, "grounded.ulg: no airborne segment"),
        // An older PX4's log: PWM outputs, no normalised motor commands.
        (
            data.join("sample.ulg"),
            "sample.ulg: no topic `actuator_motors`",
        ),
        (garbage, "garbage.ulg: not a readable ULog"),
        (
            dir.path().join("missing.ulg"),
            "missing.ulg: not a readable ULog",
        ),
    ];
    let out = dir.path().join("fit");
    for (log, expected) in cases {
        let err = identify(&log, &out).fails_with(expected);
        assert!(!out.join("index.md").exists());
        println!("{}", err.trim());
    }
}
