//! Each robot's engine stage (what a second engine needs besides the rigid bodies) against
//! its physics plant, both on Rapier.
//!
//! Two copies of the scenario's physics plant start alike. One steps as `run` steps it
//! (`Plant::step`: its own motors, servos, drag and push inside). The other is only a Rapier
//! world: every physics step the stage reads it ([`EngineReadings::from_world`]), and the
//! stage's commands are applied the way the MJCF export declares its actuators (a joint
//! motor is the joint's effort; a rotor is its thrust along the rotor axis at the rotor and
//! the export's yaw gear) and its wrenches as link wrenches. Each copy has its own instance
//! of the run's controller, fed from its own state: the plant's `state()` for the first,
//! the stage's reading for the second. If the stage's state mapping and its commands are the
//! plant's, the two trajectories are the same.

use nalgebra::{DVector, Vector3};
use twinlab::lab::engine::{EngineCommand, EngineReadings, EngineStage, WrenchPoint};
use twinlab::lab::twin::{Plant, Saturation};
use twinlab::lab::Robot;
use twinlab::sim::mjcf::MjcfActuator;
use twinlab::sim::MultibodyWorld;

/// Rotor actuators `(index, control, gear)` as a force and torque on the body.
type RotorWrench<'a> =
    dyn Fn(&MultibodyWorld, &[(usize, f64, [f64; 6])]) -> (Vector3<f64>, Vector3<f64>) + 'a;

/// Applies a stage's command to a Rapier world as the export declares its actuators, with
/// `rotor` turning each rotor actuator (site, control, gear) into a force and torque.
fn apply(
    world: &mut MultibodyWorld,
    actuators: &[MjcfActuator],
    cmd: &EngineCommand,
    rotors: &RotorWrench<'_>,
) {
    let mut rotor_controls = Vec::new();
    for (k, (a, u)) in actuators.iter().zip(&cmd.controls).enumerate() {
        match a {
            MjcfActuator::JointMotor { joint, .. } => {
                let j = world.joint(joint).expect("the export's joint");
                world.set_effort(&j, *u);
            }
            MjcfActuator::SiteForce { gear, .. } => rotor_controls.push((k, *u, *gear)),
        }
    }
    let (mut force, mut torque) = if rotor_controls.is_empty() {
        (Vector3::zeros(), Vector3::zeros())
    } else {
        rotors(world, &rotor_controls)
    };
    let mut link = None;
    for w in &cmd.wrenches {
        // The quadrotor's world merges the body into its base link, so the subtree's
        // centre of mass is the link's own.
        assert!(matches!(
            w.point,
            WrenchPoint::LinkCentreOfMass | WrenchPoint::SubtreeCentreOfMass
        ));
        force += Vector3::from(w.force);
        torque += Vector3::from(w.torque);
        link = Some(w.link.clone());
    }
    if let Some(link) = link {
        world.set_link_wrench(&link, force.into(), torque.into());
    }
}

/// Runs both copies for `seconds`; returns the largest state difference per component,
/// relative to the component's largest magnitude (at least 1).
fn compare<R: Robot>(
    exp: &R,
    mut plant: Box<dyn Plant>,
    mut engine: MultibodyWorld,
    seconds: f64,
    rotors: &RotorWrench<'_>,
) -> f64 {
    let export = exp.capabilities().export.expect("an export group");
    let actuators = export.mjcf_options().unwrap().actuators;
    let mut stage: Box<dyn EngineStage> = export.engine_stage().unwrap();
    let controller = || exp.twin(false).unwrap().members.swap_remove(0).controller;
    let (mut c1, mut c2) = (controller(), controller());
    let saturation = Saturation(DVector::from_vec(exp.input_limits()));
    let timing = exp.timing();
    let (links, joints) = (stage.links(), stage.joints());
    let ticks = (seconds / timing.control_dt()).round() as usize;
    let mut worst: f64 = 0.0;
    for tick in 0..=ticks {
        let t = tick as f64 * timing.control_dt();
        let x1 = plant.state();
        let x2 = stage.state(&EngineReadings::from_world(&engine, &links, &joints));
        assert_eq!(x1.len(), x2.len());
        for (a, b) in x1.iter().zip(x2.iter()) {
            worst = worst.max((a - b).abs() / a.abs().max(1.0));
        }
        let mut u1 = c1.control(t, &x1);
        let mut u2 = c2.control(t, &x2);
        saturation.apply(&mut u1);
        saturation.apply(&mut u2);
        plant.set_input(&u1);
        stage.set_input(&u2);
        for k in 0..timing.physics_steps_per_control() {
            plant.step();
            let r = EngineReadings::from_world(&engine, &links, &joints);
            let cmd = stage.step(t + k as f64 * timing.dt, &r);
            apply(&mut engine, &actuators, &cmd, rotors);
            engine.step();
        }
    }
    worst
}

fn no_rotors(_: &MultibodyWorld, _: &[(usize, f64, [f64; 6])]) -> (Vector3<f64>, Vector3<f64>) {
    panic!("this robot has no rotor actuators")
}

#[test]
fn the_cartpole_stage_reproduces_the_physics_plant() {
    use twinlab::robots::cartpole::{CartPoleExperiment, CartPoleScenario};
    let exp = CartPoleExperiment::build(CartPoleScenario::default()).unwrap();
    let engine = exp.physics_plant().unwrap().world;
    let gap = compare(
        &exp,
        Box::new(exp.physics_plant().unwrap()),
        engine,
        3.0,
        &no_rotors,
    );
    println!("cart-pole: largest relative state gap over 3 s {gap:.3e}");
    // The same joint readings and the same force on the same engine: nothing may differ.
    assert_eq!(gap, 0.0);
}

#[test]
fn the_vehicle_stage_reproduces_the_physics_plant() {
    use twinlab::robots::vehicle::{PhysicsVehicle, VehicleExperiment, VehicleScenario};
    let exp = VehicleExperiment::build(VehicleScenario::default()).unwrap();
    let new = || PhysicsVehicle::new(exp.urdf.clone(), &exp.scenario, exp.geometry).unwrap();
    let mut engine = new().world;
    // Rapier sums joint efforts on the chassis in the order they were first set; the plant
    // sets the steering before the drive, the export lists the drive first.
    for j in twinlab::robots::vehicle::STEER {
        let dof = engine.joint(j).unwrap();
        engine.set_effort(&dof, 0.0);
    }
    let gap = compare(&exp, Box::new(new()), engine, 4.0, &no_rotors);
    println!("vehicle: largest relative state gap over 4 s {gap:.3e}");
    // Servo and drive torques from the same readings by the same functions: identical.
    assert_eq!(gap, 0.0);
}

#[test]
fn the_ballbot_stage_reproduces_the_physics_plant_through_a_push() {
    use twinlab::robots::ballbot::experiment::BallbotExperiment;
    use twinlab::robots::ballbot::scenario::BallbotScenario;
    let sc = BallbotScenario {
        duration: 2.0,
        path: Vec::new(),
        push: twinlab::robots::ballbot::scenario::Push {
            time: 0.5,
            force: [6.0, -4.0],
            duration: 0.2,
        },
        ..Default::default()
    };
    let exp = BallbotExperiment::build(sc).unwrap();
    let engine = exp.physics().unwrap().world;
    let gap = compare(
        &exp,
        Box::new(exp.physics().unwrap()),
        engine,
        2.0,
        &no_rotors,
    );
    println!("ballbot: largest relative state gap over 2 s with a push {gap:.3e}");
    // Speed loops and motors stepped on the same wheel speeds, the push on the same body.
    assert_eq!(gap, 0.0);
}

#[test]
fn the_quadrotor_stage_reproduces_the_physics_plant_on_the_figure_eight() {
    use twinlab::robots::quadrotor::plants::{BASE, SPIN};
    use twinlab::robots::quadrotor::{QuadrotorExperiment, QuadrotorScenario};
    let sc = QuadrotorScenario {
        latency: 0.01,
        ..Default::default()
    };
    let exp = QuadrotorExperiment::build(sc).unwrap();
    let urdf = exp.physics_urdf.clone();
    let mounts: Vec<Vector3<f64>> = (1..=4)
        .map(|i| {
            let j = urdf.joint(&format!("rotor_{i}_mount"), "test").unwrap();
            Vector3::from(j.origin.xyz.0)
        })
        .collect();
    // A rotor actuator: its thrust along the body z axis at the rotor, and the gear's yaw
    // torque (the export's `gear`, signed by the rotor's spin).
    let rotors = |w: &MultibodyWorld, controls: &[(usize, f64, [f64; 6])]| {
        let pose = w.link_pose(BASE).unwrap();
        let c = Vector3::from(w.link_center_of_mass(BASE).unwrap());
        let zb = pose.rotation * Vector3::z();
        let (mut f, mut tau) = (Vector3::zeros(), Vector3::zeros());
        for &(k, u, gear) in controls {
            let at = pose.translation.vector + pose.rotation * mounts[k];
            f += u * gear[2] * zb;
            tau += (at - c).cross(&(u * gear[2] * zb)) + u * gear[5] * zb;
            assert_eq!(gear[5].signum(), SPIN[k].signum());
        }
        (f, tau)
    };
    let engine = exp.physics().unwrap().world;
    let gap = compare(&exp, Box::new(exp.physics().unwrap()), engine, 4.0, &rotors);
    println!("quadrotor: largest relative state gap over 4 s of the figure-eight {gap:.3e}");
    // The stage's wrench is the plant's summed in another order (thrusts and gear torques,
    // then the rest); in Rapier's f32 bodies that rounds differently at ~1e-7 relative per
    // step, and the closed loop keeps it there: 1e-5 is a hundred times that, far below
    // any modelling difference (a missing drag term moves the state by 1e-3).
    assert!(gap < 1e-5, "gap {gap:.3e}");
}
