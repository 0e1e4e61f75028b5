//! A robot from outside the crate joins every lab command through the registry: the
//! acrobot of `examples/acrobot.rs`, driven here in-process exactly as its `main` drives it.

// Formatted with the examples (examples/rustfmt.toml), not as a part of this test.
#[rustfmt::skip]
#[path = "../../examples/acrobot.rs"]
mod example;

use crate::common::csv_column;
use std::process::ExitCode;

fn lab(args: &[&str]) -> ExitCode {
    let args = twinlab_cli::robot_args("acrobot", args.iter().map(|s| s.to_string()));
    twinlab_cli::main_with_registry(args, &example::registry())
}

#[test]
fn the_acrobot_validates_through_the_extension_point() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    assert_eq!(
        lab(&["validate", "--out", out.to_str().unwrap()]),
        ExitCode::SUCCESS
    );
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    assert!(index.contains("## Acrobot"), "{index}");
    let table = out.join("acrobot_sweep.csv");
    let (angles, model, linear) = (
        csv_column(&table, "shoulder0_rad"),
        csv_column(&table, "model_error"),
        csv_column(&table, "linear_error"),
    );
    let recovered = csv_column(&table, "physics_recovered");
    println!("shoulder0, model error, linear error, recovered");
    for k in 0..angles.len() {
        println!(
            "{:.3}, {:.3e}, {:.3e}, {}",
            angles[k], model[k], linear[k], recovered[k]
        );
    }
    let at = |a: f64| angles.iter().position(|x| (x - a).abs() < 1e-9).unwrap();
    // Two independent computations of the same dynamics: the nonlinear manipulator equation
    // (RK4 at 1 ms) and Rapier's multibody (4 substeps, first order). Their gap is
    // integration error, about dt·(largest rate) ≈ 1e-3 · 4 rad/s relative to angles of
    // order 1: below 1% at the small angles.
    for a in [0.005, 0.02, 0.05] {
        assert!(
            model[at(a)] < 1e-2,
            "model vs physics at {a} rad: {}",
            model[at(a)]
        );
        assert_eq!(
            recovered[at(a)],
            1.0,
            "the LQR recovers the physics from {a} rad"
        );
    }
    // The linearisation drops terms of third order in the angles, which the elbow's large
    // swing makes large: its relative error grows with the angle and exceeds the
    // nonlinear model's.
    assert!(linear[at(0.05)] > 2.0 * linear[at(0.005)], "{linear:?}");
    assert!(
        linear[at(0.05)] > 5.0 * model[at(0.05)],
        "{linear:?} vs {model:?}"
    );
}

#[test]
fn the_acrobot_linearises_and_its_physics_meets_the_analytic_jacobian() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("acrobot.rrd");
    assert_eq!(lab(&["linearize"]), ExitCode::SUCCESS);
    use twinlab::lab::LinearizationSource;
    let registry = example::registry();
    let robot = registry.get("acrobot").unwrap();
    let sc = robot.default_scenario();
    let analytic = robot.linearize(&sc, LinearizationSource::Analytic).unwrap();
    let physics = robot.linearize(&sc, LinearizationSource::Physics).unwrap();
    let a = nalgebra::DMatrix::from_fn(4, 4, |i, j| analytic.a[i][j]);
    let p = nalgebra::DMatrix::from_fn(4, 4, |i, j| physics.a[i][j]);
    // The physics' A is a one-step finite difference of the engine's map, x⁺ = x + dt (A x +
    // O(dt) A² x): its bias is of order dt·|A²|, the first term the difference quotient keeps.
    let dt = 1e-3;
    let bound = dt * (&a * &a).amax();
    let gap = (&p - &a).amax();
    println!("|A_physics - A_analytic| = {gap:.3e}, first-order bound {bound:.3e}");
    assert!(gap < bound, "{gap} >= {bound}");
    // The gravity block is what the manipulator equation predicts: there the bias is second
    // order and the two agree to a relative 1e-4.
    for (i, j) in [(2, 0), (2, 1), (3, 0), (3, 1)] {
        assert!(
            (p[(i, j)] - a[(i, j)]).abs() < 1e-4 * a[(i, j)].abs(),
            "A[{i},{j}]"
        );
    }
    assert_eq!(
        lab(&[
            "run",
            "--out",
            run.to_str().unwrap(),
            "--set",
            "initial.shoulder=0.1"
        ]),
        ExitCode::SUCCESS
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("acrobot.summary.json")).unwrap(),
    )
    .unwrap();
    // The LQR designed on the analytic model brings the Rapier acrobot back upright.
    let final_deviation = summary["metrics"]["physics_final_deviation"]
        .as_f64()
        .unwrap();
    assert!(final_deviation < 1e-2, "{summary}");
    assert_eq!(
        summary["provenance"]["assets"][0]["name"],
        "builtin:acrobot.urdf"
    );
    // An unknown scenario key is a clear error, not a panic.
    assert_eq!(lab(&["run", "--set", "initial.knee=1"]), ExitCode::FAILURE);
}
