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
//!   `<freejoint/>` when the robot flies or rolls freely;
//! - `<collision>` shapes become colliding geoms with the friction given, `<visual>` shapes
//!   non-colliding geoms (group 1) — both massless, since the inertials are explicit
//!   (`inertiafromgeom="false"`); meshes are not exported.
//!
//! XML escaping is quick-xml's.

use crate::error::SimError;
use crate::urdf::UrdfModel;
use nalgebra::UnitQuaternion;
use quick_xml::escape::escape;
use rapier3d_urdf::urdf_rs::{Geometry, JointType, Pose};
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

fn rotation(pose: &Pose) -> UnitQuaternion<f64> {
    let [r, p, y] = pose.rpy.0;
    UnitQuaternion::from_euler_angles(r, p, y)
}

/// `pos="…" quat="…"` of a pose (the quaternion left out when it is the identity).
fn placement(pose: &Pose) -> String {
    let mut out = format!(" pos=\"{}\"", numbers(&pose.xyz.0));
    let q = rotation(pose);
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
    let mut out = String::new();
    writeln!(
        out,
        "<mujoco model=\"{}\">\n  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n  \
         <option timestep=\"{:?}\" gravity=\"{}\"/>\n  <worldbody>",
        escape(robot.name.as_str()),
        options.timestep,
        numbers(&options.gravity)
    )
    .ok();
    write_body(urdf, options, &root.name, None, 2, &mut out)?;
    out.push_str("  </worldbody>\n");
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

/// Writes `link`'s body (placed by `joint`, its parent joint) and its subtree.
fn write_body(
    urdf: &UrdfModel,
    options: &MjcfOptions,
    link_name: &str,
    joint: Option<&rapier3d_urdf::urdf_rs::Joint>,
    depth: usize,
    out: &mut String,
) -> Result<(), SimError> {
    let link = urdf.link(link_name, "the exported tree")?;
    if depth > urdf.robot.links.len() + 2 {
        return Err(SimError::Urdf {
            path: urdf.path.clone(),
            message: format!("link `{link_name}` closes a loop: a URDF is a tree"),
        });
    }
    let pad = "  ".repeat(depth);
    let origin = joint.map(|j| j.origin.clone()).unwrap_or_default();
    writeln!(
        out,
        "{pad}<body name=\"{}\"{}>",
        escape(link.name.as_str()),
        placement(&origin)
    )
    .ok();
    match joint {
        None if options.floating_root => {
            writeln!(out, "{pad}  <freejoint name=\"root\"/>").ok();
        }
        None => {}
        Some(j) => {
            let kind = match j.joint_type {
                JointType::Revolute | JointType::Continuous => Some("hinge"),
                JointType::Prismatic => Some("slide"),
                JointType::Fixed => None,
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
            if let Some(kind) = kind {
                let limited = matches!(j.joint_type, JointType::Revolute | JointType::Prismatic)
                    && j.limit.lower < j.limit.upper;
                let range = if limited {
                    format!(
                        " limited=\"true\" range=\"{}\"",
                        numbers(&[j.limit.lower, j.limit.upper])
                    )
                } else {
                    String::new()
                };
                writeln!(
                    out,
                    "{pad}  <joint name=\"{}\" type=\"{kind}\" axis=\"{}\"{range}/>",
                    escape(j.name.as_str()),
                    numbers(&j.axis.xyz.0)
                )
                .ok();
            }
        }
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
    let friction = format!(" friction=\"{}\"", numbers(&options.friction));
    for c in &link.collision {
        if let Some(g) = geom(&c.geometry, &c.origin, &format!("{friction} mass=\"0\"")) {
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
        write_body(
            urdf,
            options,
            &child.child.link,
            Some(child),
            depth + 1,
            out,
        )?;
    }
    writeln!(out, "{pad}</body>").ok();
    Ok(())
}
