//! `controller = "none"` (the particle: `mode = "none"`) on every robot: zero input, the
//! passive plant, checked against what the passive physics must do.

use crate::common::{csv_column, twinlab};
use std::path::{Path, PathBuf};

/// Runs `twinlab run <robot>` with `sets` for 1 s: its CSV.
fn run(robot: &str, sets: &[&str], dir: &Path) -> PathBuf {
    let csv = dir.join(format!("{robot}.csv"));
    let sets = sets.iter().flat_map(|s| ["--set", s]);
    twinlab(["run", robot, "--duration", "1"])
        .args(sets)
        .arg("--csv")
        .arg(&csv)
        .arg("--out")
        .arg(dir.join(format!("{robot}.rrd")))
        .ok();
    csv
}

/// Every input column of the physics is zero throughout.
fn inputs_are_zero(csv: &Path, inputs: &[&str]) {
    for i in inputs {
        let v = csv_column(csv, &format!("physics.{i}"));
        assert!(v.iter().all(|u| *u == 0.0), "physics.{i} is not zero");
    }
}

#[test]
fn without_a_controller_the_vehicle_stands_still() {
    let dir = tempfile::tempdir().unwrap();
    let csv = run("vehicle", &["controller=none"], dir.path());
    inputs_are_zero(&csv, &["speed", "steer"]);
    // With the commands (1 m/s after a 1 s ramp) the car would cover 0.5 m in 1 s.
    let x = csv_column(&csv, "physics.x");
    let moved = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("vehicle, no controller: largest |x| {moved:.2e} m");
    assert!(moved < 1e-3, "{moved}");
}

#[test]
fn without_a_controller_the_particle_coasts_as_the_closed_form_says() {
    let dir = tempfile::tempdir().unwrap();
    let csv = run("particle", &["mode=none", "v0=0.5"], dir.path());
    inputs_are_zero(&csv, &["force"]);
    let (t, p) = (csv_column(&csv, "t"), csv_column(&csv, "physics.position"));
    // p = v0 t exactly for a free mass; the engine's only error is f32 rounding.
    let worst = t
        .iter()
        .zip(&p)
        .map(|(t, p)| (p - 0.5 * t).abs())
        .fold(0.0, f64::max);
    println!("particle, no controller: largest |p − v0 t| {worst:.2e} m");
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn without_a_controller_the_quadrotor_falls_as_its_model_does() {
    let dir = tempfile::tempdir().unwrap();
    let csv = run(
        "quadrotor",
        &["controller=none", "mission=hover"],
        dir.path(),
    );
    inputs_are_zero(&csv, &["thrust_1", "thrust_2", "thrust_3", "thrust_4"]);
    let (pz, mz) = (csv_column(&csv, "physics.pz"), csv_column(&csv, "model.pz"));
    let fall = pz[0] - pz[pz.len() - 1];
    let gap = pz
        .iter()
        .zip(&mz)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("quadrotor, no controller: fell {fall:.3} m in 1 s; |physics − model| ≤ {gap:.2e} m");
    // The thrust decays from hover with the motors' 40 ms time constant, then the body
    // falls freely: close to ½ g t² = 4.9 m, a little less for the decay.
    assert!(fall > 4.0 && fall < 4.91, "{fall}");
    // Two independent computations of the same passive dynamics (Rapier and the RK4
    // rigid-body model, the same powertrain): first-order integration over 1 s, millimetres.
    assert!(gap < 1e-2, "{gap}");
}

#[test]
fn without_a_controller_the_ballbot_falls_over() {
    let dir = tempfile::tempdir().unwrap();
    let csv = run("ballbot", &["controller=none", "path=[]"], dir.path());
    inputs_are_zero(&csv, &["wheel_1_ref", "wheel_2_ref", "wheel_3_ref"]);
    let lean = csv_column(&csv, "physics.lean_x");
    let (start, end) = (lean[0], lean[lean.len() - 1]);
    println!("ballbot, no controller: lean {start:.3} → {end:.3} rad in 1 s");
    // The upright is unstable (A[θ̈, θ] ≈ 30 s⁻²): from 0.1 rad it tips past 0.5 rad within
    // a second; under its controller it comes back towards 0.
    assert!(end.abs() > 0.5, "{end}");
}
