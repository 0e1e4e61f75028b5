//! Why the jointed rollers recover from smaller tilts than the ideal omniwheels: the wheels'
//! normal loads, read from the solver, against statics, and during recoveries
//! (`twinlab::robots::ballbot::loads`; docs/robots/ballbot.md, "Why the rollers recover
//! less"). `cargo test --release --test ballbot_loads -- --nocapture` prints the figures.

use twinlab::lab::twin::Plant;
use twinlab::lab::Robot as _;
use twinlab::robots::ballbot::generator::{WheelKind, BODY};
use twinlab::robots::ballbot::loads::{fall_loads, static_wheel_load, FallLoads, WheelLoad};
use twinlab::robots::ballbot::{BallbotExperiment, BallbotScenario};

/// The wheel loads after 1 s with the body held upright (rotations locked) and the wheels
/// braked by their speed loops at zero.
fn held_upright(wheels: WheelKind, preload: f64) -> ([WheelLoad; 3], f64, f64) {
    let exp = BallbotExperiment::build(BallbotScenario {
        wheels,
        preload,
        ..Default::default()
    })
    .expect("ballbot loads");
    let mut p = exp.physics().expect("plant");
    let h = p.world.link_handle(BODY).expect("body link");
    if let Some(b) = p.world.physics.bodies.get_mut(h) {
        b.lock_rotations(true, true);
    }
    p.set_input(&nalgebra::DVector::zeros(3));
    for _ in 0..800 {
        p.step();
    }
    (
        p.wheel_loads(),
        p.weight_on_ball(),
        exp.params.wheel.contact_zenith_deg,
    )
}

#[test]
fn at_rest_the_wheel_loads_carry_the_weight_and_a_preload_adds_its_share_to_each() {
    for wheels in [WheelKind::Rollers, WheelKind::Ideal] {
        let (bare, weight, zenith) = held_upright(wheels, 0.0);
        let (loaded, _, _) = held_upright(wheels, 30.0);
        let each = static_wheel_load(weight, zenith);
        let total: f64 = bare.iter().map(|l| l.normal).sum();
        println!(
            "{wheels:?}: loads {:.2} / {:.2} / {:.2} N, sum {total:.2} N, statics 3 × {each:.2} = {:.2} N",
            bare[0].normal,
            bare[1].normal,
            bare[2].normal,
            3.0 * each
        );
        assert!(bare.iter().all(|l| l.touching == 1), "{bare:?}");
        // The normals carry the weight (W / cos α in all) but for what the braked wheels'
        // friction carries along their rolling directions, which have a vertical component
        // (measured 3.3% on the rollers, 0.6% on the ideal wheels): bound 5%.
        assert!(
            (total - 3.0 * each).abs() < 0.05 * 3.0 * each,
            "{total} vs {}",
            3.0 * each
        );
        // How the weight splits among the wheels is statically indeterminate (friction),
        // but a 30 N clamp along the axis of symmetry adds the same 30 / (3 cos α) to each
        // (measured within 1.5% on the rollers, 2.5% on the ideal wheels): bound 4%.
        let share = static_wheel_load(30.0, zenith);
        for (i, (a, b)) in bare.iter().zip(&loaded).enumerate() {
            let added = b.normal - a.normal;
            println!(
                "  wheel {}: +{added:.3} N with a 30 N preload (statics {share:.3})",
                i + 1
            );
            assert!(
                (added - share).abs() < 0.04 * share,
                "wheel {}: {added} vs {share}",
                i + 1
            );
        }
    }
}

fn fall(wheels: WheelKind, preload: f64, tilt: f64) -> FallLoads {
    let base = BallbotScenario {
        wheels,
        preload,
        ..Default::default()
    };
    let f = fall_loads(&base, tilt, 6.0, 1.0).expect("fall runs");
    println!(
        "{wheels:?}, preload {preload} N, tilt {tilt}: recovered {}, smallest load {:.1} N \
            (wheel {} at {:.3} s), some wheel: below a tenth {:.0}%, pulling {:.0}%, without a \
            roller {:.0}% of the first second",
        f.recovered,
        f.min_normal,
        f.min_at.0,
        f.min_at.1,
        100.0 * f.unloaded_share,
        100.0 * f.pulling_share,
        100.0 * f.lifted_share
    );
    f
}

#[test]
fn the_rollers_fall_when_a_wheel_lifts_off_which_the_ideal_wheels_prevent_by_pulling() {
    // Below the gap the rollers keep every wheel on the ball and recover.
    let small = fall(WheelKind::Rollers, 0.0, 0.15);
    assert!(small.recovered && small.lifted_share == 0.0, "{small:?}");
    // From 0.2 rad a wheel spends most of the first second off the ball, and the robot falls.
    let lost = fall(WheelKind::Rollers, 0.0, 0.2);
    assert!(!lost.recovered && lost.lifted_share > 0.5, "{lost:?}");
    // The ideal wheels recover from 0.25 rad only because their bilateral lock pulls the
    // wheel onto the ball for part of the recovery, which no roller can.
    let ideal = fall(WheelKind::Ideal, 0.0, 0.25);
    assert!(
        ideal.recovered && ideal.min_normal < -5.0 && ideal.pulling_share > 0.1,
        "{ideal:?}"
    );
    // Hold the ball up into the wheels (60 N) and the rollers never lift off and recover as
    // far as the ideal wheels do.
    for tilt in [0.25, 0.3] {
        let clamped = fall(WheelKind::Rollers, 60.0, tilt);
        assert!(
            clamped.recovered && clamped.lifted_share == 0.0,
            "{clamped:?}"
        );
    }
}
