//! Validation 1–2 of the cart-pole: Rapier's multibody dynamics against the analytic
//! equations of the course notes §5.2 (corrected).

use nalgebra::{DMatrix, DVector, Isometry3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use twinlab::lab::Plant;
use twinlab::lab::Robot as _;
use twinlab::models::cartpole::CartPole;
use twinlab::models::integrate::rk4_step;
use twinlab::models::Dynamics;
use twinlab::robots::cartpole::{
    model_link_poses, physics_cartpole, CartPoleExperiment, CartPoleScenario, PhysicsCartPole,
};
use twinlab::sim::WorldOptions;

fn experiment() -> CartPoleExperiment {
    CartPoleExperiment::build(CartPoleScenario::default()).expect("built-in cart-pole loads")
}

fn physics(exp: &CartPoleExperiment, x0: &DVector<f64>, substeps: usize) -> PhysicsCartPole {
    let options = WorldOptions {
        substeps,
        ..exp.world_options()
    };
    physics_cartpole(exp.urdf.clone(), options, x0).unwrap()
}

/// Exact (to RK4 at 1 µs) state after `dt` under constant force.
fn model_after(model: &CartPole, x0: &DVector<f64>, f: f64, dt: f64) -> DVector<f64> {
    let u = DVector::from_element(1, f);
    let n = (dt / 1e-6).round() as usize;
    let mut x = x0.clone();
    for _ in 0..n {
        x = rk4_step(model, &x, &u, dt / n as f64).unwrap();
    }
    x
}

#[test]
fn engine_accelerations_match_the_analytic_equations_from_random_states() {
    let exp = experiment();
    let dt = exp.scenario.dt;
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    for trial in 0..8 {
        let x0 = DVector::from_vec(vec![
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.2..1.2),
            rng.random_range(-1.0..1.0),
            rng.random_range(-2.0..2.0),
        ]);
        let f = rng.random_range(-10.0..10.0);
        let mut p = physics(&exp, &x0, exp.scenario.substeps);
        // The engine stores the state in f32: compare from the state it actually holds.
        let x_start = p.state();
        p.set_input(&DVector::from_element(1, f));
        p.step();
        let x_end = p.state();
        let exact_end = model_after(&exp.model, &x_start, f, dt);
        let a0 = exp
            .model
            .derivative(&x_start, &DVector::from_element(1, f))
            .unwrap();
        let a1 = exp
            .model
            .derivative(&exact_end, &DVector::from_element(1, f))
            .unwrap();
        for (k, name) in [(2, "cart"), (3, "pole")] {
            // Mean acceleration over the step: engine vs exact.
            let engine = (x_end[k] - x_start[k]) / dt;
            let exact = (exact_end[k] - x_start[k]) / dt;
            // Tolerance: a first-order substepped scheme's mean acceleration lies within
            // the spread of the acceleration over the step, |a(dt) − a(0)|; f32 storage
            // of the velocity adds ~1.2e-7·(1 + |v|) per value, i.e. 2.4e-4·(1 + |v|) in
            // a difference over dt = 1 ms. Doubled for margin.
            let spread = (a1[k] - a0[k]).abs();
            let tol = 2.0 * (spread + 2.4e-4 * (1.0 + x_start[k].abs()));
            let err = (engine - exact).abs();
            println!("trial {trial} {name}: engine {engine:.6} exact {exact:.6} |err| {err:.2e} tol {tol:.2e}");
            assert!(err <= tol, "trial {trial}, {name}: engine {engine} vs exact {exact} (err {err:e} > tol {tol:e})");
            // And the error is small in absolute terms: the engine is not off by a factor.
            assert!(
                err <= 1e-2 * (1.0 + exact.abs()),
                "trial {trial}, {name}: {err}"
            );
        }
    }
}

#[test]
fn engine_link_poses_match_the_urdf_kinematics_of_the_state() {
    let exp = experiment();
    let x0 = DVector::from_vec(vec![0.7, -0.9, 0.0, 0.0]);
    let mut p = physics(&exp, &x0, 4);
    for _ in 0..200 {
        p.step();
    }
    let x = p.state();
    let expected = model_link_poses(&exp.urdf, Isometry3::identity(), &x);
    for (name, pose) in p.link_poses() {
        let want = expected
            .iter()
            .find(|(n, _)| *n == name)
            .expect("link known to both")
            .1;
        let dt = (pose.translation.vector - want.translation.vector).norm();
        let dr = pose.rotation.angle_to(&want.rotation);
        // f32 engine state: positions to ~1e-6 m, angles to ~1e-6 rad.
        assert!(
            dt < 1e-5 && dr < 1e-5,
            "{name}: Δpos {dt:e} m, Δrot {dr:e} rad"
        );
    }
}

/// Largest pole-angle error over `horizon` of a passive (F = 0) release from `theta0`,
/// physics with `substeps` against RK4 at 0.1 ms.
fn release_error(exp: &CartPoleExperiment, theta0: f64, horizon: f64, substeps: usize) -> f64 {
    let x0 = DVector::from_vec(vec![0.0, theta0, 0.0, 0.0]);
    let mut p = physics(exp, &x0, substeps);
    let mut x = x0.clone();
    let u = DVector::zeros(1);
    let steps = (horizon / exp.scenario.dt).round() as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        p.step();
        for _ in 0..10 {
            x = rk4_step(&exp.model, &x, &u, exp.scenario.dt / 10.0).unwrap();
        }
        worst = worst.max((p.state()[1] - x[1]).abs());
    }
    worst
}

#[test]
fn passive_release_agrees_with_rk4_and_converges_with_substeps() {
    let exp = experiment();
    let errs: Vec<f64> = [1, 2, 4, 8]
        .iter()
        .map(|&s| release_error(&exp, 0.3, 1.0, s))
        .collect();
    println!(
        "passive release from 0.3 rad, 1 s, dt = 1 ms: max |Δθ| for 1/2/4/8 substeps = {errs:?}"
    );
    // The engine's multibody integration is first order in h = dt/substeps: halving h
    // halves the error. If the engine and the model disagreed in the dynamics (a wrong
    // mass, inertia or sign), the error would not shrink with h. Ratios 1.5..2.5.
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (1.5..2.5).contains(&ratio),
            "error ratio {ratio} for halved h: {errs:?}"
        );
    }
    // At the default settings (1 substep, chosen for speed from these numbers): the
    // first-order constant measured above, ≈ 3.8 rad·s⁻¹ per ms of substep, gives
    // ≈ 3.8e-3 rad over 1 s, 1.3% of the 0.3 rad start; bound at 5e-3 rad (0.29°).
    let default = release_error(&exp, 0.3, 1.0, exp.scenario.substeps);
    assert!(default < 5e-3, "default-settings error {default}");
}

#[test]
fn energy_drift_without_damping_is_bounded() {
    let exp = experiment();
    let x0 = DVector::from_vec(vec![0.0, 0.3, 0.0, 0.0]);
    let mut p = physics(&exp, &x0, exp.scenario.substeps);
    let e0 = p.world.mechanical_energy();
    // Energy scale: the pole's potential-energy swing from upright to hanging, 2 m g l.
    let scale = 2.0 * exp.params.pole_mass * exp.params.gravity * exp.params.pivot_to_com;
    let mut worst: f64 = 0.0;
    let steps = (10.0 / exp.scenario.dt) as usize;
    for _ in 0..steps {
        p.step();
        worst = worst.max((p.world.mechanical_energy() - e0).abs());
    }
    let drift = p.world.mechanical_energy() - e0;
    println!(
        "energy over 10 s passive: E0 = {e0:.6} J, final drift {drift:.3e} J ({:.3}% of 2mgl), worst |ΔE| {worst:.3e} J ({:.3}%)",
        100.0 * drift / scale,
        100.0 * worst / scale
    );
    // Rapier's multibody step (semi-implicit, with an implicit Coriolis term) is not
    // exactly energy-conserving; the error is first order in the substep: worst |ΔE| ≈
    // 0.13% of 2mgl with 4 substeps, 0.52% with the default 1 (final drift 0.02% / 0.09%).
    // The bound, 1% of 2mgl, is still far from a visibly damped swing; Rapier's default
    // joint damping (0.1) left on would lose over half of it.
    assert!(worst < 0.01 * scale, "worst energy error {worst} J");
}

#[test]
fn physics_linearisation_matches_the_analytic_upright_jacobians() {
    let exp = experiment();
    let (x0, u0) = CartPole::upright();
    let analytic = exp.model.linearize(&x0, &u0).unwrap();
    assert_physics_linearisation_is(&exp, &analytic);
}

/// The physics' upright Jacobians (finite differences of one engine step) against
/// `analytic`, entry by entry within the bias a first-order step gives (below).
fn assert_physics_linearisation_is(
    exp: &CartPoleExperiment,
    analytic: &twinlab::models::Linearization,
) {
    use twinlab::lab::linearize::physics_jacobians;
    let (x0, u0) = CartPole::upright();
    let p = physics_cartpole(exp.physics_urdf.clone(), exp.world_options(), &x0).unwrap();
    let engine = physics_jacobians(&p, &x0, &u0, 1e-2, 1e-1);
    println!(
        "physics A:\n{}analytic A:\n{}physics B:\n{}analytic B:\n{}",
        engine.a, analytic.a, engine.b, analytic.b
    );
    // One-step derivatives are first order in dt: over one step the engine's semi-implicit
    // Euler moves an entry of A by between dt/2 and dt times (A·A)_ij (the exact flow gives
    // dt/2, the symplectic update of the positions dt), and B by the same times (A·B)_ij.
    // Entry by entry the bias is therefore at most dt·(|A|·|A|)_ij, resp. dt·(|A|·|B|)_ij.
    // On top come f32 rounding of the stored states (6e-8 relative, divided by the 1e-2
    // perturbation: ~1e-5 of an entry) and the central difference's O(ε²) curvature
    // (~1e-4 relative); 2e-4 of the largest entry covers both. The bound is the sum.
    let dt = exp.scenario.dt / exp.scenario.substeps as f64;
    let abs_a = analytic.a.abs();
    let bound_a = &abs_a * &abs_a * dt;
    let bound_b = &abs_a * analytic.b.abs() * dt;
    let check = |name: &str, engine: &DMatrix<f64>, model: &DMatrix<f64>, bias: &DMatrix<f64>| {
        let floor = 2e-4 * model.amax();
        let mut worst: f64 = 0.0;
        for i in 0..model.nrows() {
            for j in 0..model.ncols() {
                let gap = (engine[(i, j)] - model[(i, j)]).abs();
                let bound = bias[(i, j)] + floor;
                worst = worst.max(gap / bound);
                assert!(
                    gap <= bound,
                    "{name}[{i},{j}]: physics {} vs analytic {} (gap {gap:.2e} > bound {bound:.2e})",
                    engine[(i, j)],
                    model[(i, j)]
                );
            }
        }
        println!(
            "{name}: worst entry uses {:.0}% of its bound",
            100.0 * worst
        );
    };
    check("A", &engine.a, &analytic.a, &bound_a);
    check("B", &engine.b, &analytic.b, &bound_b);
}

#[test]
fn a_scaled_physics_body_has_the_scaled_parameters_and_their_dynamics() {
    // The physics plant with a heavier cart, a lighter, longer pole (`physics.*` keys):
    // its URDF's parameters are the nominal ones times the scales (m·s_m, ℓ·s_l,
    // I·s_m·s_l², exactly up to rounding), and the engine's Jacobians of that body are
    // the analytic ones of the scaled model, with the same bound as the nominal body's.
    // The controller and the model keep the nominal parameters.
    use twinlab::robots::cartpole::params_from_urdf;
    let mut scenario = CartPoleScenario::default();
    scenario.physics.cart_mass_scale = 1.2;
    scenario.physics.pole_mass_scale = 0.7;
    scenario.physics.pole_length_scale = 1.3;
    let exp = CartPoleExperiment::build(scenario).unwrap();
    let nominal = exp.model.params;
    let scaled = params_from_urdf(&exp.physics_urdf, exp.scenario.gravity).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(
        close(scaled.cart_mass, 1.2 * nominal.cart_mass),
        "{scaled:?}"
    );
    assert!(
        close(scaled.pole_mass, 0.7 * nominal.pole_mass),
        "{scaled:?}"
    );
    assert!(
        close(scaled.pivot_to_com, 1.3 * nominal.pivot_to_com),
        "{scaled:?}"
    );
    assert!(
        close(scaled.pole_inertia, 0.7 * 1.3 * 1.3 * nominal.pole_inertia),
        "{scaled:?}"
    );
    let (x0, u0) = CartPole::upright();
    let model = CartPole::new(scaled).unwrap();
    assert_physics_linearisation_is(&exp, &model.linearize(&x0, &u0).unwrap());
    // The design stays nominal: the gain is the default scenario's.
    let nominal_exp = experiment();
    assert_eq!(exp.lqr.k, nominal_exp.lqr.k);
}

/// Where the convergence stops: halving the substep halves the error (first order, ≈ 3.8
/// rad·s⁻¹ × h over this 1 s release) down to h = 62.5 µs (16 substeps); then the ratio
/// falls (1.8, then 1.4 at 15.6 µs, 9.9e-5 rad): a floor of about 1e-4 rad the engine's
/// single-precision state and its fixed per-step work set. The convergence claim of
/// `passive_release_agrees_with_rk4_and_converges_with_substeps` stops at 8 substeps,
/// above it.
#[test]
fn the_convergence_in_substeps_stops_at_a_floor() {
    let exp = experiment();
    let mut errs = Vec::new();
    for s in [1, 2, 4, 8, 16, 32, 64] {
        errs.push((s, release_error(&exp, 0.3, 1.0, s)));
    }
    for (s, e) in &errs {
        println!(
            "substeps {s:>3} (h = {:.3e} s): max |Δθ| = {e:.3e} rad",
            exp.scenario.dt / *s as f64
        );
    }
    let ratios: Vec<f64> = errs.windows(2).map(|w| w[0].1 / w[1].1).collect();
    // First order down to 16 substeps (ratios 1.94–2.02 measured), the floor below.
    assert!(
        ratios[..4].iter().all(|r| (1.8..2.2).contains(r)),
        "{ratios:?}"
    );
    assert!(*ratios.last().unwrap() < 1.6, "{ratios:?}");
}
