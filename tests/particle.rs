//! The particle (the course notes §5.1): Rapier's prismatic joint against the closed forms.

use twinlab::robots::particle::{ParticleExperiment, ParticleMode, ParticleScenario};

#[test]
fn constant_force_matches_the_closed_form_5_3_5_4() {
    let sc = ParticleScenario {
        mode: ParticleMode::ConstantForce,
        force: 1.0,
        v0: -0.5,
        duration: 5.0,
        ..Default::default()
    };
    let exp = ParticleExperiment::new(sc.clone()).unwrap();
    let run = exp.run(None).unwrap();
    // Semi-implicit Euler integrates constant acceleration a with a position error of
    // exactly ½·a·h·t (h = dt/substeps) and an exact velocity; f32 storage adds at most
    // one half-ulp of |p| per substep. At t = 5 s: ½·1·2.5e-4·5 = 6.25e-4 m.
    let h = sc.dt / sc.substeps as f64;
    let pmax = run
        .physics
        .component(0)
        .iter()
        .fold(0.0f64, |m, p| m.max(p.abs()));
    let substeps = sc.duration / h;
    let half_ulp = pmax * f64::from(f32::EPSILON) / 2.0;
    let tol = 0.5 * sc.force * h * sc.duration + substeps * half_ulp;
    println!(
        "constant force: max |p_physics − p_closed| = {:.3e} m (bound {tol:.3e})",
        run.max_position_error
    );
    assert!(
        run.max_position_error <= tol,
        "{} > {tol}",
        run.max_position_error
    );
    // The velocity is exact but for f32 rounding, which accumulates when a small constant
    // increment a·h is added to v every substep: at most a half-ulp of |v| per substep.
    let v_end = run.physics.x.last().unwrap()[1];
    let v_exact = exp.closed_form(sc.duration)[1];
    let v_tol = substeps * v_exact.abs() * f64::from(f32::EPSILON) / 2.0;
    println!(
        "constant force: |v_physics − v_closed| at 5 s = {:.3e} m/s (bound {v_tol:.3e})",
        (v_end - v_exact).abs()
    );
    assert!((v_end - v_exact).abs() <= v_tol, "{v_end} vs {v_exact}");
}

#[test]
fn pd_move_from_0_to_1_matches_the_closed_form_5_5() {
    let sc = ParticleScenario::default();
    assert_eq!(sc.mode, ParticleMode::Pd);
    let exp = ParticleExperiment::new(sc.clone()).unwrap();
    let run = exp.run(None).unwrap();
    // Physics vs the RK4 model under the same 1 kHz discrete PD: only the engine's
    // integration differs, O(h) with h = 0.25 ms on a 1 m move.
    println!(
        "PD move: max |p_physics − p_model| = {:.3e} m, max |p_physics − p_closed_form| = {:.3e} m",
        run.max_model_error, run.max_position_error
    );
    assert!(run.max_model_error < 1e-3, "{}", run.max_model_error);
    // Against the continuous closed form the zero-order hold of a 1 ms controller adds a
    // delay of ~dt/2: |Δp| ≲ max|v|·dt/2 + the above; max|v| < 1 m/s here, so 2e-3 m.
    assert!(run.max_position_error < 2e-3, "{}", run.max_position_error);
    let end = run.physics.x.last().unwrap();
    assert!(
        (end[0] - 1.0).abs() < 1e-3,
        "the move ends at the target: {}",
        end[0]
    );
}
