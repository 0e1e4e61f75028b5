//! Quadrotor validations 2 and 3: the 12-state hover linearisation and the planar drone of
//! the course notes against the Rapier plant, and where each stops holding. Numbers print with
//! `cargo test --release --test quadrotor_linearisation -- --nocapture`.

use nalgebra::DVector;
use twinlab::lab::Robot as _;
use twinlab::robots::quadrotor::linear::{analytic, closed_form, physics, HOVER_STATES};
use twinlab::robots::quadrotor::validation::{
    hover_sweeps, planar_drone, planar_replay, planar_tilt_sweep, without_rotor_drag,
};
use twinlab::robots::quadrotor::{QuadrotorExperiment, QuadrotorScenario};
use twinlab_models::linearize::jacobians;

/// Tolerance for physics-vs-closed-form entry `(i, ·)` of a 12-state Jacobian whose
/// closed-form rows are `rows`. Dynamic rows (velocities, rates): 2% of the row's largest
/// entry plus 1e-3 — one-step central differences of an f32 engine. Kinematic rows
/// (positions, angles): a one-step semi-implicit Euler derivative of a position picks up
/// `dt ×` its velocity row (e.g. dt/m ≈ 1.4e-3 from a thrust, dt·g ≈ 1e-2 from a tilt),
/// plus f32 rounding: `1e-3 + 1.5 dt ×` that row's largest entry.
fn tolerance(rows: &nalgebra::DMatrix<f64>, i: usize, dt: f64) -> f64 {
    let kinematic = i < 3 || (6..9).contains(&i);
    if kinematic {
        1e-3 + 1.5 * dt * rows.row(i + 3).amax()
    } else {
        1e-3 + 0.02 * rows.row(i).amax()
    }
}

/// Asserts every entry of the physics' matrix within [`tolerance`] of the closed form's,
/// naming rows by state and columns by `column`; returns the largest gap and its entry.
fn check_entries(
    what: &str,
    physics: &nalgebra::DMatrix<f64>,
    closed: &nalgebra::DMatrix<f64>,
    column: impl Fn(usize) -> String,
) -> (f64, usize, usize) {
    let mut worst = (0.0f64, 0usize, 0usize);
    for i in 0..physics.nrows() {
        let tol = tolerance(closed, i, 1e-3);
        for j in 0..physics.ncols() {
            let d = (physics[(i, j)] - closed[(i, j)]).abs();
            assert!(
                d <= tol,
                "{what}[{}, {}]: physics {} vs closed form {}",
                HOVER_STATES[i],
                column(j),
                physics[(i, j)],
                closed[(i, j)]
            );
            if d > worst.0 {
                worst = (d, i, j);
            }
        }
    }
    worst
}

fn experiment() -> QuadrotorExperiment {
    QuadrotorExperiment::build(QuadrotorScenario::default()).expect("default quadrotor loads")
}

/// The default quadrotor with every rotor-drag effect (D, k_h, A, B) off, plant and model.
fn no_rotor_drag() -> QuadrotorExperiment {
    let mut exp = experiment();
    exp.config = without_rotor_drag(&exp.config);
    exp.body.drag = [0.0; 3];
    exp.body.kh = 0.0;
    exp.body.drag_torque = [0.0; 2];
    exp.body.rate_damping = [0.0; 3];
    exp
}

#[test]
#[allow(clippy::needless_range_loop)] // (i, j) index three matrices and the names
fn hover_linearisation_three_ways_agrees_entry_by_entry() {
    let exp = experiment();
    let mixer = exp.mixer();
    let cf = closed_form(&exp.body, &mixer);
    let ad = analytic(&exp.body, &mixer).unwrap();
    // Closed form vs automatic differentiation of the quaternion model: both exact, so
    // they agree to rounding.
    assert!(
        (&cf.a - &ad.a).amax() < 1e-12,
        "A: {}",
        (&cf.a - &ad.a).amax()
    );
    assert!(
        (&cf.b - &ad.b).amax() < 1e-9,
        "B: {}",
        (&cf.b - &ad.b).amax()
    );
    // Physics by central differences over one 1 ms step of the f32 engine, at the origin
    // where f32 positions are finest; tolerances in `tolerance`.
    let ph = physics(&exp, 1e-3, 1e-3, 1e-2).unwrap();
    let worst = check_entries("A", &ph.a, &cf.a, |j| HOVER_STATES[j].to_string());
    check_entries("B", &ph.b, &cf.b, |j| format!("f{}", j + 1));
    println!(
        "hover A, B: closed form = autodiff to {:.1e}/{:.1e}; physics vs closed form: max |ΔA| {:.2e} at ({}, {}), max |ΔB| {:.2e}",
        (&cf.a - &ad.a).amax(),
        (&cf.b - &ad.b).amax(),
        worst.0,
        HOVER_STATES[worst.1],
        HOVER_STATES[worst.2],
        (&ph.b - &cf.b).amax()
    );
}

#[test]
fn hover_linearisation_sweeps_find_where_it_stops_holding() {
    let exp = experiment();
    let sweeps = hover_sweeps(&exp).unwrap();
    for s in &sweeps {
        println!("{}: 10% crossing {:?}", s.name, s.crossing_10);
        for p in &s.points {
            println!(
                "  {:>9.4}  e_p {:>8.4}  e_att {:>8.4}",
                p.value, p.position_error, p.attitude_error
            );
        }
    }
    // Independent expectation for the roll sweep: at constant thrust m g the physics
    // accelerates g·(sin φ, 1 − cos φ) against the linear g·(φ, 0); the relative position
    // error is |(φ − sin φ, 1 − cos φ)| / |(sin φ, 1 − cos φ)| ≈ φ/2, i.e. 10% near 0.2 rad.
    // With rotor drag on, both models damp the velocity (differently once tilted), so the
    // closed-form check runs on a drag-free copy.
    let no_drag = no_rotor_drag();
    let no_drag_sweeps = hover_sweeps(&no_drag).unwrap();
    let roll = &no_drag_sweeps[0];
    let expected = |phi: f64| {
        let (s, c) = phi.sin_cos();
        ((phi - s).powi(2) + (1.0 - c).powi(2)).sqrt() / (s * s + (1.0 - c).powi(2)).sqrt()
    };
    for p in &roll.points {
        // Motion is exact up to the O(dt) integration error of the engine (≤ 1e-3 of
        // the displacement at 1 ms) and the unmodelled drag of the growing velocity
        // (the same in both, linear): 0.2% absolute + 2% relative.
        assert!(
            (p.position_error - expected(p.value)).abs() < 2e-3 + 0.02 * expected(p.value),
            "roll {}: e_p {} vs closed-form {}",
            p.value,
            p.position_error,
            expected(p.value)
        );
    }
    let c = roll.crossing_10.expect("the roll sweep crosses 10%");
    assert!((0.17..0.23).contains(&c), "roll crossing {c}");
    println!("without rotor drag, roll tilt: 10% crossing {c:.3} rad");
    // Small perturbations are where the linearisation holds: under 1% at the smallest
    // tilt and rate, at 1 ms physics steps.
    for s in &sweeps[..2] {
        assert!(s.points[0].error() < 0.01, "{}: {:?}", s.name, s.points[0]);
    }
    // A rate ω tilts the body by about ω rad over the 1 s horizon, and tilt breaks the
    // model near 0.2 rad: the rate sweep must cross 10% below 1 rad/s, rising until then.
    let rate = &sweeps[3];
    let c = rate.crossing_10.expect("the rate sweep crosses 10%");
    assert!(c < 1.0, "rate crossing {c}");
    assert!(rate
        .points
        .windows(2)
        .take(10)
        .all(|w| w[1].error() > w[0].error()));
    // Speed: with rotor drag D alone (linear in v) speed never breaks the model — the
    // error stays at or below that of the 0.05 rad roll the sweep starts from (2.2% in the
    // roll sweep); with the drag torque A v (eq. 10) the speed pitches the body, and the
    // tilt it reaches within the horizon breaks it.
    let d_only = {
        let mut e = no_rotor_drag();
        e.config.drag.d = experiment().config.drag.d;
        e.body.drag = e.config.drag.d;
        hover_sweeps(&e).unwrap()
    };
    let speed_d = &d_only[2];
    assert!(speed_d.crossing_10.is_none());
    assert!(
        speed_d.points.iter().all(|p| p.error() < 0.025),
        "{:?}",
        speed_d.points
    );
    let c = sweeps[2]
        .crossing_10
        .expect("with the drag torque, speed breaks the model");
    println!(
        "speed sweep: D only never crosses 10% up to 20 m/s; with A, k_h, B it crosses at {c:.2} m/s"
    );
    // The physics step: the error grows with the step (integration error on top of the
    // model's) and is under 10% at the default 1 ms.
    let steps = &sweeps[4];
    let at_1ms = steps.points.iter().find(|p| p.value == 1e-3).unwrap();
    assert!(at_1ms.error() < 0.1);
    assert!(steps.points.last().unwrap().position_error > 2.0 * at_1ms.position_error);
}

#[test]
fn planar_drone_matches_the_physics_in_the_plane() {
    // The seed's planar drone has no rotor drag: compare with a drag-free plant.
    let exp = no_rotor_drag();
    let drone = planar_drone(&exp);
    // Its printed hover A, B equal the exact Jacobians of its own equations…
    let x0 = DVector::from_vec(vec![0.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
    let u0 = DVector::from_vec(vec![drone.mass * drone.gravity, 0.0]);
    let exact = jacobians::<_, 8>(&drone, &x0, &u0).unwrap();
    let printed = drone.hover_linearization();
    assert!((&exact.a - &printed.a).amax() < 1e-12);
    assert!((&exact.b - &printed.b).amax() < 1e-12);
    // …and the physics' 12-state finite-difference A, B restricted to the plane (rows and
    // columns x, z, −pitch, vx, vz, −ωy; inputs through the pair split) — same tolerance
    // argument as the 12-state test.
    let ph = physics(&exp, 1e-3, 1e-3, 1e-2).unwrap();
    let idx = [0usize, 2, 7, 3, 5, 10];
    let sign = [1.0, 1.0, -1.0, 1.0, 1.0, -1.0];
    let l = drone.arm;
    // δf for a unit u1 (all four rotors +1/4) and a unit u2 (front +1/(4L), back −1/(4L)).
    let du = [
        [0.25, 0.25, 0.25, 0.25],
        [0.25 / l, 0.25 / l, -0.25 / l, -0.25 / l],
    ];
    for (i, (&r, &sr)) in idx.iter().zip(&sign).enumerate() {
        for (j, (&c, &sc)) in idx.iter().zip(&sign).enumerate() {
            let phys = sr * sc * ph.a[(r, c)];
            assert!(
                (phys - printed.a[(i, j)]).abs()
                    <= tolerance(&closed_form(&exp.body, &exp.mixer()).a, r, 1e-3),
                "planar A[{i}, {j}]: physics {phys} vs printed {}",
                printed.a[(i, j)]
            );
        }
        for (j, d) in du.iter().enumerate() {
            let phys: f64 = sr * (0..4).map(|k| ph.b[(r, k)] * d[k]).sum::<f64>();
            let want = printed.b[(i, j)];
            // The 12-state tolerance of the row, scaled by the input's split (|d| ≤ 1/(4L)·4).
            let scale = d.iter().map(|v| v.abs()).sum::<f64>();
            assert!(
                (phys - want).abs()
                    <= scale * tolerance(&closed_form(&exp.body, &exp.mixer()).b, r, 1e-3),
                "planar B[{i}, {j}]: physics {phys} vs printed {want}"
            );
        }
    }
    // Same input history, nonlinear planar equations (RK4) against the physics: hover
    // plus a differential thrust that pitches the drone ±0.4 rad and a collective change.
    let mut x12 = DVector::zeros(12);
    x12[2] = 2.0;
    let hover = drone.mass * drone.gravity;
    let history = |t: f64| {
        [
            hover * (1.0 + 0.1 * (1.3 * t).sin()),
            // θ̈ = 0.8 cos 2t: θ = 0.2 (1 − cos 2t) swings between 0 and 0.4 rad.
            0.8 * drone.inertia * (2.0 * t).cos(),
        ]
    };
    let coarse = planar_replay(&exp, &x12, history, 2e-3, 3.0).unwrap();
    let fine = planar_replay(&exp, &x12, history, 1e-3, 3.0).unwrap();
    println!(
        "planar replay over 3 s: max |Δx|, |Δz|, |Δθ| = {:.2e} m, {:.2e} m, {:.2e} rad at 1 ms ({:.2e}, {:.2e}, {:.2e} at 2 ms); out of plane |y|, |roll|, |yaw| ≤ {:.1e}, {:.1e}, {:.1e}",
        fine.max_error[0], fine.max_error[1], fine.max_error[2],
        coarse.max_error[0], coarse.max_error[1], coarse.max_error[2],
        fine.out_of_plane[0], fine.out_of_plane[1], fine.out_of_plane[2]
    );
    // The restriction to the plane holds by symmetry (equal thrusts in each pair, opposite
    // spins): out-of-plane motion is f32 rounding.
    assert!(
        fine.out_of_plane.iter().all(|e| *e < 1e-4),
        "{:?}",
        fine.out_of_plane
    );
    // What differs is the engine's first-order integration: halving the step about halves
    // the difference (ratio 2 ± 0.6), and at 1 ms it is small against the motion (metres).
    for i in 0..3 {
        let ratio = coarse.max_error[i] / fine.max_error[i];
        assert!((1.4..2.6).contains(&ratio), "axis {i}: ratio {ratio}");
    }
    assert!(fine.max_error[0] < 0.02 && fine.max_error[1] < 0.02 && fine.max_error[2] < 0.01);
    // Where the planar linearisation stops holding (same metric as the 12-state sweep).
    let sweep = planar_tilt_sweep(&exp).unwrap();
    println!("{}: 10% crossing {:?}", sweep.name, sweep.crossing_10);
    for p in &sweep.points {
        println!(
            "  {:>8.4}  e_p {:>8.4}  e_θ {:>8.4}",
            p.value, p.position_error, p.attitude_error
        );
    }
    let c = sweep.crossing_10.expect("crosses 10%");
    assert!((0.17..0.23).contains(&c), "planar crossing {c}");
}
