//! The particle (the course notes §5.1): Rapier's prismatic joint against the closed forms.

use twinlab::lab::Robot as _;
use twinlab::lab::Runs as _;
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
    let exp = ParticleExperiment::build(sc.clone()).unwrap();
    let run = exp.run(None).unwrap();
    // Rapier integrates the joint with semi-implicit Euler in f32: v += a·h, then p += v·h,
    // h = dt/substeps. Replayed here in f32 (the force over the model's mass, which the
    // model read from the URDF) and in f64 at every recorded sample.
    let h = sc.dt / sc.substeps as f64;
    let a = sc.force / exp.model.mass;
    let per_sample = (run.physics().t[1] / h).round() as usize;
    let (mut p32, mut v32) = (sc.p0 as f32, sc.v0 as f32);
    let (mut p64, mut v64) = (sc.p0, sc.v0);
    let (mut engine_vs_f32, mut rounding, mut discretisation_gap) = (0.0f64, 0.0f64, 0.0f64);
    let mut worst_closed_form: f64 = 0.0;
    let mut allowed: f64 = 0.0;
    for (x, &t) in run.physics().x.iter().zip(&run.physics().t).skip(1) {
        for _ in 0..per_sample {
            v32 += a as f32 * h as f32;
            p32 += v32 * h as f32;
            v64 += a * h;
            p64 += v64 * h;
        }
        let exact = exp.closed_form(t);
        // In exact arithmetic the scheme's velocity is exact and its position leads the
        // closed form by exactly ½·a·h·t.
        discretisation_gap = discretisation_gap
            .max((p64 - exact[0] - 0.5 * a * h * t).abs())
            .max((v64 - exact[1]).abs());
        engine_vs_f32 = engine_vs_f32.max((x[0] - p32 as f64).abs().max((x[1] - v32 as f64).abs()));
        rounding = rounding.max((p32 as f64 - p64).abs());
        let error = (x[0] - exact[0]).abs();
        worst_closed_form = worst_closed_form.max(error);
        allowed = allowed.max(error / (0.5 * a.abs() * h * t + (p32 as f64 - p64).abs() + 1e-12));
    }
    println!(
        "constant force: max |p_physics − p_closed| = {worst_closed_form:.3e} m; engine vs f32 \
         replica {engine_vs_f32:.1e}; f32 rounding up to {rounding:.2e} m; f64 scheme vs \
         closed form + ½ah·t {discretisation_gap:.1e}"
    );
    // The f64 scheme is the closed form plus ½·a·h·t to round-off (1e-9 over 20 000 steps).
    assert!(discretisation_gap < 1e-9, "{discretisation_gap}");
    // The engine is that scheme in f32, operation for operation (measured: identical bits);
    // four ulps of the largest |p| leave room for a reordered sum, nothing more. A force,
    // mass or step wrong by 1e-6 relative breaks it.
    let ulp = f64::from(f32::EPSILON)
        * run
            .physics()
            .x
            .iter()
            .map(|x| x[0].abs())
            .fold(1.0, f64::max);
    assert!(
        engine_vs_f32 <= 4.0 * ulp,
        "engine vs f32 replica: {engine_vs_f32:e}"
    );
    // So its error against the closed form is, sample by sample, the scheme's ½·a·h·t plus
    // the f32 rounding the replica carries (6.25e-4 m and up to 9e-4 m at 5 s).
    assert!(
        allowed <= 1.0 + 1e-6,
        "closed-form error exceeds ½ah·t + rounding by {allowed}"
    );
}

#[test]
fn pd_move_from_0_to_1_matches_the_closed_form_5_5() {
    let sc = ParticleScenario::default();
    assert_eq!(sc.mode, ParticleMode::Pd);
    let exp = ParticleExperiment::build(sc.clone()).unwrap();
    let run = exp.run(None).unwrap();
    let (max_position_error, max_model_error) = twinlab::robots::particle::position_errors(&run);
    // Physics vs the RK4 model under the same 1 kHz discrete PD: only the engine's
    // integration differs, O(h) with h = 0.25 ms on a 1 m move.
    println!(
        "PD move: max |p_physics − p_model| = {:.3e} m, max |p_physics − p_closed_form| = {:.3e} m",
        max_model_error, max_position_error
    );
    assert!(max_model_error < 1e-3, "{}", max_model_error);
    // Against the continuous closed form the zero-order hold of a 1 ms controller adds a
    // delay of ~dt/2: |Δp| ≲ max|v|·dt/2 + the above; max|v| < 1 m/s here, so 2e-3 m.
    assert!(max_position_error < 2e-3, "{}", max_position_error);
    let end = run.physics().x.last().unwrap();
    assert!(
        (end[0] - 1.0).abs() < 1e-3,
        "the move ends at the target: {}",
        end[0]
    );
}

#[test]
fn a_scaled_physics_mass_follows_the_closed_form_of_that_mass() {
    // `physics.mass_scale` changes the engine's body, not the model or the gains: the physics
    // must follow the PD closed form of the true mass. The nominal mass's own gap (0.078% of
    // the move: the 1 kHz hold and the engine's step) shrinks with the mass's inertia, so
    // the bound is 0.3% at every mass — and the nominal model must be far off at 10×.
    use twinlab::robots::particle::robustness::mass_study;
    let points = mass_study(&twinlab::robots::particle::ParticleScenario::default()).unwrap();
    for p in &points {
        println!("{p:?}");
        assert!(p.closed_form_error < 3e-3, "{p:?}");
    }
    let heavy = points.iter().find(|p| p.mass_scale == 10.0).unwrap();
    assert!(
        heavy.model_error > 0.3 && heavy.overshoot > 0.3,
        "{heavy:?}"
    );
}
