//! Forward kinematics of a URDF tree from joint coordinates, independent of the engine:
//! it places an analytic model's robot (the ghost) and checks the engine's link poses.

use crate::urdf::UrdfModel;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d_urdf::urdf_rs::{self, JointType};

fn origin(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, yaw] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, yaw),
    )
}

/// World poses of every link reachable from the root, with the root at `root_pose` and
/// each moving joint at the coordinate `q(joint_name)` (0 for joints it does not know).
pub fn forward_kinematics(
    urdf: &UrdfModel,
    root_pose: Isometry3<f64>,
    q: impl Fn(&str) -> Option<f64>,
) -> Vec<(String, Isometry3<f64>)> {
    let robot = &urdf.robot;
    let is_child = |name: &str| robot.joints.iter().any(|j| j.child.link == name);
    let mut out: Vec<(String, Isometry3<f64>)> = robot
        .links
        .iter()
        .filter(|l| !is_child(&l.name))
        .map(|l| (l.name.clone(), root_pose))
        .collect();
    let mut i = 0;
    while i < out.len() {
        let (parent, pose) = out[i].clone();
        for j in robot.joints.iter().filter(|j| j.parent.link == parent) {
            let value = q(&j.name).unwrap_or(0.0);
            let axis = Vector3::from(j.axis.xyz.0);
            let motion = match j.joint_type {
                JointType::Revolute | JointType::Continuous => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), value),
                ),
                JointType::Prismatic => Isometry3::from_parts(
                    Translation3::from(axis.normalize() * value),
                    UnitQuaternion::identity(),
                ),
                _ => Isometry3::identity(),
            };
            out.push((j.child.link.clone(), pose * origin(&j.origin) * motion));
        }
        i += 1;
    }
    out
}
