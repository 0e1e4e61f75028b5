//! Validation 4 of the cart-pole: where the upright linearisation stops holding.
//!
//! Metric (see `twinlab::robots::cartpole::sweep`): the linear model's prediction error at
//! initial angle θ0 is `max_t |θ_linear(t) − θ_physics(t)| / θ0` over the first 3 s of the
//! closed loop, both plants under the same LQR and force limit. The test prints the table
//! and asserts what must hold, not the numbers.

use twinlab::robots::cartpole::{
    first_angle_exceeding, linearisation_sweep, recoverable_angle, sweep_table, CartPoleScenario,
    SweepSettings,
};

#[test]
fn linear_model_error_grows_with_angle_while_the_nonlinear_model_keeps_up() {
    let sc = CartPoleScenario::default();
    let s = SweepSettings::default();
    let angles: Vec<f64> = (1..=7).map(|k| 5.0 * k as f64).collect(); // 5°..35°, all recoverable at 10 N
    let rows = linearisation_sweep(&sc, &angles, &s).unwrap();
    println!("{}", sweep_table(&rows));
    println!(
        "linear-model error first > 10% at {:?} deg",
        first_angle_exceeding(&rows, 0.10)
    );
    for w in rows.windows(2) {
        assert!(
            w[1].linear_error > w[0].linear_error,
            "linear error must grow with the angle: {:.4} at {}° vs {:.4} at {}°",
            w[1].linear_error,
            w[1].angle_deg,
            w[0].linear_error,
            w[0].angle_deg
        );
    }
    // Where the physics recovers, the nonlinear model must stay far closer to it than the
    // linear one: the gap is the linearisation, not the engine.
    for r in rows.iter().filter(|r| r.physics_recovered) {
        assert!(
            r.model_error < 0.01,
            "nonlinear model off by {:.3}% at {}°",
            100.0 * r.model_error,
            r.angle_deg
        );
        if r.angle_deg >= 10.0 {
            assert!(r.model_error < 0.2 * r.linear_error, "at {}°", r.angle_deg);
        }
    }
    // The linear model is accurate near upright and not at the largest angles.
    assert!(rows[0].linear_error < 0.01);
    assert!(first_angle_exceeding(&rows, 0.10).is_some());
}

#[test]
fn recoverable_angle_is_finite_and_grows_with_the_force_limit() {
    let s = SweepSettings::default();
    let weak = CartPoleScenario {
        force_limit: 10.0,
        ..Default::default()
    };
    let strong = CartPoleScenario {
        force_limit: 20.0,
        ..weak.clone()
    };
    let a10 = recoverable_angle(&weak, &s, 2.0, 88.0, 0.5).unwrap();
    let a20 = recoverable_angle(&strong, &s, 2.0, 88.0, 0.5).unwrap();
    println!(
        "largest recoverable initial angle on the physics: {a10:?}° at 10 N, {a20:?}° at 20 N"
    );
    let a10 = a10.expect("small angles recover at 10 N");
    let a20 = a20.expect("small angles recover at 20 N");
    assert!(
        a10 < 88.0,
        "the recoverable region must be bounded under a 10 N limit"
    );
    assert!(
        a20 > a10,
        "a larger force limit must recover from larger angles"
    );
}
