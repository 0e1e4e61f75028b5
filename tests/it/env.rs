//! The environments: every robot's every plant steps; a seeded reset repeats; the vector
//! environment equals single ones; the physics environment is the lab's physics plant.

use twinlab::lab::env::{Env, EnvError, VectorEnv};
use twinlab::lab::scenario::apply_override_value;
use twinlab::lab::LinearizationSource;
use twinlab::lab::Robot as _;
use twinlab::robots::registry::{builtin, robot};

/// An action inside the limits that keeps a plant near where it starts: zero, except the
/// quadrotor's hover thrust.
fn neutral(env: &dyn Env) -> Vec<f64> {
    let spec = env.spec();
    spec.inputs
        .iter()
        .zip(&spec.rules.u_ref)
        .map(|(_, u0)| *u0)
        .collect()
}

#[test]
fn every_plant_of_every_robot_steps() {
    let registry = builtin();
    for lab in registry.robots() {
        let scenario = lab.default_scenario();
        let plants = lab
            .make_env(&scenario, "physics", "plant")
            .unwrap()
            .spec()
            .plants
            .clone();
        assert!(
            plants.len() >= 2,
            "{}: physics and a model at least",
            lab.name()
        );
        for plant in &plants {
            let mut env = lab.make_env(&scenario, plant, "plant").unwrap();
            env.reset(Some(3), true).unwrap();
            let spec = env.spec().clone();
            assert_eq!(env.observation().len(), spec.states.len());
            assert_eq!(spec.rules.q.len(), spec.states.len());
            let action = neutral(&*env);
            for _ in 0..5 {
                let out = env.step(&action).unwrap();
                assert!(
                    out.reward.is_finite() && out.reward <= 0.0,
                    "{}/{plant}",
                    lab.name()
                );
                assert!(!out.terminated, "{}/{plant}: {:?}", lab.name(), out.reason);
            }
            assert!(env.observation().iter().all(|v| v.is_finite()));
            assert!((env.time() - 5.0 * spec.control_period).abs() < 1e-12);
            println!(
                "{}/{plant}: {} states, {} inputs, control period {} s, {} steps",
                lab.name(),
                spec.states.len(),
                spec.inputs.len(),
                spec.control_period,
                spec.max_steps
            );
        }
    }
}

#[test]
fn seeded_resets_repeat_bit_for_bit_and_differ_between_seeds() {
    let lab = robot("cartpole").unwrap();
    let scenario = lab.default_scenario();
    let mut a = lab.make_env(&scenario, "physics", "plant").unwrap();
    let mut b = lab.make_env(&scenario, "physics", "plant").unwrap();
    let run = |env: &mut Box<dyn Env + '_>, seed| {
        env.reset(Some(seed), true).unwrap();
        let mut trace = env.observation().to_vec();
        for i in 0..50 {
            env.step(&[(i as f64 * 0.3).sin() * 5.0]).unwrap();
            trace.extend_from_slice(env.observation());
        }
        // An unseeded reset goes on from the seeded generator: it repeats too.
        env.reset(None, true).unwrap();
        trace.extend_from_slice(env.observation());
        trace
    };
    let (ta, tb) = (run(&mut a, 11), run(&mut b, 11));
    assert_eq!(
        ta.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        tb.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_ne!(run(&mut a, 12)[..4], ta[..4], "another seed, another start");
    // Without `random` the episode starts where the scenario does, whatever the seed.
    a.reset(Some(99), false).unwrap();
    let theta0 = scenario["initial"]["theta"].as_float().unwrap();
    // The engine keeps f32 positions: 1e-7 rad is its rounding of the initial angle.
    assert!(
        (a.observation()[1] - theta0).abs() < 1e-7,
        "{:?}",
        a.observation()
    );
    assert_eq!(
        [a.observation()[0], a.observation()[2], a.observation()[3]],
        [0.0; 3]
    );
}

#[test]
fn vector_env_equals_single_envs_through_autoresets() {
    let lab = robot("cartpole").unwrap();
    // A short episode, so that every environment ends and is reset at least once.
    let scenario = apply_override_value(&lab.default_scenario(), "duration=0.3").unwrap();
    let n = 5;
    let make = || lab.make_env(&scenario, "physics", "plant").unwrap();
    let mut vector = VectorEnv::new((0..n).map(|_| make()).collect(), true).unwrap();
    // The same on one thread, stepped in the calling thread.
    let mut sequential = VectorEnv::new((0..n).map(|_| make()).collect(), true)
        .unwrap()
        .with_threads(1)
        .unwrap();
    sequential.reset(Some(40)).unwrap();
    let mut singles: Vec<_> = (0..n).map(|_| make()).collect();
    vector.reset(Some(40)).unwrap();
    for (i, e) in singles.iter_mut().enumerate() {
        e.reset(Some(40 + i as u64), true).unwrap();
    }
    let mut done = vec![false; n];
    let mut resets = 0;
    for step in 0..100 {
        let actions: Vec<f64> = (0..n)
            .map(|i| ((step * (i + 1)) as f64 * 0.1).cos() * 8.0)
            .collect();
        vector.step(&actions).unwrap();
        sequential.step(&actions).unwrap();
        assert_eq!(vector.observations, sequential.observations);
        assert_eq!(vector.rewards, sequential.rewards);
        for (i, e) in singles.iter_mut().enumerate() {
            let (reward, term, trunc) = if done[i] {
                e.reset(None, true).unwrap();
                done[i] = false;
                resets += 1;
                (0.0, false, false)
            } else {
                let out = e.step(&actions[i..i + 1]).unwrap();
                done[i] = out.terminated || out.truncated;
                (out.reward, out.terminated, out.truncated)
            };
            assert_eq!(
                vector.rewards[i].to_bits(),
                reward.to_bits(),
                "env {i} step {step}"
            );
            assert_eq!((vector.terminated[i], vector.truncated[i]), (term, trunc));
            assert_eq!(&vector.observations[4 * i..4 * i + 4], e.observation());
        }
    }
    assert!(resets >= n, "every environment was reset ({resets} resets)");
}

#[test]
fn physics_env_under_the_lqr_is_the_lab_run_physics() {
    // Two paths to the same closed loop: the lab's own run (its controller, its loop) and
    // the environment stepped with u = −K x from `linearize`'s gain, saturated as the lab
    // does. They must agree to rounding: the gain is the same matrix, only the order of the
    // products in K x may differ (1e-9 leaves ~6 orders of magnitude for that).
    let lab = robot("cartpole").unwrap();
    let scenario = apply_override_value(&lab.default_scenario(), "duration=2").unwrap();
    let k = lab
        .linearize(&scenario, LinearizationSource::Analytic)
        .unwrap()
        .k
        .unwrap();
    let run = lab.run(&scenario, None).unwrap();
    let column = |name: &str| {
        run.series
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("no column {name}"))
            .values
            .clone()
    };
    let theta = column("physics.pole_angle");
    let mut env = lab.make_env(&scenario, "physics", "plant").unwrap();
    let limit = env.spec().action_limits[0];
    let mut worst: f64 = 0.0;
    for theta_run in theta.iter().take(theta.len() - 1) {
        let x = env.observation().to_vec();
        worst = worst.max((x[1] - theta_run).abs());
        let u: f64 = -k[0].iter().zip(&x).map(|(k, x)| k * x).sum::<f64>();
        env.step(&[u.clamp(-limit, limit)]).unwrap();
    }
    println!("largest pole-angle gap between env and lab run: {worst:.3e} rad");
    assert!(worst < 1e-9, "{worst}");
    assert!(
        env.observation()[1].abs() < 0.01,
        "the LQR balanced the pole"
    );
}

#[test]
fn failures_end_episodes_and_bad_actions_are_refused() {
    let lab = robot("cartpole").unwrap();
    let mut env = lab
        .make_env(&lab.default_scenario(), "physics", "plant")
        .unwrap();
    // Full force one way: the pole falls (or the cart reaches the rail's end) well inside
    // the episode, which ends as terminated with the reason.
    let mut reason = None;
    for _ in 0..env.spec().max_steps {
        let out = env.step(&[10.0]).unwrap();
        if out.terminated {
            reason = out.reason;
            break;
        }
    }
    let reason = reason.expect("terminated");
    assert!(
        reason.contains("pole fell") || reason.contains("rail"),
        "{reason}"
    );
    assert!(matches!(env.step(&[0.0]), Err(EnvError::Ended { .. })));
    env.reset(None, false).unwrap();
    for (action, says) in [
        (vec![f64::NAN], "force = NaN is not a finite number"),
        (vec![10.5], "force = 10.5 N is outside [-10, 10]"),
        (vec![0.0, 0.0], "expected 1 values (force), got 2"),
    ] {
        let e = env.step(&action).unwrap_err().to_string();
        assert!(e.contains(says), "{e}");
    }
    let e = lab
        .make_env(&lab.default_scenario(), "nope", "plant")
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("`physics`, `model`, `linear`"),
        "{e}"
    );
}

#[test]
fn the_quadrotor_flies_commanded_body_rates_through_its_rate_level() {
    // The rate level is the cascade's body-rate LQR and mixer on the physics: commanded
    // rates are measured by the engine. At hover thrust with zero rates the drone stays
    // near its start (within 5 cm over 1 s; measured 0.5 mm); a 1 rad/s yaw-rate command is
    // tracked within 5% after 1 s (measured 1.1% short: the yaw torque comes from the rotors'
    // drag moments, the weakest axis; 5% leaves room for the motors' lag).
    let lab = robot("quadrotor").unwrap();
    let scenario = lab.default_scenario();
    let mut env = lab.make_env(&scenario, "physics", "rates").unwrap();
    let spec = env.spec().clone();
    assert_eq!(spec.actions, ["plant", "rates"]);
    assert_eq!(spec.inputs[0].name, "collective");
    let hover = spec.rules.u_ref[0];
    let start = env.observation()[..3].to_vec();
    for _ in 0..200 {
        env.step(&[hover, 0.0, 0.0, 0.0]).unwrap();
    }
    let drift: f64 = (0..3)
        .map(|i| (env.observation()[i] - start[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    println!("hover at the rate level, 1 s: drift {drift:.4} m");
    assert!(drift < 0.05, "{drift}");
    for _ in 0..200 {
        env.step(&[hover, 0.0, 0.0, 1.0]).unwrap();
    }
    let wz = env.observation()[12];
    println!("yaw rate after 1 s of a 1 rad/s command: {wz:.4} rad/s");
    assert!((wz - 1.0).abs() < 0.05, "{wz}");
    let e = lab
        .make_env(&scenario, "physics", "torques")
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("action `torques`: this robot has `plant`, `rates`"),
        "{e}"
    );
}

#[test]
fn an_environment_records_its_episodes() {
    // Two episodes of 20 and 10 steps: the robot's links, every state and action and the
    // reward are in the file, with one row per logged step (the first observation of each
    // episode included), read back by an independent decoder.
    let lab = robot("cartpole").unwrap();
    let mut env = lab
        .make_env(&lab.default_scenario(), "physics", "plant")
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("env.rrd");
    let mut rec = twinlab::lab::env::EnvRecorder::create(&*env, &path).unwrap();
    for steps in [20, 10] {
        for _ in 0..steps {
            let out = env.step(&[1.0]).unwrap();
            rec.step(&*env, &[1.0], &out).unwrap();
        }
        env.reset(None, false).unwrap();
        rec.reset(&*env).unwrap();
    }
    rec.finish().unwrap();
    let contents = twinlab::record::read_back(&path).unwrap();
    assert!(contents.has_blueprint);
    let rows = |p: &str| contents.rows.get(&format!("/{p}")).copied().unwrap_or(0);
    // 1 initial + 20 + reset + 10 + reset observations; 30 actions and rewards.
    assert_eq!(rows("state/pole_angle"), 33, "{:?}", contents.rows.keys());
    assert_eq!(rows("action/force"), 30);
    assert_eq!(rows("reward"), 30);
    assert_eq!(rows("world/physics/pole"), 33);
}

#[test]
fn the_ballbot_voltage_level_replays_its_speed_loop_bit_for_bit() {
    // Two computations of the same motion: the physics under its own speed loops (zero
    // wheel-speed references, the LQ off) and the environment at the `voltages` level fed,
    // step by step, the voltages those loops chose. The motors then see the same terminal
    // voltage and the engine the same torques, so the states agree to the bit.
    use twinlab::lab::twin::Plant;
    use twinlab::robots::ballbot::{BallbotExperiment, BallbotScenario};
    let exp = BallbotExperiment::build(BallbotScenario::default()).unwrap();
    let mut loops = exp.physics().unwrap();
    let lab = robot("ballbot").unwrap();
    let mut env = lab
        .make_env(&lab.default_scenario(), "physics", "voltages")
        .unwrap();
    assert_eq!(env.spec().action_limits, [12.0; 3]);
    let zero = nalgebra::DVector::zeros(5);
    for step in 0..400 {
        loops.set_input(&zero);
        loops.step();
        let volts: Vec<f64> = loops.telemetry()[..3].iter().map(|(_, v)| *v).collect();
        env.step(&volts).unwrap();
        let (a, b) = (loops.state(), env.observation());
        assert!(
            a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "step {step}: {a:?} vs {b:?}"
        );
    }
    let e = lab
        .make_env(&lab.default_scenario(), "model", "voltages")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("the `model` plant has none to drive"), "{e}");
}

/// The reward weights as docs/python.md documents them, written out here by state name
/// (not read from the environment's rules): `(state, weight)` pairs of Q's non-zero
/// diagonal, R's diagonal, and the reference state as `(state, value)` pairs (zero
/// elsewhere).
type Documented = (Vec<(&'static str, f64)>, Vec<f64>, Vec<(&'static str, f64)>);

fn documented(robot: &str) -> Documented {
    match robot {
        "cartpole" => (
            vec![
                ("cart_position", 10.0),
                ("pole_angle", 100.0),
                ("cart_velocity", 1.0),
                ("pole_rate", 1.0),
            ],
            vec![1.0],
            vec![],
        ),
        // At `target`, 1 m by default.
        "particle" => (
            vec![("position", 1.0), ("velocity", 0.1)],
            vec![0.01],
            vec![("position", 1.0)],
        ),
        "vehicle" => (
            vec![("x", 1.0), ("y", 1.0), ("heading", 1.0)],
            vec![0.0, 0.0],
            vec![],
        ),
        "quadrotor" => (
            [
                ("px", 1.0),
                ("py", 1.0),
                ("pz", 1.0),
                ("vx", 0.1),
                ("vy", 0.1),
                ("vz", 0.1),
            ]
            .into_iter()
            .chain([
                ("qx", 1.0),
                ("qy", 1.0),
                ("qz", 1.0),
                ("wx", 0.01),
                ("wy", 0.01),
                ("wz", 0.01),
            ])
            .collect(),
            vec![0.01; 4],
            vec![("qw", 1.0)],
        ),
        "ballbot" => (
            vec![
                ("lean_x", 250.0),
                ("lean_x_rate", 1.0),
                ("ball_x", 50.0),
                ("ball_vx", 1.0),
                ("lean_y", 250.0),
                ("lean_y_rate", 1.0),
                ("ball_y", 50.0),
                ("ball_vy", 1.0),
            ],
            vec![0.0; 5],
            vec![],
        ),
        other => panic!("no documented reward for {other}"),
    }
}

/// Every robot's reward, after random resets and a held action, is −[(x − x_ref)ᵀ Q (x −
/// x_ref) + (u − u_ref)ᵀ R (u − u_ref)] computed here from the documented weights: a
/// weight wrong by any factor, or a sign, fails it. The quadrotor's reference is where the
/// mission starts (its first observation after a plain reset) and its hover thrust
/// m g / 4 from the body's mass.
#[test]
fn every_reward_is_the_documented_stage_cost() {
    let registry = builtin();
    for lab in registry.robots() {
        let name = lab.name();
        let (q, r, reference) = documented(name);
        let mut env = lab
            .make_env(&lab.default_scenario(), "physics", "plant")
            .unwrap();
        let spec = env.spec().clone();
        let index = |s: &str| {
            spec.states
                .iter()
                .position(|x| x.name == s)
                .unwrap_or_else(|| panic!("{name}: no state {s}"))
        };
        let mut x_ref = vec![0.0; spec.states.len()];
        for (s, v) in &reference {
            x_ref[index(s)] = *v;
        }
        let mut u_ref = vec![0.0; spec.inputs.len()];
        if name == "quadrotor" {
            let exp =
                twinlab::robots::quadrotor::QuadrotorExperiment::build(Default::default()).unwrap();
            let start = exp.mission.sample(0.0).p;
            x_ref[..3].copy_from_slice(start.as_slice());
            u_ref = vec![exp.body.mass * 9.81 / 4.0; 4];
        }
        for seed in [1, 2] {
            env.reset(Some(seed), true).unwrap();
            // Inside the limits (the ballbot's are unbounded), away from the reference
            // input on every axis.
            let action: Vec<f64> = u_ref
                .iter()
                .zip(&spec.action_limits)
                .map(|(u0, lim)| u0 + 0.1 * lim.min(1.0))
                .collect();
            // Twenty control periods, so that every robot (the vehicle starts at rest at
            // its reference) is away from its reference state too.
            for _ in 0..19 {
                if env.step(&action).unwrap().terminated {
                    break;
                }
            }
            let out = env.step(&action).unwrap();
            let x = env.observation();
            let mut cost = 0.0;
            for (s, w) in &q {
                let i = index(s);
                cost += w * (x[i] - x_ref[i]).powi(2);
            }
            for ((u, u0), w) in action.iter().zip(&u_ref).zip(&r) {
                cost += w * (u - u0).powi(2);
            }
            println!(
                "{name}, seed {seed}: reward {:.6e}, documented cost {cost:.6e}",
                out.reward
            );
            // The same sums in another order: equal to round-off.
            assert!(
                (out.reward + cost).abs() <= 1e-12 * (1.0 + cost),
                "{name}: reward {} vs −{cost}",
                out.reward
            );
        }
    }
}
