//! Export of a URDF robot to MuJoCo's MJCF, so that the same robot can be run in a peer
//! engine: the same kinematic tree, the same inertials, the same joints and limits, and the
//! actuators a robot names.
//!
//! The mapping, link by link:
//! - a link is a `<body>` placed by its parent joint's origin (`pos`, `quat` as w x y z from
//!   the URDF's fixed-axis roll–pitch–yaw);
//! - its `<inertial>` keeps mass, centre of mass and the inertia tensor in the link frame
//!   (`fullinertia`; [`UrdfModel`] has already turned rotated inertial frames into link
//!   frames);
//! - `revolute` and `continuous` joints are `hinge`s, `prismatic` a `slide`, with `range`
//!   where the URDF limits them; `fixed` welds the child (no joint); the root gets a
//!   `<freejoint/>` when the robot flies or rolls freely; a `floating` joint below the root
//!   (a body that only contacts connect, such as the ballbot's ball) makes its child a
//!   top-level body with a `<freejoint>` of the joint's name, placed where the URDF puts it
//!   at the zero configuration (MuJoCo allows free joints only on top-level bodies);
//! - `<collision>` shapes become colliding geoms named `<link>_collision_<k>` with the
//!   friction given, `<visual>` shapes non-colliding geoms (group 1) — both massless, since
//!   the inertials are explicit (`inertiafromgeom="false"`); meshes are not exported;
//! - which geoms may touch is MuJoCo's `contype`/`conaffinity` bit test, set per link-name
//!   prefix ([`MjcfContactClass`]); an optional floor plane `floor` at z = 0, explicit
//!   floor pairs with torsional friction ([`MjcfFloorPair`]) and a contact softness
//!   `solref` for every geom.
//!
//! - friction is MuJoCo's elliptic cone (`cone="elliptic"`): Rapier caps the magnitude of a
//!   contact's tangential impulse at μ times the normal one, a friction circle, which is
//!   what the elliptic cone is. MuJoCo's default pyramidal cone with `condim="3"` holds
//!   only μN/√2 along its diagonals: on it the vehicle's tyres pass the no-slip model's 10%
//!   curvature error at 2.88 m/s instead of 3.20 (`python -m twinlab.crosscheck vehicle`).
//!
//! XML escaping is quick-xml's.

use crate::error::SimError;
use crate::urdf::UrdfModel;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use quick_xml::escape::escape;
use rapier3d_urdf::urdf_rs::{Geometry, Joint, JointType, Pose};
use std::fmt::Write;

/// One actuator of the exported model.
#[derive(Clone, Debug, PartialEq)]
pub enum MjcfActuator {
    /// A force or torque on a joint, `|u| ≤ limit`.
    JointMotor {
        /// The URDF joint.
        joint: String,
        /// Control limit (N or N·m).
        limit: f64,
    },
    /// A force and torque at a site: `gear` maps the control to (force, torque) in the
    /// site's frame, e.g. a rotor's thrust along z with its drag torque `κ f` about z.
    SiteForce {
        /// The site's name.
        site: String,
        /// Force (3) and torque (3) per unit of control.
        gear: [f64; 6],
        /// Control range.
        range: [f64; 2],
    },
}

/// A named point of a link, for actuators that act at it.
#[derive(Clone, Debug, PartialEq)]
pub struct MjcfSite {
    /// The site's name.
    pub name: String,
    /// The link it belongs to.
    pub link: String,
    /// Position in the link frame (m).
    pub pos: [f64; 3],
}

/// The contact bits of the collision geoms of every link whose name starts with
/// `link_prefix`: two geoms may touch when `contype` of one and `conaffinity` of the other
/// share a bit (MuJoCo's rule; the defaults are 1 and 1, every geom touching every other
/// but its parent's and children's).
#[derive(Clone, Debug, PartialEq)]
pub struct MjcfContactClass {
    /// Links whose name starts with this.
    pub link_prefix: String,
    /// MuJoCo's `contype`.
    pub contype: u32,
    /// MuJoCo's `conaffinity`.
    pub conaffinity: u32,
}

/// An explicit contact pair of a link's collision geoms with the floor, with torsional
/// friction (`condim="4"`): a patch of radius `a` under Coulomb friction `μ` resists spin up
/// to `⅔ μ a N`, so the torsional coefficient is `⅔ μ a` metres. Give the link and the floor
/// contact bits that do not meet, or MuJoCo also adds its automatic point contact.
#[derive(Clone, Debug, PartialEq)]
pub struct MjcfFloorPair {
    /// The link.
    pub link: String,
    /// Torsional friction coefficient (m).
    pub torsional_friction: f64,
}

/// A floor plane at z = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MjcfFloor {
    /// MuJoCo's `contype`.
    pub contype: u32,
    /// MuJoCo's `conaffinity`.
    pub conaffinity: u32,
}

impl Default for MjcfFloor {
    fn default() -> Self {
        Self {
            contype: 1,
            conaffinity: 1,
        }
    }
}

/// What to export besides the URDF itself.
#[derive(Clone, Debug, PartialEq)]
pub struct MjcfOptions {
    /// Integration step (s).
    pub timestep: f64,
    /// Gravity (m/s²), world frame.
    pub gravity: [f64; 3],
    /// Whether the root link moves freely (a `<freejoint/>`) or is welded to the world.
    pub floating_root: bool,
    /// Sliding, torsional and rolling friction of the colliding geoms.
    pub friction: [f64; 3],
    /// Sites to add.
    pub sites: Vec<MjcfSite>,
    /// Actuators, in order (the order of MuJoCo's `ctrl`).
    pub actuators: Vec<MjcfActuator>,
    /// Where the root link's frame starts (m, world frame).
    pub root_position: [f64; 3],
    /// A floor plane at z = 0, or none.
    pub floor: Option<MjcfFloor>,
    /// Contact bits by link-name prefix (the first class that matches a link applies).
    pub contact_classes: Vec<MjcfContactClass>,
    /// Explicit floor contacts with torsional friction.
    pub floor_pairs: Vec<MjcfFloorPair>,
    /// Contact softness of every geom, MuJoCo's `solref` (time constant s, damping ratio);
    /// `None` keeps MuJoCo's (0.02 s, 1).
    pub solref: Option<[f64; 2]>,
    /// Joint armature (kg·m²) by joint-name prefix (the first that matches applies).
    pub armature: Vec<(String, f64)>,
}

impl Default for MjcfOptions {
    fn default() -> Self {
        Self {
            timestep: 1e-3,
            gravity: [0.0, 0.0, -9.81],
            floating_root: false,
            friction: [1.0, 0.005, 0.0001],
            sites: Vec::new(),
            actuators: Vec::new(),
            root_position: [0.0; 3],
            floor: None,
            contact_classes: Vec::new(),
            floor_pairs: Vec::new(),
            solref: None,
            armature: Vec::new(),
        }
    }
}

/// Numbers as MJCF attribute text: shortest round-trip form, space separated.
fn numbers(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn isometry(pose: &Pose) -> Isometry3<f64> {
    let [r, p, y] = pose.rpy.0;
    let [x, yy, z] = pose.xyz.0;
    Isometry3::from_parts(
        Translation3::new(x, yy, z),
        UnitQuaternion::from_euler_angles(r, p, y),
    )
}

/// `pos="…" quat="…"` of a pose (the quaternion left out when it is the identity).
fn placement(pose: &Pose) -> String {
    placement_of(&isometry(pose))
}

fn placement_of(iso: &Isometry3<f64>) -> String {
    let v = iso.translation.vector;
    let mut out = format!(" pos=\"{}\"", numbers(&[v.x, v.y, v.z]));
    let q = iso.rotation;
    if q.angle() > 0.0 {
        let q = q.quaternion();
        write!(out, " quat=\"{}\"", numbers(&[q.w, q.i, q.j, q.k])).ok();
    }
    out
}

/// A geom for a URDF shape, or `None` for a mesh.
fn geom(geometry: &Geometry, origin: &Pose, extra: &str) -> Option<String> {
    let (kind, size) = match geometry {
        Geometry::Box { size } => ("box", numbers(&size.0.map(|s| s / 2.0))),
        Geometry::Cylinder { radius, length } => ("cylinder", numbers(&[*radius, length / 2.0])),
        Geometry::Capsule { radius, length } => ("capsule", numbers(&[*radius, length / 2.0])),
        Geometry::Sphere { radius } => ("sphere", numbers(&[*radius])),
        Geometry::Mesh { .. } => return None,
    };
    Some(format!(
        "<geom type=\"{kind}\" size=\"{size}\"{}{extra}/>",
        placement(origin)
    ))
}

/// The MJCF document of `urdf` with `options`.
pub fn to_mjcf(urdf: &UrdfModel, options: &MjcfOptions) -> Result<String, SimError> {
    let robot = &urdf.robot;
    let root = robot
        .links
        .iter()
        .find(|l| robot.joints.iter().all(|j| j.child.link != l.name))
        .ok_or_else(|| SimError::Urdf {
            path: urdf.path.clone(),
            message: "no root link (every link is some joint's child)".into(),
        })?;
    for site in &options.sites {
        urdf.link(&site.link, "an exported site")?;
    }
    for pair in &options.floor_pairs {
        let link = urdf.link(&pair.link, "an exported floor pair")?;
        if options.floor.is_none() || link.collision.is_empty() {
            return Err(SimError::Urdf {
                path: urdf.path.clone(),
                message: format!(
                    "floor pair of link `{}`: needs a floor and a collision shape on the link",
                    pair.link
                ),
            });
        }
    }
    let mut out = String::new();
    writeln!(
        out,
        "<mujoco model=\"{}\">\n  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n  \
         <option timestep=\"{:?}\" gravity=\"{}\" cone=\"elliptic\"/>",
        escape(robot.name.as_str()),
        options.timestep,
        numbers(&options.gravity)
    )
    .ok();
    if let Some(solref) = options.solref {
        writeln!(
            out,
            "  <default>\n    <geom solref=\"{}\"/>\n  </default>",
            numbers(&solref)
        )
        .ok();
    }
    out.push_str("  <worldbody>\n");
    if let Some(floor) = options.floor {
        writeln!(
            out,
            "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" friction=\"{}\" contype=\"{}\" conaffinity=\"{}\"/>",
            numbers(&options.friction),
            floor.contype,
            floor.conaffinity
        )
        .ok();
    }
    let mut tree = Tree {
        urdf,
        options,
        out,
        free_bodies: Vec::new(),
    };
    let [x, y, z] = options.root_position;
    let root_pose = Isometry3::translation(x, y, z);
    let root_joint = if options.floating_root {
        BodyJoint::Free("root")
    } else {
        BodyJoint::Welded
    };
    tree.write_body(&root.name, root_pose, root_pose, root_joint, 2)?;
    // Bodies that only contacts connect, hoisted to the world (and theirs after them).
    while !tree.free_bodies.is_empty() {
        for (joint, pose) in std::mem::take(&mut tree.free_bodies) {
            tree.write_body(
                &joint.child.link,
                pose,
                pose,
                BodyJoint::Free(&joint.name),
                2,
            )?;
        }
    }
    let mut out = tree.out;
    out.push_str("  </worldbody>\n");
    if !options.floor_pairs.is_empty() {
        out.push_str("  <contact>\n");
        for pair in &options.floor_pairs {
            let link = urdf.link(&pair.link, "an exported floor pair")?;
            let mu = options.friction[0];
            // A pair takes no geom defaults: its softness is written out.
            let solref = options
                .solref
                .map(|s| format!(" solref=\"{}\"", numbers(&s)))
                .unwrap_or_default();
            for k in 0..link.collision.len() {
                writeln!(
                    out,
                    "    <pair geom1=\"{}\" geom2=\"floor\" condim=\"4\"{solref} friction=\"{}\"/>",
                    escape(collision_name(&link.name, k).as_str()),
                    numbers(&[mu, mu, pair.torsional_friction, 0.0, 0.0])
                )
                .ok();
            }
        }
        out.push_str("  </contact>\n");
    }
    if !options.actuators.is_empty() {
        out.push_str("  <actuator>\n");
        for (i, a) in options.actuators.iter().enumerate() {
            match a {
                MjcfActuator::JointMotor { joint, limit } => {
                    urdf.joint(joint, "an exported actuator")?;
                    writeln!(
                        out,
                        "    <motor name=\"u{i}\" joint=\"{}\" gear=\"1\" ctrllimited=\"true\" ctrlrange=\"{}\"/>",
                        escape(joint.as_str()),
                        numbers(&[-limit, *limit])
                    )
                    .ok();
                }
                MjcfActuator::SiteForce { site, gear, range } => {
                    writeln!(
                        out,
                        "    <general name=\"u{i}\" site=\"{}\" gear=\"{}\" ctrllimited=\"true\" ctrlrange=\"{}\"/>",
                        escape(site.as_str()),
                        numbers(gear),
                        numbers(range)
                    )
                    .ok();
                }
            }
        }
        out.push_str("  </actuator>\n");
    }
    out.push_str("</mujoco>\n");
    Ok(out)
}

/// The name of collision geom `k` of `link`.
fn collision_name(link: &str, k: usize) -> String {
    format!("{link}_collision_{k}")
}

/// How a body hangs from its parent.
enum BodyJoint<'a> {
    /// Welded (the root of a fixed-base robot, or a `fixed` joint).
    Welded,
    /// A top-level body with a free joint of this name.
    Free(&'a str),
    /// A URDF joint.
    Joint(&'a Joint),
}

/// The document being written, and the floating bodies still to write at the top level.
struct Tree<'a> {
    urdf: &'a UrdfModel,
    options: &'a MjcfOptions,
    out: String,
    /// Floating joints met below the root, with their child's world pose.
    free_bodies: Vec<(&'a Joint, Isometry3<f64>)>,
}

impl<'a> Tree<'a> {
    /// Writes `link_name`'s body, at `local` in its parent body (`world` in the world), and
    /// its subtree.
    fn write_body(
        &mut self,
        link_name: &str,
        local: Isometry3<f64>,
        world: Isometry3<f64>,
        joint: BodyJoint,
        depth: usize,
    ) -> Result<(), SimError> {
        let urdf = self.urdf;
        let options = self.options;
        let link = urdf.link(link_name, "the exported tree")?;
        if depth > urdf.robot.links.len() + 2 {
            return Err(SimError::Urdf {
                path: urdf.path.clone(),
                message: format!("link `{link_name}` closes a loop: a URDF is a tree"),
            });
        }
        let pad = "  ".repeat(depth);
        let out = &mut self.out;
        writeln!(
            out,
            "{pad}<body name=\"{}\"{}>",
            escape(link.name.as_str()),
            placement_of(&local)
        )
        .ok();
        match joint {
            BodyJoint::Welded => {}
            BodyJoint::Free(name) => {
                writeln!(out, "{pad}  <freejoint name=\"{}\"/>", escape(name)).ok();
            }
            BodyJoint::Joint(j) => write_joint(urdf, options, j, &pad, out)?,
        }
        let inertial = &link.inertial;
        if inertial.mass.value > 0.0 {
            let i = &inertial.inertia;
            writeln!(
                out,
                "{pad}  <inertial pos=\"{}\" mass=\"{:?}\" fullinertia=\"{}\"/>",
                numbers(&inertial.origin.xyz.0),
                inertial.mass.value,
                numbers(&[i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz])
            )
            .ok();
        }
        let mut contact = format!(" friction=\"{}\"", numbers(&options.friction));
        if let Some(class) = options
            .contact_classes
            .iter()
            .find(|c| link.name.starts_with(c.link_prefix.as_str()))
        {
            write!(
                contact,
                " contype=\"{}\" conaffinity=\"{}\"",
                class.contype, class.conaffinity
            )
            .ok();
        }
        for (k, c) in link.collision.iter().enumerate() {
            let extra = format!(
                " name=\"{}\"{contact} mass=\"0\"",
                escape(collision_name(&link.name, k).as_str())
            );
            if let Some(g) = geom(&c.geometry, &c.origin, &extra) {
                writeln!(out, "{pad}  {g}").ok();
            }
        }
        for v in &link.visual {
            let extra = " contype=\"0\" conaffinity=\"0\" group=\"1\" mass=\"0\"";
            if let Some(g) = geom(&v.geometry, &v.origin, extra) {
                writeln!(out, "{pad}  {g}").ok();
            }
        }
        for s in options.sites.iter().filter(|s| s.link == link.name) {
            writeln!(
                out,
                "{pad}  <site name=\"{}\" pos=\"{}\" size=\"0.005\"/>",
                escape(s.name.as_str()),
                numbers(&s.pos)
            )
            .ok();
        }
        for child in urdf
            .robot
            .joints
            .iter()
            .filter(|j| j.parent.link == link.name)
        {
            let origin = isometry(&child.origin);
            if child.joint_type == JointType::Floating {
                self.free_bodies.push((child, world * origin));
                continue;
            }
            self.write_body(
                &child.child.link,
                origin,
                world * origin,
                BodyJoint::Joint(child),
                depth + 1,
            )?;
        }
        writeln!(self.out, "{pad}</body>").ok();
        Ok(())
    }
}

/// The `<joint>` of a URDF joint (nothing for a `fixed` one).
fn write_joint(
    urdf: &UrdfModel,
    options: &MjcfOptions,
    j: &Joint,
    pad: &str,
    out: &mut String,
) -> Result<(), SimError> {
    let kind = match j.joint_type {
        JointType::Revolute | JointType::Continuous => "hinge",
        JointType::Prismatic => "slide",
        JointType::Fixed => return Ok(()),
        _ => {
            return Err(SimError::Urdf {
                path: urdf.path.clone(),
                message: format!(
                    "joint `{}` (line {}): type {:?} has no MJCF export",
                    j.name,
                    urdf.joint_line(&j.name),
                    j.joint_type
                ),
            })
        }
    };
    let limited = matches!(j.joint_type, JointType::Revolute | JointType::Prismatic)
        && j.limit.lower < j.limit.upper;
    let mut extra = if limited {
        format!(
            " limited=\"true\" range=\"{}\"",
            numbers(&[j.limit.lower, j.limit.upper])
        )
    } else {
        String::new()
    };
    if let Some((_, armature)) = options
        .armature
        .iter()
        .find(|(prefix, _)| j.name.starts_with(prefix.as_str()))
    {
        write!(extra, " armature=\"{armature:?}\"").ok();
    }
    writeln!(
        out,
        "{pad}  <joint name=\"{}\" type=\"{kind}\" axis=\"{}\"{extra}/>",
        escape(j.name.as_str()),
        numbers(&j.axis.xyz.0)
    )
    .ok();
    Ok(())
}
