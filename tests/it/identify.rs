//! `identify` on synthetic logs: a physics with known perturbed parameters is run, white
//! noise is added to its logged states, and the fit has to find the perturbation, with
//! honest intervals, and say what a log cannot identify.
//!
//! The two computations are independent in what matters: the log comes from `twinlab run`
//! (the closed loop, the controller on the nominal design), the fit replays the plant
//! open-loop on the log's inputs from fitted start states; only the physics' parameters are
//! shared, and those are what is unknown to the fit.

use crate::common::twinlab;
use std::path::{Path, PathBuf};
use twinlab::lab::identify::{Parameter, Report, Settings};
use twinlab::lab::twin::Role;
use twinlab::lab::LabRobot;

fn robot(name: &str) -> Box<dyn LabRobot> {
    twinlab::robots::registry::builtin().take(name).unwrap()
}

/// A fit of a synthetic log: the log a robot's `run` makes with `shared` and `truth` set,
/// fitted from the scenario with `shared` alone (never the perturbation).
#[derive(Clone, Copy)]
struct Case {
    robot: &'static str,
    /// Keys set in both the log's run and the fit's scenario.
    shared: &'static [&'static str],
    /// Keys set in the log's run only: what the fit is to find.
    truth: &'static [&'static str],
    /// Keys set in the fit's scenario only (which model it replays, say).
    fit_sets: &'static [&'static str],
    /// The keys fitted.
    keys: &'static [&'static str],
    /// The plant replayed.
    against: Role,
    /// The share of the log held out.
    holdout: f64,
    /// The part of the log kept, `[from, to)` in seconds (none: all of it).
    window: Option<[f64; 2]>,
}

impl Case {
    const fn new(robot: &'static str, keys: &'static [&'static str]) -> Self {
        Self {
            robot,
            shared: &[],
            truth: &[],
            fit_sets: &[],
            keys,
            against: Role::Physics,
            holdout: 0.3,
            window: None,
        }
    }

    /// `twinlab run <robot> --csv`, with the window cut out if asked: the log, in `dir`.
    fn log(&self, dir: &Path, name: &str) -> PathBuf {
        let csv = dir.join(format!("{name}.csv"));
        let sets = self.shared.iter().chain(self.truth);
        twinlab(["run", self.robot, "--csv"])
            .arg(&csv)
            .arg("--out")
            .arg(dir.join(format!("{name}.rrd")))
            .args(sets.flat_map(|s| ["--set", s]))
            .ok();
        let Some([from, to]) = self.window else {
            return csv;
        };
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        let mut kept = vec![lines.next().unwrap().to_string()];
        for l in lines {
            let t: f64 = l.split(',').next().unwrap().parse().unwrap();
            if (from..to).contains(&t) {
                kept.push(l.to_string());
            }
        }
        let window = dir.join(format!("{name}_window.csv"));
        std::fs::write(&window, kept.join("\n") + "\n").unwrap();
        window
    }

    /// The fit's scenario: the default with `shared` and `fit_sets` set.
    fn scenario(&self, lab: &dyn LabRobot) -> toml::Value {
        let mut v = lab.default_scenario();
        for s in self.shared.iter().chain(self.fit_sets) {
            v = twinlab::lab::scenario::apply_override_value(&v, s).unwrap();
        }
        v
    }

    /// The fit of `log` from `scenario` (white noise `(sigma, seed)` added first).
    fn fit_from(&self, scenario: &toml::Value, log: &Path, noise: Option<(f64, u64)>) -> Report {
        let settings = Settings {
            keys: self.keys.iter().map(|k| k.to_string()).collect(),
            against: self.against,
            holdout: self.holdout,
            ..Default::default()
        };
        robot(self.robot)
            .identify(scenario, log, &settings, noise, &mut |_| {})
            .unwrap()
            .0
    }

    /// The fit of `log` from the case's scenario.
    fn fit(&self, log: &Path, noise: Option<(f64, u64)>) -> Report {
        self.fit_from(&self.scenario(robot(self.robot).as_ref()), log, noise)
    }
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

/// Whether `p`'s interval holds `truth`.
fn covers(p: &Parameter, truth: f64) -> bool {
    p.interval[0] <= truth && truth <= p.interval[1]
}

/// Asserts that every key is identifiable and its interval holds its truth.
fn assert_recovered(report: &Report, truths: &[f64]) {
    for (p, truth) in report.parameters.iter().zip(truths) {
        assert!(p.identifiable, "{p:?}");
        assert!(
            covers(p, *truth),
            "{}: {truth} outside {:?}",
            p.key,
            p.interval
        );
    }
}

/// How many of `seeds` noise seeds give intervals that hold each key's truth (`check` sees
/// every report first).
fn coverage(
    case: &Case,
    log: &Path,
    sigma: f64,
    seeds: std::ops::Range<u64>,
    truths: &[f64],
    check: impl Fn(&Report),
) -> Vec<usize> {
    let lab = robot(case.robot);
    let scenario = case.scenario(lab.as_ref());
    let mut covered = vec![0; truths.len()];
    for seed in seeds {
        let r = case.fit_from(&scenario, log, Some((sigma, seed)));
        check(&r);
        for (c, (p, t)) in covered.iter_mut().zip(r.parameters.iter().zip(truths)) {
            *c += usize::from(covers(p, *t));
        }
    }
    covered
}

const POLE: [&str; 2] = ["physics.pole_mass_scale", "physics.pole_length_scale"];

const CARTPOLE: Case = Case {
    shared: &["excitation.amplitude=3", "duration=20"],
    truth: &[
        "physics.pole_mass_scale=1.25",
        "physics.pole_length_scale=0.9",
    ],
    ..Case::new("cartpole", &POLE)
};

#[test]
fn the_cartpole_fit_recovers_the_perturbed_pole_and_the_held_out_error_falls_below_a_third() {
    let dir = tempfile::tempdir().unwrap();
    let r = CARTPOLE.fit(&CARTPOLE.log(dir.path(), "cp"), Some((1e-3, 1)));
    print(&r);
    assert_recovered(&r, &[1.25, 0.9]);
    // Held out: every signal the wrong pole shows in (before the fit its error is more than
    // three times the 1 mm / 1 mrad noise) is predicted at least three times better. A
    // signal already at the noise floor cannot improve by three.
    let shown: Vec<_> = r.holdout.iter().filter(|s| s.rmse_before > 3e-3).collect();
    for s in &shown {
        assert!(s.rmse_after <= s.rmse_before / 3.0, "{s:?}");
    }
    assert!(
        shown.len() >= 2,
        "the perturbation shows in {} signals",
        shown.len()
    );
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
    let case = Case {
        shared: &["excitation.amplitude=3", "duration=4"],
        holdout: 0.0,
        ..CARTPOLE
    };
    let log = case.log(dir.path(), "cov");
    let truth = [1.25, 0.9];
    let narrow = |r: &Report| {
        for (p, t) in r.parameters.iter().zip(truth) {
            assert!(
                p.interval[1] - p.interval[0] < 0.1 * t,
                "{}: too wide",
                p.key
            );
        }
    };
    let covered = coverage(&case, &log, 2e-3, 1000..1040, &truth, narrow);
    println!("cart-pole coverage over 40 seeds: {covered:?}");
    for (c, k) in covered.iter().zip(POLE) {
        assert!(*c >= 34, "{k}: {c} of 40");
    }
}

/// The quadrotor's default figure-eight from 6 s to 9 s (take-off and landing left out).
const FIGURE_EIGHT: Case = Case {
    holdout: 0.0,
    window: Some([6.0, 9.0]),
    ..Case::new("quadrotor", &[])
};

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
    let case = Case {
        truth: &[
            "physics.drag_scale=[1.5, 1.5, 1.0]",
            "physics.thrust_scale=0.95",
            "physics.kh_scale=2",
        ],
        keys: &[
            "physics.drag_scale[0]",
            "physics.drag_scale[1]",
            "physics.thrust_scale",
            "physics.kh_scale",
        ],
        ..FIGURE_EIGHT
    };
    let r = case.fit(&case.log(dir.path(), "q"), Some((2e-3, 7)));
    print(&r);
    let truths = [(1.5, 0.03), (1.5, 0.03), (0.95, 0.015), (2.0, 0.05)];
    for (p, (truth, tol)) in r.parameters.iter().zip(truths) {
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
        assert!(covers(p, truth), "{p:?}");
    }
}

/// The quadrotor's drag, motor time constant and thrust, each perturbed, recovered from a
/// slice of the figure-eight over 40 noise seeds: every key identifiable each time, and at
/// least 34 of 40 intervals holding the truth (for a correct method P(X ≤ 33) = 4.8%, so
/// the bound is the 85% asked of it; the seeds are fixed, so the test is deterministic).
#[test]
fn the_quadrotor_fit_recovers_drag_motor_lag_and_thrust_and_its_intervals_cover() {
    let dir = tempfile::tempdir().unwrap();
    let case = Case {
        truth: &[
            "physics.drag_scale=[1.5, 1.5, 1.0]",
            "physics.time_constant_scale=1.3",
            "physics.thrust_scale=0.95",
        ],
        keys: &[
            "physics.drag_scale[0]",
            "physics.drag_scale[1]",
            "physics.time_constant_scale",
            "physics.thrust_scale",
        ],
        ..FIGURE_EIGHT
    };
    let log = case.log(dir.path(), "q");
    let truth = [1.5, 1.5, 1.3, 0.95];
    let identified = |r: &Report| assert!(r.parameters.iter().all(|p| p.identifiable), "{r:?}");
    let covered = coverage(&case, &log, 2e-3, 2000..2040, &truth, identified);
    println!("quadrotor coverage over 40 seeds: {covered:?}");
    for (c, k) in covered.iter().zip(case.keys) {
        assert!(*c >= 34, "{k}: {c} of 40");
    }
}

/// Rotor drag from a hover: the body hardly moves sideways, so the log cannot tell the
/// horizontal drag coefficients, and the report says so instead of giving numbers; the
/// thrust, which the hover does excite, is identified beside them.
#[test]
fn a_hover_log_reports_horizontal_drag_as_not_identifiable() {
    let dir = tempfile::tempdir().unwrap();
    let case = Case {
        shared: &["mission=\"hover\"", "duration=8"],
        truth: &["physics.drag_scale=[1.5, 1.5, 1.0]"],
        keys: &[
            "physics.drag_scale[0]",
            "physics.drag_scale[1]",
            "physics.thrust_scale",
        ],
        ..Case::new("quadrotor", &[])
    };
    let r = case.fit(&case.log(dir.path(), "hover"), Some((2e-3, 5)));
    print(&r);
    for p in &r.parameters[..2] {
        assert!(!p.identifiable, "{} identified from a hover", p.key);
        let reason = p.reason.as_deref().unwrap();
        assert!(
            reason.contains("not identifiable from this log"),
            "{reason}"
        );
    }
    assert!(r.parameters[2].identifiable);
}

#[test]
fn the_cartpole_model_fit_gives_the_effective_parameters_of_the_simplification() {
    // The analytic model against the nominal physics: the simplification is exact for an
    // ideal cart-pole, so the effective scales must come out at 1 within their intervals
    // (the nonlinear model follows Rapier's cart-pole within 2.7e-4 rad, the validation).
    let dir = tempfile::tempdir().unwrap();
    let case = Case {
        shared: &["excitation.amplitude=3", "duration=10"],
        against: Role::Model("model"),
        ..Case::new("cartpole", &POLE)
    };
    let r = case.fit(&case.log(dir.path(), "m"), Some((1e-3, 3)));
    print(&r);
    for p in &r.parameters {
        assert!(p.identifiable);
        assert!((p.fitted - 1.0).abs() < 0.02, "{}: {}", p.key, p.fitted);
    }
}

/// The ballbot's planar model (the commanded-acceleration pivot of length L, the LQ design's
/// simplification) against the physics: a point mass on a pivot has one length to fit, and
/// it comes out as the body's pendulum length. A rigid body of mass m and inertia I about
/// its centre of mass, L above a pivot accelerated by a, leans by
/// `θ̈ = m L (g sin θ + a cos θ) / (I + m L²)`; the point-mass pivot of length c·L (the
/// `physics.body_com_scale` c) matches it for `c = 1 + I / (m L²)`, computed here from the
/// URDF's composite inertia. The fitted c must come within 15% of it: the rest is what the
/// physics adds beyond a rigid pivot (the drives' lag between the commanded and the actual
/// ball acceleration, the wheels and rollers). The model reads the body's mass only through
/// the same length (the composite centre of mass of the body, wheels and rollers), so a fit
/// of the mass and the height together identifies neither, and says that they move together.
#[test]
fn the_ballbot_planar_model_fit_gives_the_body_pendulum_length() {
    let dir = tempfile::tempdir().unwrap();
    let com = Case {
        shared: &["duration=14"],
        fit_sets: &["model=\"commanded\""],
        against: Role::Model("model"),
        ..Case::new("ballbot", &["physics.body_com_scale"])
    };
    let log = com.log(dir.path(), "b");
    let r = com.fit(&log, None);
    print(&r);
    let urdf =
        twinlab::sim::UrdfModel::load(twinlab::sim::assets::builtin("ballbot.urdf")).unwrap();
    let planar = twinlab::robots::ballbot::experiment::planar_from_urdf(&urdf, 9.81).unwrap();
    let inertia = twinlab::robots::ballbot::inertia::body_inertia(&urdf).unwrap();
    let (m, l) = (planar.body_mass, planar.length);
    let pendulum = 1.0 + inertia[(1, 1)] / (m * l * l);
    println!("rigid-pivot prediction: body_com_scale = 1 + I/(m L²) = {pendulum:.4} (m {m:.3} kg, L {l:.4} m, I {:.4} kg·m²)", inertia[(1, 1)]);
    let c = &r.parameters[0];
    assert!(c.identifiable, "{c:?}");
    assert!(
        (c.fitted / pendulum - 1.0).abs() < 0.15,
        "{} against {pendulum}",
        c.fitted
    );
    let both = Case {
        keys: &["physics.body_mass_scale", "physics.body_com_scale"],
        ..com
    };
    let r = both.fit(&log, None);
    print(&r);
    for p in &r.parameters {
        assert!(!p.identifiable, "{p:?}");
        let reason = p.reason.as_deref().unwrap();
        assert!(
            reason.contains("the log fixes a combination of the two"),
            "{p:?}"
        );
    }
    assert!(r.correlation[0][1] < -0.999, "{:?}", r.correlation);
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
    let nominal = Case {
        shared: &["duration=14"],
        fit_sets: &["model=\"drives\""],
        keys: &["physics.torque_constant_scale", "physics.back_emf_scale"],
        against: Role::Model("model"),
        ..Case::new("ballbot", &[])
    };
    let perturbed = Case {
        truth: &[
            "physics.torque_constant_scale=1.3",
            "physics.back_emf_scale=0.8",
        ],
        ..nominal
    };
    let (nominal_log, perturbed_log) =
        (nominal.log(dir.path(), "n"), perturbed.log(dir.path(), "p"));
    let scenario = nominal.scenario(robot("ballbot").as_ref());
    let fit_of = |log: &Path, noise: Option<(f64, u64)>| {
        let r = nominal.fit_from(&scenario, log, noise);
        print(&r);
        assert!(r.parameters.iter().all(|p| p.identifiable), "{r:?}");
        r
    };
    // Without added noise the log's noise level is the integrator's (~1e-7 rad): the keys'
    // covariance then lies far below any absolute cut-off, and they must still be reported
    // as identified.
    fit_of(&nominal_log, None);
    let (n, p) = (
        fit_of(&nominal_log, Some((1e-3, 1))),
        fit_of(&perturbed_log, Some((1e-3, 1))),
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

const PARTICLE: Case = Case {
    truth: &["physics.mass_scale=2"],
    ..Case::new("particle", &["physics.mass_scale"])
};

#[test]
fn a_parquet_log_fits_exactly_as_its_csv() {
    // The same run written both ways (`run --csv` and `--parquet`): the tables hold the same
    // f64s (the CSV prints each in its shortest round-trip form), so the two fits, under the
    // same noise seed, must agree bit for bit.
    let dir = tempfile::tempdir().unwrap();
    let csv = PARTICLE.log(dir.path(), "p");
    let parquet = dir.path().join("p.parquet");
    twinlab([
        "run",
        "particle",
        "--set",
        "physics.mass_scale=2",
        "--parquet",
    ])
    .arg(&parquet)
    .arg("--out")
    .arg(dir.path().join("q.rrd"))
    .ok();
    let (a, b) = (
        PARTICLE.fit(&csv, Some((5e-4, 3))),
        PARTICLE.fit(&parquet, Some((5e-4, 3))),
    );
    print(&b);
    assert_eq!(
        a.parameters[0].fitted.to_bits(),
        b.parameters[0].fitted.to_bits()
    );
    assert_eq!(a.parameters[0].interval, b.parameters[0].interval);
    assert!(covers(&b.parameters[0], 2.0), "{:?}", b.parameters[0]);
}

#[test]
fn the_particle_fit_recovers_its_mass_and_the_slider_friction_it_did_not_have() {
    let dir = tempfile::tempdir().unwrap();
    let case = Case {
        truth: &["physics.mass_scale=2", "physics.damping=0.5"],
        keys: &["physics.mass_scale", "physics.damping"],
        ..PARTICLE
    };
    let r = case.fit(&case.log(dir.path(), "p"), Some((5e-4, 1)));
    print(&r);
    assert_recovered(&r, &[2.0, 0.5]);
}

#[test]
fn the_vehicle_fit_recovers_friction_and_mass_from_a_skid_pad_log() {
    // The skid pad: 3 m/s on the 0.4 rad lock asks for a lateral acceleration of
    // 3² tan 0.4 / 0.4 m ≈ 9.5 m/s², beyond the grip of μ = 0.6 (5.9 m/s²), so the tyres
    // slide and the friction sets the path; the ramp to speed, with the drive torque
    // limited, sets the mass. The fit replays the car from rest at the log's start as one
    // segment (its contact depths are engine state no log holds).
    let dir = tempfile::tempdir().unwrap();
    let case = Case {
        shared: &["speed=3", "steer=0.4", "duration=4"],
        truth: &["friction=0.6", "physics.chassis_mass_scale=1.5"],
        ..Case::new("vehicle", &["friction", "physics.chassis_mass_scale"])
    };
    let r = case.fit(&case.log(dir.path(), "p"), Some((1e-3, 1)));
    print(&r);
    let replay = r.replay().unwrap();
    assert_eq!(
        replay.segments,
        [1, 1],
        "one replay from rest, its continuation held out"
    );
    assert_recovered(&r, &[0.6, 1.5]);
    // The floor was measured and is part of the intervals.
    let floor = replay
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
