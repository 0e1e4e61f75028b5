//! `twinlab export mjcf`: the exported model has the masses, inertias, placements, joints and
//! actuators of the robot as Rapier loads it.
//!
//! The two sides are independent: the export reads the URDF with urdf-rs and turns each
//! inertial into the link frame itself; rapier3d-urdf builds the engine's bodies from the
//! same file with its own conversion. The MJCF text is parsed back here with roxmltree.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::sync::Arc;
use twinlab::lab::Robot as _;
use twinlab::sim::{MultibodyWorld, UrdfModel, WorldOptions};

/// One `<body>` of the export, placed in the world (joints at zero).
#[derive(Debug)]
struct Body {
    pose: (Vector3<f64>, UnitQuaternion<f64>),
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
    joint: Option<(String, String, Vector3<f64>)>,
}

fn numbers(node: roxmltree::Node, attribute: &str) -> Vec<f64> {
    node.attribute(attribute)
        .map(|s| s.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .unwrap_or_default()
}

fn collect(
    node: roxmltree::Node,
    parent: (Vector3<f64>, UnitQuaternion<f64>),
    out: &mut HashMap<String, Body>,
) {
    for b in node.children().filter(|n| n.has_tag_name("body")) {
        let p = numbers(b, "pos");
        let q = numbers(b, "quat");
        let local_q = if q.is_empty() {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
        };
        let pose = (
            parent.0 + parent.1 * Vector3::new(p[0], p[1], p[2]),
            parent.1 * local_q,
        );
        let mut body = Body {
            pose,
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
            joint: None,
        };
        for c in b.children().filter(|n| n.is_element()) {
            match c.tag_name().name() {
                "inertial" => {
                    body.mass = numbers(c, "mass")[0];
                    let com = numbers(c, "pos");
                    body.com = Vector3::new(com[0], com[1], com[2]);
                    let f = numbers(c, "fullinertia");
                    body.inertia =
                        Matrix3::new(f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2]);
                }
                "joint" => {
                    let a = numbers(c, "axis");
                    body.joint = Some((
                        c.attribute("name").unwrap().into(),
                        c.attribute("type").unwrap().into(),
                        Vector3::new(a[0], a[1], a[2]),
                    ));
                }
                "freejoint" => body.joint = Some(("root".into(), "free".into(), Vector3::zeros())),
                _ => {}
            }
        }
        collect(b, pose, out);
        out.insert(b.attribute("name").unwrap().into(), body);
    }
}

fn export(robot: &str) -> String {
    let registry = twinlab::robots::registry::builtin();
    let r = registry.get(robot).unwrap();
    r.export_mjcf(&r.default_scenario()).unwrap()
}

/// Checks every exported body with mass against the Rapier body of the same link: mass,
/// centre of mass and inertia in the link frame, and the link's placement.
fn compare_with_rapier(robot: &str, urdf: &str, fixed_root: bool) -> HashMap<String, Body> {
    let urdf = Arc::new(UrdfModel::load(twinlab::robots::asset(urdf)).unwrap());
    let options = WorldOptions {
        fixed_root,
        ..Default::default()
    };
    compare_text_with_rapier(robot, &export(robot), urdf, options)
}

fn compare_text_with_rapier(
    robot: &str,
    text: &str,
    urdf: Arc<UrdfModel>,
    options: WorldOptions,
) -> HashMap<String, Body> {
    let doc = roxmltree::Document::parse(text).unwrap();
    let world_body = doc
        .descendants()
        .find(|n| n.has_tag_name("worldbody"))
        .unwrap();
    let mut bodies = HashMap::new();
    collect(
        world_body,
        (Vector3::zeros(), UnitQuaternion::identity()),
        &mut bodies,
    );
    let world = MultibodyWorld::new(urdf, options).unwrap();
    let mut checked = 0;
    for (name, b) in &bodies {
        let handle = world
            .link_handle(name)
            .unwrap_or_else(|| panic!("{robot}: no Rapier link {name}"));
        // Placement at the zero configuration: the same frame in both (f32 in Rapier).
        let pose = world.link_pose(name).unwrap();
        assert!(
            (pose.translation.vector - b.pose.0).norm() < 1e-6
                && pose.rotation.angle_to(&b.pose.1) < 1e-6,
            "{robot}/{name}: placed at {:?}, Rapier {pose}",
            b.pose
        );
        if b.mass == 0.0 {
            continue;
        }
        let mp = world.physics.bodies[handle].mass_properties().local_mprops;
        let com = mp.local_com;
        let rapier_com = Vector3::new(com.x as f64, com.y as f64, com.z as f64);
        let m = mp.reconstruct_inertia_matrix();
        let rapier_inertia = Matrix3::from_fn(|i, j| m.col(j)[i] as f64);
        // Rapier holds these in f32 and rebuilds the tensor from principal axes: 1e-6
        // relative is ten times its rounding.
        let mass_gap = (mp.mass() as f64 - b.mass).abs() / b.mass;
        let inertia_gap = (rapier_inertia - b.inertia).amax() / b.inertia.amax();
        println!(
            "{robot}/{name}: mass {} kg (gap {mass_gap:.1e}), inertia diag {:?} (gap {inertia_gap:.1e})",
            b.mass,
            [b.inertia[(0, 0)], b.inertia[(1, 1)], b.inertia[(2, 2)]]
        );
        assert!(
            mass_gap < 1e-6,
            "{robot}/{name}: mass {} vs Rapier {}",
            b.mass,
            mp.mass()
        );
        assert!(
            (rapier_com - b.com).norm() < 1e-6,
            "{robot}/{name}: COM {} vs {rapier_com}",
            b.com
        );
        assert!(
            inertia_gap < 1e-5,
            "{robot}/{name}: inertia {} vs Rapier {rapier_inertia}",
            b.inertia
        );
        checked += 1;
    }
    assert!(checked >= 2, "{robot}: only {checked} bodies with mass");
    bodies
}

#[test]
fn the_exported_cartpole_has_rapiers_masses_inertias_joints_and_force_input() {
    let bodies = compare_with_rapier("cartpole", "cartpole.urdf", true);
    let joint = |n: &str| bodies[n].joint.clone().unwrap();
    assert_eq!(joint("cart").1, "slide");
    assert_eq!(joint("cart").2, Vector3::x());
    assert_eq!(joint("pole").1, "hinge");
    assert_eq!(joint("pole").2, Vector3::y());
    assert!(
        bodies["rail"].joint.is_none(),
        "the rail is welded to the world"
    );
    let text = export("cartpole");
    assert!(
        text.contains(r#"<motor name="u0" joint="cart_slider" gear="1" ctrllimited="true" ctrlrange="-10.0 10.0"/>"#),
        "{text}"
    );
}

#[test]
fn the_exported_quadrotor_is_a_free_body_with_rapiers_inertias_and_four_rotor_thrusts() {
    let bodies = compare_with_rapier("quadrotor", "quadrotor.urdf", false);
    assert_eq!(bodies["base_link"].joint.as_ref().unwrap().1, "free");
    // The whole vehicle: 0.73 kg, as the scenario's hover thrust assumes.
    let total: f64 = bodies.values().map(|b| b.mass).sum();
    assert!((total - 0.73).abs() < 1e-12, "{total}");
    let text = export("quadrotor");
    let doc = roxmltree::Document::parse(&text).unwrap();
    let thrusts: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("general"))
        .collect();
    assert_eq!(thrusts.len(), 4);
    // Rotor i pushes along its axis and turns the body by ±g f, the spin signs of the RPG
    // document's X layout (1 and 3 positive), g the slope of the drag torque τ(f) = κ(f) f
    // at the hover thrust: here by central differences of κ(f) f (eq. 5), to 1e-8.
    let exp = twinlab::robots::quadrotor::QuadrotorExperiment::build(Default::default()).unwrap();
    let rotor = exp.config.rotor_model();
    let hover = total * exp.scenario.gravity / 4.0;
    let tau = |f: f64| rotor.kappa(f) * f;
    let slope = (tau(hover + 1e-5) - tau(hover - 1e-5)) / 2e-5;
    for (i, t) in thrusts.iter().enumerate() {
        let gear = numbers(*t, "gear");
        assert_eq!(&gear[..5], &[0.0, 0.0, 1.0, 0.0, 0.0]);
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        assert!(
            (gear[5] * sign - slope).abs() < 1e-8,
            "rotor {}: gear {}, dτ/df at hover {slope}",
            i + 1,
            gear[5]
        );
        assert_eq!(
            t.attribute("site"),
            Some(format!("thrust_{}", i + 1).as_str())
        );
    }
}

#[test]
fn the_exported_ballbot_has_every_roller_on_a_hinge_a_free_ball_and_the_plants_contacts() {
    let text = export("ballbot");
    let urdf = Arc::new(UrdfModel::load(twinlab::robots::asset("ballbot.urdf")).unwrap());
    let radius = 0.11;
    let bodies = compare_text_with_rapier(
        "ballbot",
        &text,
        urdf.clone(),
        WorldOptions {
            fixed_root: false,
            root_position: [0.0, 0.0, radius],
            ..Default::default()
        },
    );
    // Every URDF link is a body: the body, 3 wheels, 3 × 6 rollers and the ball.
    assert_eq!(bodies.len(), urdf.robot.links.len());
    assert_eq!(bodies.len(), 23);
    let hinges = bodies
        .iter()
        .filter(|(n, b)| n.starts_with("roller_") && b.joint.as_ref().unwrap().1 == "hinge")
        .count();
    assert_eq!(hinges, 18, "every roller turns on its own hinge");
    for i in 1..=3 {
        assert_eq!(
            bodies[&format!("wheel_{i}")].joint.as_ref().unwrap().1,
            "hinge"
        );
    }
    // Two free bodies at the top level, the ball's joint named as in the URDF.
    let doc = roxmltree::Document::parse(&text).unwrap();
    let world_body = doc
        .descendants()
        .find(|n| n.has_tag_name("worldbody"))
        .unwrap();
    let top: Vec<_> = world_body
        .children()
        .filter(|n| n.has_tag_name("body"))
        .map(|n| n.attribute("name").unwrap())
        .collect();
    assert_eq!(top, ["body", "ball"]);
    assert!(text.contains(r#"<freejoint name="ball_free"/>"#), "{text}");
    // Contacts, by MuJoCo's rule (contype of one & conaffinity of the other): rollers meet
    // the ball and the floor, never each other; the ball meets the floor only through the
    // torsional pair, whose coefficient is ⅔ μ a for the plant's 1 cm patch.
    let bits = |geom: &str| {
        let g = doc
            .descendants()
            .find(|n| n.has_tag_name("geom") && n.attribute("name") == Some(geom))
            .unwrap_or_else(|| panic!("no geom {geom}"));
        let read = |a: &str| g.attribute(a).map_or(1, |v| v.parse::<u32>().unwrap());
        (read("contype"), read("conaffinity"))
    };
    let meet = |a: &str, b: &str| {
        let (ta, aa) = bits(a);
        let (tb, ab) = bits(b);
        ta & ab != 0 || tb & aa != 0
    };
    let roller = "roller_1_1_1_collision_0";
    assert!(meet(roller, "ball_collision_0"));
    assert!(meet(roller, "floor"));
    assert!(!meet(roller, "roller_1_1_2_collision_0"));
    assert!(!meet(roller, "roller_2_2_3_collision_0"));
    assert!(!meet("ball_collision_0", "floor"));
    let pair = doc.descendants().find(|n| n.has_tag_name("pair")).unwrap();
    assert_eq!(pair.attribute("geom1"), Some("ball_collision_0"));
    assert_eq!(pair.attribute("condim"), Some("4"));
    let friction = numbers(pair, "friction");
    let mu = numbers(
        doc.descendants()
            .find(|n| n.attribute("name") == Some(roller))
            .unwrap(),
        "friction",
    )[0];
    assert!(
        (friction[2] - 2.0 / 3.0 * mu * 0.01).abs() < 1e-15,
        "{friction:?}"
    );
    // The three wheel motors.
    let motors: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("motor"))
        .map(|n| n.attribute("joint").unwrap())
        .collect();
    assert_eq!(motors, ["wheel_1_axle", "wheel_2_axle", "wheel_3_axle"]);
}

#[test]
fn the_ideal_omniwheel_has_no_export_and_says_why() {
    let registry = twinlab::robots::registry::builtin();
    let r = registry.get("ballbot").unwrap();
    let mut scenario = r.default_scenario();
    scenario
        .as_table_mut()
        .unwrap()
        .insert("wheels".into(), toml::Value::String("ideal".into()));
    let e = r.export_mjcf(&scenario).unwrap_err().to_string();
    assert!(e.contains("ballbot") && e.contains("no MJCF export"), "{e}");
}

#[test]
fn the_exported_vehicle_is_a_free_chassis_on_four_tyre_spheres_with_four_motors() {
    let text = export("vehicle");
    let urdf = Arc::new(UrdfModel::load(twinlab::robots::asset("vehicle.urdf")).unwrap());
    let bodies = compare_text_with_rapier(
        "vehicle",
        &text,
        urdf,
        WorldOptions {
            fixed_root: false,
            root_position: [0.0, 0.0, 0.05 + 1e-4],
            ..Default::default()
        },
    );
    assert_eq!(bodies["chassis"].joint.as_ref().unwrap().1, "free");
    let doc = roxmltree::Document::parse(&text).unwrap();
    let tyres = doc
        .descendants()
        .filter(|n| n.has_tag_name("geom") && n.attribute("type") == Some("sphere"))
        .filter(|n| n.attribute("contype").is_none())
        .count();
    assert_eq!(tyres, 4);
    assert!(doc
        .descendants()
        .any(|n| n.attribute("name") == Some("floor")));
    let motors: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("motor"))
        .map(|n| (n.attribute("joint").unwrap(), numbers(n, "ctrlrange")[1]))
        .collect();
    assert_eq!(
        motors,
        [
            ("rear_left_wheel", 1.0),
            ("rear_right_wheel", 1.0),
            ("front_left_steer", 5.0),
            ("front_right_steer", 5.0)
        ]
    );
}

/// One `<inertial>` element: origin, mass and the tensor `[ixx, ixy, ixz, iyy, iyz, izz]`.
fn inertial_xml(xyz: &str, rpy: &str, mass: f64, i: [f64; 6]) -> String {
    format!(
        r#"<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/><inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/></inertial>"#,
        i[0], i[1], i[2], i[3], i[4], i[5]
    )
}

/// The export of a URDF with a free root and no options of a robot's.
fn export_free(urdf: &UrdfModel) -> String {
    let options = twinlab::sim::mjcf::MjcfOptions {
        floating_root: true,
        ..Default::default()
    };
    twinlab::sim::mjcf::to_mjcf(urdf, &options).unwrap()
}

/// [`compare_text_with_rapier`] on a world whose root is free.
fn compare_free_with_rapier(name: &str, mjcf: &str, urdf: Arc<UrdfModel>) -> HashMap<String, Body> {
    let options = WorldOptions {
        fixed_root: false,
        ..Default::default()
    };
    compare_text_with_rapier(name, mjcf, urdf, options)
}

#[test]
fn rotated_joint_and_inertial_frames_are_exported_as_rapier_reads_them() {
    // A two-link arm whose joint origin and inertial origin are both rotated, so that the
    // export's roll–pitch–yaw conversion and inertia rotation are exercised.
    let text = r#"<robot name="tilted">
  <link name="base">
    <inertial><origin xyz="0.1 0 0" rpy="0.3 -0.2 0.5"/><mass value="2.0"/>
      <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.05" iyz="0.004" izz="0.07"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0.2 0.1 -0.05" rpy="0.7 0.4 -1.1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="2" effort="5" velocity="10"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0 0.3 0.02" rpy="-0.4 1.0 0.25"/><mass value="0.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0.0005" iyy="0.002" iyz="0" izz="0.005"/></inertial>
  </link>
</robot>"#;
    let urdf = Arc::new(UrdfModel::parse(text, "tilted.urdf").unwrap());
    // Independent of how the tensor was turned: the engine's body must have the URDF
    // tensor's principal moments, about the principal axes R·e_k (R from the inertial's rpy,
    // e_k the eigenvectors in the inertial frame).
    let world = MultibodyWorld::new(urdf.clone(), WorldOptions::default()).unwrap();
    for (link, raw, rpy) in [
        (
            "base",
            Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.05, 0.004, -0.002, 0.004, 0.07),
            [0.3, -0.2, 0.5],
        ),
        (
            "arm",
            Matrix3::new(0.004, 0.0, 0.0005, 0.0, 0.002, 0.0, 0.0005, 0.0, 0.005),
            [-0.4, 1.0, 0.25],
        ),
    ] {
        let mp = world.physics.bodies[world.link_handle(link).unwrap()]
            .mass_properties()
            .local_mprops;
        let m = mp.reconstruct_inertia_matrix();
        let engine = Matrix3::from_fn(|i, j| m.col(j)[i] as f64);
        let r = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let eigen = raw.symmetric_eigen();
        for k in 0..3 {
            let axis = r * eigen.eigenvectors.column(k).into_owned();
            let residual = (engine * axis - axis * eigen.eigenvalues[k]).norm();
            // f32 storage: 1e-6 of the largest moment.
            assert!(
                residual < 1e-6 * raw.amax(),
                "{link}: axis {k} residual {residual:e}\n{engine}"
            );
        }
    }
    let mjcf = export_free(&urdf);
    let bodies = compare_free_with_rapier("tilted", &mjcf, urdf);
    assert_eq!(bodies["arm"].joint.as_ref().unwrap().1, "hinge");
    assert!(mjcf.contains(r#"range="-1.0 2.0""#), "{mjcf}");
}

/// The step Rapier integrates in a robot's physics plant, read from the engine itself: the
/// world's `dt` over its solver substeps (Rapier's substeps each integrate `dt / n`).
fn integrated_step<R: twinlab::lab::Robot>() -> f64 {
    let exp = R::build(R::Scenario::default()).unwrap();
    let twin = exp.twin(false).unwrap();
    let world = twin.members[0]
        .plant
        .world()
        .expect("the physics plant steps a Rapier world");
    let p = &world.physics.integration_parameters;
    p.dt as f64 / p.num_solver_iterations as f64
}

#[test]
fn every_export_steps_at_the_step_the_engine_integrates_on_rapiers_friction_cone() {
    use twinlab::robots::{ballbot, cartpole, particle, quadrotor, vehicle};
    for (robot, engine_step) in [
        (
            "cartpole",
            integrated_step::<cartpole::CartPoleExperiment>(),
        ),
        (
            "particle",
            integrated_step::<particle::ParticleExperiment>(),
        ),
        ("vehicle", integrated_step::<vehicle::VehicleExperiment>()),
        (
            "quadrotor",
            integrated_step::<quadrotor::QuadrotorExperiment>(),
        ),
        ("ballbot", integrated_step::<ballbot::BallbotExperiment>()),
    ] {
        let mjcf = export(robot);
        let doc = roxmltree::Document::parse(&mjcf).unwrap();
        let option = doc
            .descendants()
            .find(|n| n.has_tag_name("option"))
            .expect("an <option> element");
        let timestep: f64 = option.attribute("timestep").unwrap().parse().unwrap();
        println!("{robot}: export timestep {timestep}, engine step {engine_step}");
        // Rapier caps a contact's tangential impulse at μ times its normal one, a friction
        // circle: MuJoCo's elliptic cone, not its default pyramid (μN/√2 on the diagonals).
        assert_eq!(option.attribute("cone"), Some("elliptic"), "{robot}");
        // The engine keeps dt in f32: equal to its rounding (6e-8 relative).
        assert!(
            (timestep - engine_step).abs() <= 1e-7 * engine_step,
            "{robot}: export {timestep} s, engine {engine_step} s"
        );
    }
}

/// The exporter on a table of inertia tensors, each on a free body and a hinged one, with
/// and without a rotated inertial frame: every product of inertia alone, all together, and
/// a near-degenerate (two equal moments) tensor. Each exported tensor must be the one
/// Rapier builds from the same URDF (`compare_text_with_rapier`, 1e-5 relative).
#[test]
fn a_table_of_inertia_tensors_is_exported_as_rapier_reads_them() {
    let tensors = [
        // ixx, ixy, ixz, iyy, iyz, izz
        ([0.02, 0.004, 0.0, 0.03, 0.0, 0.04], "0 0 0"),
        ([0.02, 0.0, -0.005, 0.03, 0.0, 0.04], "0 0 0"),
        ([0.02, 0.0, 0.0, 0.03, 0.006, 0.04], "0 0 0"),
        ([0.05, 0.002, -0.003, 0.06, 0.004, 0.07], "0 0 0"),
        ([0.05, 0.002, -0.003, 0.06, 0.004, 0.07], "0.9 -0.6 2.1"),
        ([0.01, 0.0, 0.0, 0.01, 0.0, 0.002], "0.5 0.5 0"),
    ];
    for (k, ([ixx, ixy, ixz, iyy, iyz, izz], rpy)) in tensors.iter().enumerate() {
        let tensor = [*ixx, *ixy, *ixz, *iyy, *iyz, *izz];
        let base = inertial_xml("0.01 -0.02 0.03", rpy, 1.5, tensor);
        let arm = inertial_xml("0 0 0.1", rpy, 0.4, tensor);
        let hinge = r#"<joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/><origin xyz="0.1 0 0" rpy="0.2 0 0"/><axis xyz="0 1 0"/></joint>"#;
        let text = format!(
            "<robot name=\"tensor{k}\">\n<link name=\"base\">{base}</link>\n{hinge}\n<link name=\"arm\">{arm}</link>\n</robot>"
        );
        let urdf = Arc::new(UrdfModel::parse(&text, "tensor.urdf").unwrap());
        let mjcf = export_free(&urdf);
        compare_free_with_rapier(&format!("tensor {k}"), &mjcf, urdf);
    }
}
