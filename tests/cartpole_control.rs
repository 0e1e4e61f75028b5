//! Validation 3 of the cart-pole: the controllers designed on the analytic model balance
//! the Rapier plant.

use twinlab::robots::cartpole::{CartPoleScenario, ControllerKind, Experiment, PidSettings};

fn run_physics(sc: CartPoleScenario) -> Vec<nalgebra::DVector<f64>> {
    let exp = Experiment::new(sc).unwrap();
    let mut twin = exp
        .twin_of(&[twinlab::robots::twin::Role::Physics])
        .unwrap();
    exp.run_twin(&mut twin).unwrap();
    twin.members.pop().unwrap().trajectory.x
}

#[test]
fn lqr_brings_the_rapier_cartpole_back_from_0_2_rad_by_10_s() {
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
fn cascaded_pid_also_balances_the_rapier_cartpole() {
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
