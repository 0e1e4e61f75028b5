//! Validation 3 of the cart-pole: the controllers designed on the analytic model balance
//! the Rapier plant, and at small angles the physics follows the closed loop that the
//! design predicts on the linear model.
//!
//! The prediction is computed here, independently of the controller code: the
//! zero-order-hold model `(Ad, Bd)` of the analytic linearisation at the 10 ms control period,
//! closed by `u = −K x` (LQR) or by the cascade's difference equations written out below
//! (PID). A wrong gain, a wrong controller law or a wrong model parameter moves the physics
//! away from this prediction.

use nalgebra::{DMatrix, DVector};
use twinlab::control::lqr::zoh;
use twinlab::lab::twin::Role;
use twinlab::lab::Robot as _;
use twinlab::robots::cartpole::{
    CartPoleExperiment, CartPoleScenario, ControllerKind, PidSettings,
};

/// The physics trajectory at the control ticks (the default record period is one tick).
fn run_physics(sc: CartPoleScenario) -> Vec<DVector<f64>> {
    let exp = CartPoleExperiment::build(sc).unwrap();
    let mut twin = exp.twin_of(&[Role::Physics]).unwrap();
    exp.run_twin(&mut twin).unwrap();
    twin.members.pop().unwrap().trajectory.x
}

/// The ZOH model of the experiment's analytic linearisation at its control period.
fn sampled_model(exp: &CartPoleExperiment) -> (DMatrix<f64>, DMatrix<f64>) {
    zoh(&exp.linear.a, &exp.linear.b, exp.scenario.control_period)
}

/// A small-angle scenario: 0.01 rad keeps the dynamics' nonlinearity (relative O(θ²) ≈ 1e-4)
/// far below the engine's first-order integration error, which sets the tolerances below.
fn small_angle(controller: ControllerKind, duration: f64) -> CartPoleScenario {
    let mut sc = CartPoleScenario {
        controller,
        duration,
        ..Default::default()
    };
    sc.initial.theta = 0.01;
    sc
}

/// Largest |a_k[i] − b_k[i]| over the samples both have, for components `i`.
fn max_gap(a: &[DVector<f64>], b: &[DVector<f64>], i: usize) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[i] - y[i]).abs())
        .fold(0.0, f64::max)
}

fn peak(a: &[DVector<f64>], i: usize) -> f64 {
    a.iter().map(|x| x[i].abs()).fold(0.0, f64::max)
}

/// The first sample after which |x_i| stays below `level`.
fn settling_index(a: &[DVector<f64>], i: usize, level: f64) -> usize {
    a.iter()
        .rposition(|x| x[i].abs() > level)
        .map_or(0, |k| k + 1)
}

/// The closed loop of the sampled model under `u = −K x`, tick by tick.
fn lqr_prediction(exp: &CartPoleExperiment) -> Vec<DVector<f64>> {
    let sc = &exp.scenario;
    let (ad, bd) = sampled_model(exp);
    let closed = &ad - &bd * &exp.lqr.k;
    let mut predicted = vec![exp.initial_state()];
    for _ in 1..=(sc.duration / sc.control_period).round() as usize {
        let next = &closed * predicted.last().unwrap();
        predicted.push(next);
    }
    predicted
}

/// The cascade of `twinlab_control::Pid` as its documentation writes it (backward-Euler
/// filtered derivative, no integral action in the default gains, no limits at these
/// angles): `d_k = (d_{k−1} + D N (e_k − e_{k−1})) / (1 + N T)`, `u_k = P e_k + d_k`, and the
/// first difference taken as zero.
struct LoopByHand {
    kp: f64,
    kd: f64,
    n: f64,
    dt: f64,
    derivative: f64,
    prev: Option<f64>,
}

impl LoopByHand {
    fn update(&mut self, e: f64) -> f64 {
        let de = e - self.prev.unwrap_or(e);
        self.prev = Some(e);
        self.derivative = (self.derivative + self.kd * self.n * de) / (1.0 + self.n * self.dt);
        self.kp * e + self.derivative
    }
}

/// The sampled model closed by the PD cascade written out above.
fn pid_prediction(exp: &CartPoleExperiment) -> Vec<DVector<f64>> {
    let sc = &exp.scenario;
    let g = &sc.pid;
    assert_eq!(
        (g.outer_ki, g.inner_ki),
        (0.0, 0.0),
        "the prediction has no integrators"
    );
    let (ad, bd) = sampled_model(exp);
    let loop_of = |kp, kd| LoopByHand {
        kp,
        kd,
        n: g.derivative_filter,
        dt: sc.control_period,
        derivative: 0.0,
        prev: None,
    };
    let (mut outer, mut inner) = (
        loop_of(g.outer_kp, g.outer_kd),
        loop_of(g.inner_kp, g.inner_kd),
    );
    let mut predicted = vec![exp.initial_state()];
    for _ in 1..=(sc.duration / sc.control_period).round() as usize {
        let x = predicted.last().unwrap();
        let theta_ref = outer.update(-x[0]);
        let u = inner.update(x[1] - theta_ref);
        assert!(
            theta_ref.abs() < g.max_lean && u.abs() < sc.force_limit,
            "no limit reached"
        );
        let next = &ad * x + &bd * u;
        predicted.push(next);
    }
    predicted
}

/// How far the physics strays from a prediction: max |Δθ| / θ0 and max |Δp| / peak |p|.
fn gaps_to_prediction(
    sc: &CartPoleScenario,
    predict: fn(&CartPoleExperiment) -> Vec<DVector<f64>>,
) -> (f64, f64) {
    let exp = CartPoleExperiment::build(sc.clone()).unwrap();
    let predicted = predict(&exp);
    let physics = run_physics(sc.clone());
    // Rapier holds positions in f32: the start is applied to within its 6e-8 resolution.
    let start_gap = (&physics[0] - exp.initial_state()).amax();
    assert!(start_gap < 1e-8, "the start was applied: {}", physics[0]);
    (
        max_gap(&physics, &predicted, 1) / sc.initial.theta,
        max_gap(&physics, &predicted, 0) / peak(&predicted, 0),
    )
}

/// The gaps at the scenario's step and at half of it, printed; checks that they are the
/// engine's first-order step error (halving the step halves them, to within 25%), and
/// returns those at the scenario's step.
fn first_order_gaps(
    what: &str,
    sc: &CartPoleScenario,
    predict: fn(&CartPoleExperiment) -> Vec<DVector<f64>>,
) -> (f64, f64) {
    let full = gaps_to_prediction(sc, predict);
    let half_step = CartPoleScenario {
        dt: sc.dt / 2.0,
        ..sc.clone()
    };
    let half = gaps_to_prediction(&half_step, predict);
    println!(
        "{what}, θ0 = {} rad: max |Δθ|/θ0 = {:.3e} (half step {:.3e}), \
         max |Δp|/peak p = {:.3e} (half step {:.3e})",
        sc.initial.theta, full.0, half.0, full.1, half.1
    );
    for (f, h) in [(full.0, half.0), (full.1, half.1)] {
        assert!(
            (1.5..2.5).contains(&(f / h)),
            "{what}: the gap {f:.3e} is not first order in the step (half step: {h:.3e})"
        );
    }
    full
}

/// Checks the physics against a prediction: the gaps first order in the step and below
/// `bounds` (max |Δθ|/θ0, max |Δp|/peak p), and the settling time the prediction promises
/// (|θ| below 1% of θ0 for good) met to within one tick.
fn follows_the_prediction(
    what: &str,
    sc: &CartPoleScenario,
    predict: fn(&CartPoleExperiment) -> Vec<DVector<f64>>,
    (angle_bound, cart_bound): (f64, f64),
) {
    let (angle_gap, cart_gap) = first_order_gaps(what, sc, predict);
    assert!(
        angle_gap < angle_bound,
        "{what}: pole angle off the prediction by {angle_gap:.3e} θ0"
    );
    assert!(
        cart_gap < cart_bound,
        "{what}: cart position off the prediction by {cart_gap:.3e}"
    );
    let predicted = predict(&CartPoleExperiment::build(sc.clone()).unwrap());
    let physics = run_physics(sc.clone());
    let level = 0.01 * sc.initial.theta;
    let (promised, measured) = (
        settling_index(&predicted, 1, level),
        settling_index(&physics, 1, level),
    );
    println!(
        "{what}: settling to 1% of θ0 predicted at {:.2} s, physics {:.2} s",
        promised as f64 * sc.control_period,
        measured as f64 * sc.control_period
    );
    assert!(
        promised > 10,
        "{what}: the prediction must take time to settle"
    );
    assert!(
        promised.abs_diff(measured) <= 1,
        "{what}: settling predicted at tick {promised}, physics at tick {measured}"
    );
}

#[test]
fn lqr_on_the_physics_follows_the_closed_loop_linear_prediction_at_small_angles() {
    // What is left at 1 ms is the step error, shown first order: measured 1.35e-3 and
    // 2.4e-3; twice that is the bound. A gain 20% low or a pole inertia dropped from the
    // model leave a gap that does not halve with the step.
    let sc = small_angle(ControllerKind::Lqr, 5.0);
    follows_the_prediction("LQR", &sc, lqr_prediction, (2.7e-3, 4.8e-3));
}

#[test]
fn cascaded_pid_on_the_physics_follows_its_closed_loop_linear_prediction() {
    // Measured 7.0e-3 and 5.2e-3, first order in the step like the LQR case; twice that is
    // the bound.
    let sc = small_angle(ControllerKind::Pid, 8.0);
    follows_the_prediction("PID", &sc, pid_prediction, (1.4e-2, 1.05e-2));
}

#[test]
fn the_discrete_lqr_gain_is_the_limit_of_the_riccati_recursion_and_keeps_its_promises() {
    let exp = CartPoleExperiment::build(CartPoleScenario::default()).unwrap();
    let (ad, bd) = sampled_model(&exp);
    let q = DMatrix::from_diagonal(&DVector::from_row_slice(&exp.scenario.lqr.q));
    let r = DMatrix::from_element(1, 1, exp.scenario.lqr.r);
    // The textbook value iteration P ← Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA, which the design's
    // doubling algorithm must converge to; it contracts by |z_max|² per step.
    let (p, k) =
        twinlab::control::riccati::dare_by_value_iteration(&ad, &bd, &q, &r, 20_000).unwrap();
    let k_gap = (&k - &exp.lqr.k).amax() / k.amax();
    let p_gap = (&p - &exp.lqr.p).amax() / p.amax();
    println!(
        "K by recursion {k:.6}, design {:.6}: relative gap {k_gap:.2e}",
        exp.lqr.k
    );
    // Both converge to machine precision; 1e-9 leaves room for the conditioning of P.
    assert!(
        k_gap < 1e-9 && p_gap < 1e-9,
        "K gap {k_gap:.2e}, P gap {p_gap:.2e}"
    );
    // The closed-loop eigenvalues the design reports are those of Ad − Bd K.
    let mut reported: Vec<f64> = exp
        .lqr
        .closed_loop_eigenvalues
        .iter()
        .map(|z| z.norm())
        .collect();
    let mut actual: Vec<f64> = (&ad - &bd * &k)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .collect();
    reported.sort_by(f64::total_cmp);
    actual.sort_by(f64::total_cmp);
    for (a, b) in reported.iter().zip(&actual) {
        assert!(
            (a - b).abs() < 1e-9,
            "closed-loop |z|: reported {a}, actual {b}"
        );
    }
    // The cost the Riccati solution promises from x0, x0ᵀ P x0, is what the closed loop
    // accumulates: Σ x_kᵀ Q x_k + u_kᵀ R u_k on the sampled model (the tail after 20 000
    // ticks is below 1e-30 of it).
    let mut x = exp.initial_state();
    let mut cost = 0.0;
    for _ in 0..20_000 {
        let u = -(&exp.lqr.k * &x);
        cost += (x.transpose() * &q * &x)[0] + (u.transpose() * &r * &u)[0];
        x = &ad * &x + &bd * &u;
    }
    let promised = (exp.initial_state().transpose() * &exp.lqr.p * exp.initial_state())[0];
    println!("cost from x0: promised {promised:.9}, accumulated {cost:.9}");
    assert!((cost - promised).abs() < 1e-9 * promised);
}

#[test]
fn lqr_recovers_the_rapier_cartpole_from_0_2_rad_within_10_s() {
    // Outside the small-angle regime: the nonlinear recovery the default scenario shows.
    let sc = CartPoleScenario::default();
    assert_eq!(sc.initial.theta, 0.2);
    assert_eq!(sc.controller, ControllerKind::Lqr);
    let x = run_physics(sc);
    let last = x.last().unwrap();
    println!("LQR on physics, state at 10 s: {:?}", last.as_slice());
    assert!(last[1].abs() < 1e-3, "pole angle {} rad", last[1]);
    assert!(last[0].abs() < 1e-3, "cart position {} m", last[0]);
    // It actually had to work: the pole started 0.2 rad out and the cart moved.
    assert!(x.iter().map(|s| s[0].abs()).fold(0.0, f64::max) > 0.05);
}

#[test]
fn without_control_the_rapier_pole_falls() {
    // The same plant with every gain at zero: guards the tests here against a plant
    // that is stable by itself (e.g. gravity with the wrong sign).
    let sc = CartPoleScenario {
        duration: 2.0,
        controller: ControllerKind::Pid,
        pid: PidSettings {
            inner_kp: 0.0,
            inner_kd: 0.0,
            outer_kp: 0.0,
            outer_kd: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let x = run_physics(sc);
    assert!(
        x.last().unwrap()[1].abs() > 1.0,
        "an uncontrolled pole must fall"
    );
}

#[test]
fn cascaded_pid_recovers_the_rapier_cartpole_from_0_2_rad_within_15_s() {
    let sc = CartPoleScenario {
        controller: ControllerKind::Pid,
        duration: 15.0,
        ..Default::default()
    };
    let x = run_physics(sc);
    let last = x.last().unwrap();
    println!(
        "cascaded PID on physics, state at 15 s: {:?}",
        last.as_slice()
    );
    // The PID cascade is slower and not optimal; it must still hold the pole upright and
    // bring the cart back: |θ| < 0.01 rad, |p| < 0.05 m.
    assert!(last[1].abs() < 1e-2 && last[0].abs() < 5e-2, "{last}");
}
