//! The ballbot: generated URDF, omniwheel kinematics against the physics, balance from the
//! thesis's initial tilt, the speed loop against the motor's exact response, the physics'
//! linearisation, and where the planar model stops holding. Numbers print with
//! `cargo test --release --test ballbot -- --nocapture`.

use twinlab::lab::Robot as _;
use twinlab::robots::ballbot::generator::{ideal_urdf, urdf, RollerShape, WheelKind};
use twinlab::robots::ballbot::params::BallbotParams;
use twinlab::robots::ballbot::validation::{
    kinematics, physics_linearization, speed_step, tilt_sweeps, TiltCase, KINEMATICS_COMMANDS,
};
use twinlab::robots::ballbot::{BallbotExperiment, BallbotScenario};

fn experiment() -> BallbotExperiment {
    BallbotExperiment::build(BallbotScenario::default()).expect("default ballbot loads")
}

#[test]
fn the_committed_urdf_is_the_generators_output() {
    let p = BallbotParams::load(&twinlab::robots::asset("ballbot.toml")).unwrap();
    let committed = twinlab::sim::assets::builtin_text("ballbot.urdf")
        .unwrap()
        .to_string();
    assert!(
        committed == urdf(&p),
        "assets/ballbot.urdf differs from the generator's output: run `twinlab generate-urdf`"
    );
    // The analytic models read their constants from it: body (everything but the ball)
    // mass and COM height, the ball's mass.
    let ideal = twinlab::sim::assets::builtin_text("ballbot_ideal.urdf")
        .unwrap()
        .to_string();
    assert!(
        ideal == ideal_urdf(&p),
        "assets/ballbot_ideal.urdf differs from the generator's output: run `twinlab generate-urdf --ideal --out assets/ballbot_ideal.urdf`"
    );
    let exp = experiment();
    println!("planar parameters from the URDF: {:?}", exp.planar);
    // The ideal variant is the same robot: same masses and COM height.
    let ideal_exp = BallbotExperiment::build(BallbotScenario {
        wheels: WheelKind::Ideal,
        ..Default::default()
    })
    .unwrap();
    assert!((ideal_exp.planar.body_mass - exp.planar.body_mass).abs() < 1e-9);
    assert!((ideal_exp.planar.length - exp.planar.length).abs() < 1e-9);
    assert!((exp.planar.ball_mass - p.ball.mass).abs() < 1e-12);
    assert!(exp.planar.length > 0.3 && exp.planar.length < 0.6);
}

#[test]
fn omniwheel_kinematics_match_the_physics() {
    let exp = experiment();
    let rows = kinematics(&exp, &KINEMATICS_COMMANDS, 3.0).unwrap();
    for r in &rows {
        print_row(r);
        // Tolerance 2%: the barrel rollers touch the ball on the rim at the design's 45°
        // with 100 Hz contacts (0.7 mm deep), so (3.28) holds up to the contacts' residual
        // slip (measured 0.1–0.6%). The sphere rollers with the engine's 30 Hz contacts
        // miss it by 4% and 12% (`sphere_rollers_show_where_the_spin_error_comes_from`).
        assert!(r.kinematic_error < 0.02, "{r:?}");
        // The direction is right: the measured rate is within 10° of the commanded one.
        let (m, c) = (
            nalgebra::Vector3::from(r.measured),
            nalgebra::Vector3::from(r.command),
        );
        assert!(m.angle(&c) < 10f64.to_radians(), "{r:?}");
    }
}

fn print_row(r: &twinlab::robots::ballbot::validation::KinematicsRow) {
    let c = &r.contacts;
    println!(
        "ω_b {:?}: measured {:.3?}, from wheel speeds {:.3?}; kinematic error {:.1}%, tracking {:.1}%, ripple {:.1}%; contacts {:.2}/step, {:.2} mm deep, zenith {:.1}°, slip {:.1}%",
        r.command, r.measured, r.from_wheels,
        100.0 * r.kinematic_error, 100.0 * r.tracking_error, 100.0 * r.ripple,
        c.per_step, 1e3 * c.depth, c.zenith_deg, 100.0 * c.drive_slip
    );
}

fn print_sweeps(plant: &str, sweeps: &[twinlab::robots::ballbot::sweeps::TiltSweep]) {
    for s in sweeps {
        println!(
            "{plant}, {}: error > 10% from {:?} rad with drives, {:?} rad with commanded acceleration; floor {:.5} rad; largest recovered {:?} rad",
            s.name, s.model_breaks_at, s.commanded_model_breaks_at, s.floor, s.largest_recovered
        );
        for p in &s.points {
            println!(
                "  tilt {:.2}: error {:.4} with drives, {:.4} commanded, recovered {}",
                p.tilt, p.model_error, p.commanded_model_error, p.recovered
            );
        }
    }
}

#[test]
fn sphere_rollers_show_where_the_spin_error_comes_from() {
    // The URDF's sphere rollers with the engine's 30 Hz contacts, then with 100 Hz. At 30
    // Hz the ball sinks ~5 mm into the rollers, the contacts move to a ~48° zenith and
    // spin misses (3.28) by ~12%; at 100 Hz the ball sits ~1 mm deep, the contacts return
    // to the design's 45°, and spin agrees within 5% (horizontal rolling within 3%) — the
    // kinematics is right; the soft contacts' geometry and slip were the error. (The
    // barrels' scallop-free rim then takes it to 0.6%.)
    let commands = [[2.0, 0.0, 0.0], [0.0, 0.0, 2.0]];
    let sphere = |contact_frequency| {
        BallbotExperiment::build(BallbotScenario {
            roller_shape: RollerShape::Sphere,
            contact_frequency,
            ..Default::default()
        })
        .unwrap()
    };
    let soft = kinematics(&sphere(30.0), &commands, 3.0).unwrap();
    let stiff_exp = sphere(100.0);
    let stiff = kinematics(&stiff_exp, &commands, 3.0).unwrap();
    let zenith = stiff_exp.params.wheel.contact_zenith_deg;
    for (a, b) in soft.iter().zip(&stiff) {
        print_row(a);
        print_row(b);
        assert!(
            a.contacts.depth > 3e-3 && b.contacts.depth < 1.5e-3,
            "{a:?} {b:?}"
        );
        assert!(a.contacts.zenith_deg > zenith + 2.0, "{a:?}");
        assert!((b.contacts.zenith_deg - zenith).abs() < 1.5, "{b:?}");
        assert!(b.kinematic_error < a.kinematic_error, "{a:?} {b:?}");
        let tol = if b.command[2] != 0.0 { 0.05 } else { 0.03 };
        assert!(b.kinematic_error < tol, "{b:?}");
    }
}

#[test]
fn barrel_rollers_with_stiff_contacts_match_the_kinematics_and_the_model() {
    // The rollers' true barrel surface (`roller_shape = "barrel"`, solved in closed form
    // by the contact hook) with contacts stiff enough (100 Hz) that the ball sits < 1 mm
    // deep: the wheel then touches the ball on its rim at the design's 45°, so (3.28)
    // should hold to the contacts' residual slip. Tolerance 2% (measured 0.1% rolling,
    // 0.8% spin; the spheres leave 4% and 12% at 30 Hz, 1.8% and 3.4% at 100 Hz).
    let barrel = BallbotScenario {
        roller_shape: RollerShape::Barrel,
        contact_frequency: 100.0,
        ..Default::default()
    };
    let exp = BallbotExperiment::build(barrel.clone()).unwrap();
    let zenith = exp.params.wheel.contact_zenith_deg;
    let rows = kinematics(&exp, &[[2.0, 0.0, 0.0], [0.0, 0.0, 2.0]], 3.0).unwrap();
    for r in &rows {
        print_row(r);
        assert!(r.kinematic_error < 0.02, "{r:?}");
        assert!(r.contacts.depth < 1.5e-3, "{r:?}");
        assert!((r.contacts.zenith_deg - zenith).abs() < 1.0, "{r:?}");
    }
    // Balance from 0.1 rad in both planes, holding position: the barrels leave no
    // scallop for the lean to jitter on, so the tilt settles (measured 1.55 s, the ideal
    // omniwheels' 1.48 s) and the planar model with drives follows the physics' lean to
    // 0.0032 rad over the first 3 s (spheres: 0.0143). Bounds: 2.5 s and 0.006 rad.
    let exp = BallbotExperiment::build(BallbotScenario {
        path: vec![twinlab::robots::ballbot::path::PathSegment::Hold { duration: 6.0 }],
        push: twinlab::robots::ballbot::scenario::Push {
            time: -1.0,
            ..Default::default()
        },
        duration: 6.0,
        ..barrel
    })
    .unwrap();
    let m = exp.run_metrics().unwrap().1;
    println!(
        "barrels at 100 Hz: settled at {:?} s, lean model - physics {:.4} rad, final tilt {:.4} rad",
        m.settle_time, m.model_vs_physics_tilt, m.final_tilt
    );
    assert!(m.settle_time.is_some_and(|t| t < 2.5), "{m:?}");
    assert!(m.model_vs_physics_tilt < 0.006, "{m:?}");
    assert!(m.final_tilt < 0.01, "{m:?}");
}

#[test]
fn the_speed_loop_matches_the_motor_and_pid_response() {
    let exp = experiment();
    let series = speed_step(&exp, 5.0, 1.0).unwrap();
    let worst = series
        .iter()
        .map(|(_, a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let (_, phys, analytic) = series.last().copied().unwrap();
    println!("speed step to 5 rad/s: largest |physics − analytic| {worst:.2e} rad/s; at 1 s {phys:.4} vs {analytic:.4}");
    // Same discrete PID and motor, the wheel's inertia from the URDF; the engine's f32
    // velocities are all that may differ. Its rounding is ~6e-8 relative, 3e-7 rad/s at
    // 5 rad/s per step; independent per step, it adds up like a random walk through the
    // PID's integral: √1000 steps × 3e-7 ≈ 1e-5 rad/s by 1 s. Twice that is the bound
    // (measured 1.9e-6). A wheel inertia 1e-5 off moves the gap to 6.5e-5 (0.1% off: 6.3e-3).
    assert!(worst < 2e-5, "{worst}");
    // P = 4 with I = 0.5 leaves a slow integral: the wheel is within 10% of its reference
    // after 1 s, and above 4 rad/s.
    assert!(phys > 4.0 && (phys - 5.0).abs() < 0.5);
}

#[test]
fn balances_from_the_theses_initial_tilt() {
    let exp = BallbotExperiment::build(BallbotScenario {
        path: vec![twinlab::robots::ballbot::path::PathSegment::Hold { duration: 8.0 }],
        push: twinlab::robots::ballbot::scenario::Push {
            time: -1.0,
            ..Default::default()
        },
        duration: 8.0,
        ..Default::default()
    })
    .unwrap();
    let (run, m) = exp.run_metrics().unwrap();
    let m = &m;
    println!(
        "from 0.1 rad in both planes: settled (tilt < 0.01 rad) at {:?} s, largest tilt {:.3} rad, ball {:.3} m from its start at 8 s, final tilt {:.4} rad",
        m.settle_time, m.max_tilt, m.final_error, m.final_tilt
    );
    let settle = m.settle_time.expect("settles");
    // Stated time: 2.5 s (measured 1.55 s; the sphere rollers' ~0.01 rad lean jitter on
    // their scalloped rim made it 2.39 s, the ideal omniwheels 1.48 s).
    assert!(settle < 2.5, "{settle}");
    let late = run
        .physics()
        .t
        .iter()
        .zip(&run.physics().x)
        .filter(|(t, _)| **t >= 2.0)
        .map(|(_, x)| x[0].abs().max(x[4].abs()))
        .fold(0.0, f64::max);
    println!("largest lean after 2 s: {late:.4} rad");
    assert!(late < 0.01, "{late}");
    assert!(m.final_tilt < 0.01 && m.final_error < 0.05, "{m:?}");
}

#[test]
fn the_physics_linearisation_is_near_the_inertial_model_and_far_from_the_thesis_model() {
    let exp = experiment();
    let l = physics_linearization(&exp, 0.02).unwrap();
    let entries = [
        (
            "A[θ̈, θ]",
            l.physics.a[(1, 0)],
            l.inertial.a[(1, 0)],
            l.thesis.a[(1, 0)],
        ),
        (
            "A[ẍ, θ]",
            l.physics.a[(3, 0)],
            l.inertial.a[(3, 0)],
            l.thesis.a[(3, 0)],
        ),
        (
            "B[θ̈]",
            l.physics.b[(1, 0)],
            l.inertial.b[(1, 0)],
            l.thesis.b[(1, 0)],
        ),
        (
            "B[ẍ]",
            l.physics.b[(3, 0)],
            l.inertial.b[(3, 0)],
            l.thesis.b[(3, 0)],
        ),
    ];
    for (name, p, i, t) in entries {
        println!("{name}: physics {p:.3}, inertial model {i:.3}, thesis model {t:.3}");
        // Within 10% of the model with the ball's, body's and wheels' inertia (measured
        // 0.1%, 5.3%, 3.1%, 8.1%: the barrel rollers on 100 Hz contacts; the jointed
        // rollers' own masses and the contacts' compliance are what the model leaves out).
        assert!(
            p * i > 0.0 && ((p - i) / i).abs() < 0.1,
            "{name}: {p} vs {i}"
        );
        // The thesis's model (a light cart pushed by an external force) is off by an order
        // of magnitude: it has no ball inertia and no reaction on the body.
        assert!((t / p).abs() > 5.0, "{name}");
    }
    // Where the gap of the URDF's sphere rollers on the engine's soft (30 Hz), recycled
    // contacts came from: their lean row is 16–22% slower than the model (measured
    // A[θ̈, θ] 24.9, B[θ̈] 5.8 against 29.7 and 6.9).
    let spheres = BallbotExperiment::build(BallbotScenario {
        roller_shape: RollerShape::Sphere,
        contact_frequency: 30.0,
        ..Default::default()
    })
    .unwrap();
    let e = physics_linearization(&spheres, 0.02).unwrap();
    for (name, p, m) in [
        ("A[θ̈, θ]", e.physics.a[(1, 0)], e.inertial.a[(1, 0)]),
        ("B[θ̈]", e.physics.b[(1, 0)], e.inertial.b[(1, 0)]),
    ] {
        println!("sphere rollers, 30 Hz {name}: physics {p:.3}, model with inertia {m:.3}");
        assert!((m - p) / m > 0.1, "{name}: {p} vs {m}");
    }
}

#[test]
fn where_the_planar_model_stops_holding() {
    let exp = experiment();
    // The report's tilts are 0.02–0.3 rad in six steps (`twinlab validate ballbot`); four
    // carry every claim below: 0.02 (the floor while driving), the thesis's 0.1, 0.15 (the
    // largest recovered in one plane, where the model is furthest off) and 0.3 (recovered
    // by no case).
    let sweeps = tilt_sweeps(&exp.scenario, &[0.02, 0.1, 0.15, 0.3], &TiltCase::ALL).unwrap();
    print_sweeps("jointed rollers", &sweeps);
    // The controller recovers the thesis's 0.1 rad in both planes under the 12 V supply.
    assert!(sweeps[1].largest_recovered.unwrap_or(0.0) >= 0.1);
    // And it does not recover everything: at 0.3 rad no case does.
    assert!(sweeps
        .iter()
        .all(|s| s.points.last().map(|p| !p.recovered).unwrap_or(true)));
    // Wherever the physics recovers, the model with the speed loops, motors and the
    // wheels' inertia follows the physics' lean within 10% of the tilt (measured 3.2–8.4%
    // with the barrel rollers, up to 0.15 rad in one plane and 0.10 rad in both, with and
    // without a 1 rad/s yaw rate; the sphere rollers with 30 Hz contacts were 10.5–17%
    // off), and closer than the model whose ball accelerates as commanded (15–21%: it
    // assumes the wheels track their references, which with the thesis's P = 4, I = 0.5
    // they do to ~80%). The error passes 10% only where the physics no longer recovers.
    // While driving, the smallest tilt sits on the floor of the models' own error on the
    // path's accelerations (0.0033 rad): there within twice the floor.
    for s in &sweeps {
        let driving = s.name.contains("driving");
        for p in s.points.iter().filter(|p| p.recovered) {
            if driving && p.tilt < 0.05 {
                assert!(
                    p.model_error * p.tilt < 2.0 * s.floor + 1e-3,
                    "{}: {p:?}",
                    s.name
                );
                continue;
            }
            assert!(p.model_error < 0.1, "{}: {p:?}", s.name);
            assert!(p.model_error < p.commanded_model_error, "{}: {p:?}", s.name);
        }
        assert!(
            s.floor > 0.0 && s.floor < 0.01,
            "{}: floor {}",
            s.name,
            s.floor
        );
    }
}

#[test]
fn the_ideal_omniwheel_plant_matches_the_kinematics_and_the_model_with_inertia() {
    // The comparison plant: no rollers, each rim held on the ball by the engine-side
    // ideal-omniwheel constraint (no slip along the rolling direction, free along the
    // axle). Two independent checks against it:
    let exp = BallbotExperiment::build(BallbotScenario {
        wheels: WheelKind::Ideal,
        ..Default::default()
    })
    .unwrap();
    // 1. The omniwheel kinematics (3.28) — exact for an ideal omniwheel, so what remains is
    //    the solver's residual (8 substeps; measured 0.2%): within 1%.
    let rows = kinematics(
        &exp,
        &[[2.0, 0.0, 0.0], [0.0, 0.0, 2.0], [1.0, -1.0, 1.0]],
        3.0,
    )
    .unwrap();
    for r in &rows {
        print_row(r);
        assert!(r.kinematic_error < 0.01, "{r:?}");
        assert_eq!(
            r.contacts.per_step, 0.0,
            "no roller contacts in the ideal plant"
        );
    }
    // 2. The physics' own linearisation against the planar model with the ball's, body's
    //    and wheels' inertia (derived independently, by Lagrange): every entry within 5%
    //    (measured 0.3–1.6%) — where the jointed rollers' physics is 14–30% away.
    let lin = physics_linearization(&exp, 0.02).unwrap();
    for (name, i, is_b) in [
        ("A[θ̈, θ]", 1, false),
        ("A[ẍ, θ]", 3, false),
        ("B[θ̈]", 1, true),
        ("B[ẍ]", 3, true),
    ] {
        let pick =
            |l: &twinlab::models::Linearization| if is_b { l.b[(i, 0)] } else { l.a[(i, 0)] };
        let (p, m) = (pick(&lin.physics), pick(&lin.inertial));
        println!("ideal omniwheel {name}: physics {p:.3}, model with inertia {m:.3}");
        assert!(((p - m) / m).abs() < 0.05, "{name}: {p} vs {m}");
    }
    // And it balances from the thesis's 0.1 rad in both planes.
    let m = exp.run_metrics().unwrap().1;
    println!("ideal omniwheel: settled at {:?} s", m.settle_time);
    assert!(m.settle_time.is_some_and(|t| t < 3.0));
}

#[test]
fn with_ideal_omniwheels_the_planar_model_holds_until_the_planes_couple() {
    // On the ideal-omniwheel plant (no rollers' jitter: floor ~1e-4 rad) the planar model
    // with drives follows the physics within 3% of the tilt up to 0.2 rad — in one plane
    // and in both (measured 0.7–1.9%) — and the decoupled planes break down when both lean
    // far: past 10% at 0.25–0.3 rad in both planes (measured 10.2% at 0.25, 26% at 0.3)
    // while one plane still holds (1.9% at 0.3). The model whose ball accelerates as
    // commanded is off by ~17% at every tilt: the speed loop's lag, not the tilt, is what
    // it misses.
    let base = BallbotScenario {
        wheels: WheelKind::Ideal,
        ..Default::default()
    };
    let tilts = [0.05, 0.1, 0.2, 0.3];
    let cases = [TiltCase::OnePlane, TiltCase::BothPlanes];
    let sweeps = tilt_sweeps(&base, &tilts, &cases).unwrap();
    print_sweeps("ideal omniwheels", &sweeps);
    let (one, both) = (&sweeps[0], &sweeps[1]);
    for s in [one, both] {
        assert!(s.floor < 1e-3, "{}: floor {}", s.name, s.floor);
        for p in s.points.iter().filter(|p| p.tilt <= 0.2) {
            assert!(p.recovered && p.model_error < 0.03, "{}: {p:?}", s.name);
            assert!(p.commanded_model_error > 0.1, "{}: {p:?}", s.name);
        }
    }
    assert!(one.points[3].model_error < 0.05, "{:?}", one.points[3]);
    assert!(both.points[3].model_error > 0.1, "{:?}", both.points[3]);
    assert_eq!(both.model_breaks_at, Some(0.3));
}
