//! `identify` on synthetic logs: a physics with known perturbed parameters is run, white
//! noise is added to its logged states, and the fit has to find the perturbation, with
//! honest intervals, and say what a log cannot identify.
//!
//! The two computations are independent in what matters: the log comes from `twinlab run`
//! (the closed loop, the controller on the nominal design), the fit replays the plant
//! open-loop on the log's inputs from fitted start states; only the physics' parameters are
//! shared, and those are what is unknown to the fit.

use std::path::{Path, PathBuf};
use twinlab::lab::identify::{Report, Settings};
use twinlab::lab::twin::Role;
use twinlab::lab::LabRobot;

fn robot(name: &str) -> Box<dyn LabRobot> {
    twinlab::robots::registry::builtin().take(name).unwrap()
}

/// `twinlab run <robot> --csv`: the log.
fn make_log(dir: &Path, robot: &str, sets: &[&str], name: &str) -> PathBuf {
    let csv = dir.join(format!("{name}.csv"));
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_twinlab"));
    cmd.args(["run", robot, "--csv"]).arg(&csv);
    cmd.arg("--out").arg(dir.join(format!("{name}.rrd")));
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    csv
}

/// The scenario the fit starts from: the default with `sets` (never the perturbation).
fn scenario(robot: &dyn LabRobot, sets: &[&str]) -> toml::Value {
    let mut v = robot.default_scenario();
    for s in sets {
        v = twinlab::lab::scenario::apply_override_value(&v, s).unwrap();
    }
    v
}

fn fit(
    robot: &dyn LabRobot,
    base: &toml::Value,
    log: &Path,
    keys: &[&str],
    noise: f64,
    seed: u64,
    holdout: f64,
) -> Report {
    let settings = Settings {
        keys: keys.iter().map(|k| k.to_string()).collect(),
        holdout,
        ..Default::default()
    };
    robot
        .identify(base, log, &settings, Some((noise, seed)), &mut |_| {})
        .unwrap()
        .0
}

fn print(report: &Report) {
    for p in &report.parameters {
        println!(
            "  {} {}fitted {:.5} in [{:.5}, {:.5}] identifiable {} {}",
            p.key,
            p.first_guess
                .map_or(String::new(), |g| format!("first guess {g:.5}, ")),
            p.fitted,
            p.interval[0],
            p.interval[1],
            p.identifiable,
            p.reason.as_deref().unwrap_or("")
        );
    }
    for s in &report.holdout {
        println!(
            "  held out {}: RMSE {:.3e} -> {:.3e}",
            s.signal, s.rmse_before, s.rmse_after
        );
    }
}

const CARTPOLE_LOG: &[&str] = &[
    "physics.pole_mass_scale=1.25",
    "physics.pole_length_scale=0.9",
    "excitation.amplitude=3",
    "duration=20",
];

#[test]
fn the_cartpole_fit_recovers_the_perturbed_pole_and_the_held_out_error_falls_below_a_third() {
    let dir = tempfile::tempdir().unwrap();
    let log = make_log(dir.path(), "cartpole", CARTPOLE_LOG, "cp");
    let cp = robot("cartpole");
    let base = scenario(cp.as_ref(), &["excitation.amplitude=3", "duration=20"]);
    let keys = ["physics.pole_mass_scale", "physics.pole_length_scale"];
    let r = fit(cp.as_ref(), &base, &log, &keys, 1e-3, 1, 0.3);
    print(&r);
    for (p, truth) in r.parameters.iter().zip([1.25, 0.9]) {
        assert!(p.identifiable, "{}", p.key);
        assert!(
            p.interval[0] <= truth && truth <= p.interval[1],
            "{}: {truth} outside [{}, {}]",
            p.key,
            p.interval[0],
            p.interval[1]
        );
    }
    // Held out: every signal the wrong pole shows in (before the fit its error is more than
    // three times the 1 mm / 1 mrad noise) is predicted at least three times better. A
    // signal already at the noise floor cannot improve by three.
    let mut checked = 0;
    for s in &r.holdout {
        if s.rmse_before > 3e-3 {
            checked += 1;
            assert!(
                s.rmse_after <= s.rmse_before / 3.0,
                "{}: {} -> {}",
                s.signal,
                s.rmse_before,
                s.rmse_after
            );
        }
    }
    assert!(checked >= 2, "the perturbation shows in {checked} signals");
}

/// Coverage of the 95% intervals over 40 noise seeds. If the intervals are right, the
/// number of fits whose interval holds the truth is Binomial(40, 0.95): mean 38, standard
/// deviation 1.4. The test asks for at least 34 (85%, the coverage asked of it;
/// P(X ≤ 33) = 4.8% for a correct method, and the seeds are fixed, so the test is
/// deterministic); and, so that intervals too wide to be useful do not pass, every interval
/// no wider than 10% of the value.
#[test]
fn the_cartpole_intervals_cover_the_truth_in_85_to_100_percent_of_noise_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "physics.pole_mass_scale=1.25",
        "physics.pole_length_scale=0.9",
        "excitation.amplitude=3",
        "duration=4",
    ];
    let log = make_log(dir.path(), "cartpole", &sets, "cov");
    let cp = robot("cartpole");
    let base = scenario(cp.as_ref(), &["excitation.amplitude=3", "duration=4"]);
    let keys = ["physics.pole_mass_scale", "physics.pole_length_scale"];
    let truth = [1.25, 0.9];
    let seeds = 40;
    let mut covered = [0usize; 2];
    for seed in 0..seeds {
        let r = fit(cp.as_ref(), &base, &log, &keys, 2e-3, 1000 + seed, 0.0);
        for (c, (p, t)) in r.parameters.iter().zip(truth).enumerate() {
            assert!(
                p.interval[1] - p.interval[0] < 0.1 * t,
                "{}: too wide",
                p.key
            );
            if p.interval[0] <= t && t <= p.interval[1] {
                covered[c] += 1;
            }
        }
    }
    println!("cart-pole coverage over {seeds} seeds: {covered:?}");
    for (c, k) in covered.iter().zip(keys) {
        assert!(*c >= 34, "{k}: {c} of {seeds}");
    }
}

/// The quadrotor's drag, motor time constant and thrust, each perturbed, recovered from a
/// slice of the figure-eight; and the same keys' coverage over 40 noise seeds (at least
/// 34 of 40: for a correct method P(X ≤ 33) = 4.8%, so the bound is the 85% asked of it; the
/// seeds are fixed, so the test is deterministic).
/// The quadrotor's default figure-eight on a physics perturbed by `sets`, from 6 s to 9 s
/// (take-off and landing left out), as a CSV log in `dir`.
fn figure_eight(dir: &Path, sets: &[&str]) -> PathBuf {
    let full = make_log(dir, "quadrotor", sets, "q");
    let text = std::fs::read_to_string(&full).unwrap();
    let mut lines = text.lines();
    let mut slice = vec![lines.next().unwrap().to_string()];
    for l in lines {
        let t: f64 = l.split(',').next().unwrap().parse().unwrap();
        if (6.0..9.0).contains(&t) {
            slice.push(l.to_string());
        }
    }
    let log = dir.join("q_slice.csv");
    std::fs::write(&log, slice.join("\n") + "\n").unwrap();
    log
}

/// The equation-error first guess (a linear regression of the logged specific force, no
/// replay) against the physics' true perturbation: thrust within 1.5%, drag within 3% and,
/// where the slice pins it, `k_h` (a term a tenth of the drag's at the figure-eight's
/// speeds) within 5%, from the noisy log; every fitted interval holds the truth. The
/// bounds are what a regression on finite-differenced velocities (2 mm/s noise, 5 ms
/// periods: ~0.6 m/s² of noise per sample over 600 samples) reaches; the replay fit then
/// refines it.
#[test]
fn the_quadrotor_first_guess_lands_near_the_truth_and_the_fit_starts_from_it() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "physics.drag_scale=[1.5, 1.5, 1.0]",
        "physics.thrust_scale=0.95",
        "physics.kh_scale=2",
    ];
    let log = figure_eight(dir.path(), &sets);
    let q = robot("quadrotor");
    let base = q.default_scenario();
    let keys = [
        "physics.drag_scale[0]",
        "physics.drag_scale[1]",
        "physics.thrust_scale",
        "physics.kh_scale",
    ];
    let r = fit(q.as_ref(), &base, &log, &keys, 2e-3, 7, 0.0);
    print(&r);
    for (p, (truth, tol)) in
        r.parameters
            .iter()
            .zip([(1.5, 0.03), (1.5, 0.03), (0.95, 0.015), (2.0, 0.05)])
    {
        match p.first_guess {
            Some(g) => assert!(
                (g / truth - 1.0).abs() < tol,
                "{}: guess {g}, truth {truth}",
                p.key
            ),
            // `k_h`'s term is small: a slice this short may not pin it to a tenth, and then
            // it has no guess (the fit starts it from the scenario's value).
            None => assert_eq!(p.key, "physics.kh_scale", "no first guess"),
        }
        assert!(p.interval[0] <= truth && truth <= p.interval[1], "{p:?}");
    }
}

#[test]
fn the_quadrotor_fit_recovers_drag_motor_lag_and_thrust_and_its_intervals_cover() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "physics.drag_scale=[1.5, 1.5, 1.0]",
        "physics.time_constant_scale=1.3",
        "physics.thrust_scale=0.95",
    ];
    let log = figure_eight(dir.path(), &sets);
    let q = robot("quadrotor");
    let base = q.default_scenario();
    let keys = [
        "physics.drag_scale[0]",
        "physics.drag_scale[1]",
        "physics.time_constant_scale",
        "physics.thrust_scale",
    ];
    let truth = [1.5, 1.5, 1.3, 0.95];
    let seeds = 40;
    let mut covered = [0usize; 4];
    for seed in 0..seeds {
        let r = fit(q.as_ref(), &base, &log, &keys, 2e-3, 2000 + seed, 0.0);
        if seed == 0 {
            print(&r);
        }
        for (c, (p, t)) in r.parameters.iter().zip(truth).enumerate() {
            assert!(p.identifiable, "{}", p.key);
            if p.interval[0] <= t && t <= p.interval[1] {
                covered[c] += 1;
            }
        }
    }
    println!("quadrotor coverage over {seeds} seeds: {covered:?}");
    for (c, k) in covered.iter().zip(keys) {
        assert!(*c >= 34, "{k}: {c} of {seeds}");
    }
}

/// Rotor drag from a hover: the body hardly moves sideways, so the log cannot tell the
/// horizontal drag coefficients, and the report says so instead of giving numbers; the
/// thrust, which the hover does excite, is identified beside them.
#[test]
fn a_hover_log_reports_horizontal_drag_as_not_identifiable() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "mission=\"hover\"",
        "duration=8",
        "physics.drag_scale=[1.5, 1.5, 1.0]",
    ];
    let log = make_log(dir.path(), "quadrotor", &sets, "hover");
    let q = robot("quadrotor");
    let base = scenario(q.as_ref(), &["mission=\"hover\"", "duration=8"]);
    let keys = [
        "physics.drag_scale[0]",
        "physics.drag_scale[1]",
        "physics.thrust_scale",
    ];
    let r = fit(q.as_ref(), &base, &log, &keys, 2e-3, 5, 0.3);
    print(&r);
    for p in &r.parameters[..2] {
        assert!(!p.identifiable, "{} identified from a hover", p.key);
        assert!(p
            .reason
            .as_deref()
            .unwrap()
            .contains("not identifiable from this log"));
    }
    assert!(r.parameters[2].identifiable);
}

#[test]
fn the_cartpole_model_fit_gives_the_effective_parameters_of_the_simplification() {
    // The analytic model against the nominal physics: the simplification is exact for an
    // ideal cart-pole, so the effective scales must come out at 1 within their intervals
    // (the nonlinear model follows Rapier's cart-pole within 2.7e-4 rad, the validation).
    let dir = tempfile::tempdir().unwrap();
    let log = make_log(
        dir.path(),
        "cartpole",
        &["excitation.amplitude=3", "duration=10"],
        "m",
    );
    let cp = robot("cartpole");
    let base = scenario(cp.as_ref(), &["excitation.amplitude=3", "duration=10"]);
    let settings = Settings {
        keys: vec![
            "physics.pole_mass_scale".into(),
            "physics.pole_length_scale".into(),
        ],
        against: Role::Model("model"),
        ..Default::default()
    };
    let r = cp
        .identify(&base, &log, &settings, Some((1e-3, 3)), &mut |_| {})
        .unwrap()
        .0;
    print(&r);
    for p in &r.parameters {
        assert!(p.identifiable);
        assert!((p.fitted - 1.0).abs() < 0.02, "{}: {}", p.key, p.fitted);
    }
}

/// The ballbot's planar model (the commanded-acceleration pivot of length L, the LQ design's
/// simplification) against the physics: a point mass on a pivot has no mass to fit, and its
/// length comes out as the body's pendulum length. A rigid body of mass m and inertia I
/// about its centre of mass, L above a pivot accelerated by a, leans by
/// `θ̈ = m L (g sin θ + a cos θ) / (I + m L²)`; the point-mass pivot of length c·L (the
/// `physics.body_com_scale` c) matches it for `c = 1 + I / (m L²)`, computed here from the
/// URDF's composite inertia. The fitted c must come within 15% of it: the rest is what the
/// physics adds beyond a rigid pivot (the drives' lag between the commanded and the actual
/// ball acceleration, the wheels and rollers).
#[test]
fn the_ballbot_planar_model_fit_gives_the_body_pendulum_length() {
    let dir = tempfile::tempdir().unwrap();
    let log = make_log(dir.path(), "ballbot", &["duration=14"], "b");
    let b = robot("ballbot");
    let base = scenario(b.as_ref(), &["duration=14", "model=\"commanded\""]);
    let settings = Settings {
        keys: vec![
            "physics.body_mass_scale".into(),
            "physics.body_com_scale".into(),
        ],
        against: Role::Model("model"),
        ..Default::default()
    };
    let r = b
        .identify(&base, &log, &settings, None, &mut |_| {})
        .unwrap()
        .0;
    print(&r);
    let urdf =
        twinlab::sim::UrdfModel::load(twinlab::sim::assets::builtin("ballbot.urdf")).unwrap();
    let planar = twinlab::robots::ballbot::experiment::planar_from_urdf(&urdf, 9.81).unwrap();
    let inertia = twinlab::robots::ballbot::inertia::body_inertia(&urdf).unwrap();
    let (m, l) = (planar.body_mass, planar.length);
    let pendulum = 1.0 + inertia[(1, 1)] / (m * l * l);
    println!("rigid-pivot prediction: body_com_scale = 1 + I/(m L²) = {pendulum:.4} (m {m:.3} kg, L {l:.4} m, I {:.4} kg·m²)", inertia[(1, 1)]);
    let (mass, com) = (&r.parameters[0], &r.parameters[1]);
    assert!(!mass.identifiable, "the pivot has no mass: {mass:?}");
    assert!(
        mass.reason
            .as_deref()
            .unwrap()
            .contains("does not excite it"),
        "{mass:?}"
    );
    assert!(com.identifiable, "{com:?}");
    assert!(
        (com.fitted / pendulum - 1.0).abs() < 0.15,
        "{} against {pendulum}",
        com.fitted
    );
}

/// The ballbot's model with drives (the planar models with the ball's, body's and wheels'
/// inertia, turned by the DC motors), replayed on the logged motor voltages, against two
/// physics logs: the nominal one, and one whose motors have a torque constant 1.3 times and
/// a back-EMF constant 0.8 times the parameter file's. On the nominal log the fitted
/// constants are the model's effective ones (near 1: what the model leaves out, the yaw
/// coupling and the rollers' contacts, costs it a little torque). The model's error enters
/// both logs alike, so the ratio of the two fits is the perturbation, to the second-order
/// change of that error with the motors: 2% is allowed (measured: 0.3%).
#[test]
fn the_ballbot_drives_model_fit_follows_the_physics_motor_constants() {
    let dir = tempfile::tempdir().unwrap();
    let sets = ["duration=14"];
    let nominal = make_log(dir.path(), "ballbot", &sets, "n");
    let perturbed = make_log(
        dir.path(),
        "ballbot",
        &[
            "duration=14",
            "physics.torque_constant_scale=1.3",
            "physics.back_emf_scale=0.8",
        ],
        "p",
    );
    let b = robot("ballbot");
    let base = scenario(b.as_ref(), &["duration=14", "model=\"drives\""]);
    let settings = Settings {
        keys: vec![
            "physics.torque_constant_scale".into(),
            "physics.back_emf_scale".into(),
        ],
        against: Role::Model("model"),
        ..Default::default()
    };
    let fit_of = |log: &Path, noise: Option<(f64, u64)>| {
        let r = b
            .identify(&base, log, &settings, noise, &mut |_| {})
            .unwrap()
            .0;
        print(&r);
        assert!(r.parameters.iter().all(|p| p.identifiable), "{r:?}");
        r
    };
    // Without added noise the log's noise level is the integrator's (~1e-7 rad): the keys'
    // covariance then lies far below any absolute cut-off, and they must still be reported
    // as identified.
    fit_of(&nominal, None);
    let (n, p) = (
        fit_of(&nominal, Some((1e-3, 1))),
        fit_of(&perturbed, Some((1e-3, 1))),
    );
    for (k, truth) in [(0, 1.3), (1, 0.8)] {
        let effective = n.parameters[k].fitted;
        assert!((effective - 1.0).abs() < 0.05, "nominal {effective}");
        let ratio = p.parameters[k].fitted / effective;
        assert!(
            (ratio / truth - 1.0).abs() < 0.02,
            "{}: {ratio} against {truth}",
            n.parameters[k].key
        );
    }
    // The calibrated model predicts the held-out part of the perturbed log better.
    let ball_vx = p.holdout.iter().find(|s| s.signal == "ball_vx").unwrap();
    assert!(
        ball_vx.rmse_after < ball_vx.rmse_before / 2.0,
        "{ball_vx:?}"
    );
}

#[test]
fn a_parquet_log_fits_exactly_as_its_csv() {
    // The same run written both ways (`run --csv` and `--parquet`): the tables hold the same
    // f64s (the CSV prints each in its shortest round-trip form), so the two fits, under the
    // same noise seed, must agree bit for bit.
    let dir = tempfile::tempdir().unwrap();
    let csv = make_log(dir.path(), "particle", &["physics.mass_scale=2"], "p");
    let parquet = dir.path().join("p.parquet");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_twinlab"))
        .args([
            "run",
            "particle",
            "--set",
            "physics.mass_scale=2",
            "--parquet",
        ])
        .arg(&parquet)
        .arg("--out")
        .arg(dir.path().join("q.rrd"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let p = robot("particle");
    let base = p.default_scenario();
    let keys = ["physics.mass_scale"];
    let (a, b) = (
        fit(p.as_ref(), &base, &csv, &keys, 5e-4, 3, 0.3),
        fit(p.as_ref(), &base, &parquet, &keys, 5e-4, 3, 0.3),
    );
    print(&b);
    assert_eq!(
        a.parameters[0].fitted.to_bits(),
        b.parameters[0].fitted.to_bits()
    );
    assert_eq!(a.parameters[0].interval, b.parameters[0].interval);
    let truth = 2.0;
    let k = &b.parameters[0];
    assert!(k.interval[0] <= truth && truth <= k.interval[1], "{k:?}");
}

#[test]
fn the_particle_fit_recovers_its_mass_and_the_slider_friction_it_did_not_have() {
    let dir = tempfile::tempdir().unwrap();
    let log = make_log(
        dir.path(),
        "particle",
        &["physics.mass_scale=2", "physics.damping=0.5"],
        "p",
    );
    let p = robot("particle");
    let base = p.default_scenario();
    let r = fit(
        p.as_ref(),
        &base,
        &log,
        &["physics.mass_scale", "physics.damping"],
        5e-4,
        1,
        0.3,
    );
    print(&r);
    for (k, truth) in r.parameters.iter().zip([2.0, 0.5]) {
        assert!(k.identifiable, "{}", k.key);
        assert!(
            k.interval[0] <= truth && truth <= k.interval[1],
            "{}: {truth} outside",
            k.key
        );
    }
}

#[test]
fn the_vehicle_fit_recovers_friction_and_mass_from_a_skid_pad_log() {
    // The skid pad: 3 m/s on the 0.4 rad lock asks for a lateral acceleration of
    // 3² tan 0.4 / 0.4 m ≈ 9.5 m/s², beyond the grip of μ = 0.6 (5.9 m/s²), so the tyres
    // slide and the friction sets the path; the ramp to speed, with the drive torque
    // limited, sets the mass. The fit replays the car from rest at the log's start as one
    // segment (its contact depths are engine state no log holds).
    let dir = tempfile::tempdir().unwrap();
    let pad = ["speed=3", "steer=0.4", "duration=4"];
    let perturbed = [
        &pad[..],
        &["friction=0.6", "physics.chassis_mass_scale=1.5"],
    ]
    .concat();
    let log = make_log(dir.path(), "vehicle", &perturbed, "p");
    let v = robot("vehicle");
    let base = scenario(v.as_ref(), &pad);
    let keys = ["friction", "physics.chassis_mass_scale"];
    let r = fit(v.as_ref(), &base, &log, &keys, 1e-3, 1, 0.3);
    print(&r);
    assert_eq!(
        r.segments,
        [1, 1],
        "one replay from rest, its continuation held out"
    );
    for (p, truth) in r.parameters.iter().zip([0.6, 1.5]) {
        assert!(p.identifiable, "{p:?}");
        assert!(
            p.interval[0] <= truth && truth <= p.interval[1],
            "{}: {} ({:?}) against {truth}",
            p.key,
            p.fitted,
            p.interval
        );
    }
    // The floor was measured and is part of the intervals.
    let floor = r
        .engine_floor
        .as_ref()
        .expect("a replay from rest has a floor");
    assert_eq!(floor.std_error.len(), 2);
    assert!(floor.spread.iter().all(|(_, s)| s.is_finite() && *s >= 0.0));
    // The calibrated car predicts the held-out continuation at least three times better.
    for s in &r.holdout {
        assert!(s.rmse_after <= s.rmse_before / 3.0, "{s:?}");
    }
}
