//! A URDF's `<visual>` elements as the recorder's plain shapes, and the link poses of a
//! joint-space state.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use twinlab_record::{Geometry, Rgba, VisualShape};
use twinlab_sim::urdf_rs;
use twinlab_sim::UrdfModel;

/// The pose of a URDF origin element.
fn origin_to_isometry(origin: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = origin.xyz.0;
    let [r, p, yaw] = origin.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

/// A visual's colour: its own material's, or the robot's named material's, or grey.
fn material_color(urdf: &UrdfModel, m: Option<&urdf_rs::Material>) -> Rgba {
    let named = |name: &str| {
        urdf.robot
            .materials
            .iter()
            .find(|g| g.name == name)
            .and_then(|g| g.color.as_ref())
    };
    match m.and_then(|m| m.color.as_ref().or_else(|| named(&m.name))) {
        Some(c) => {
            let v = c.rgba.0;
            Rgba([v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32])
        }
        None => Rgba([0.6, 0.6, 0.6, 1.0]),
    }
}

/// Every `<visual>` of every link of `urdf`, in the file's order.
pub fn visual_shapes(urdf: &UrdfModel) -> Vec<VisualShape> {
    let mut out = Vec::new();
    for link in &urdf.robot.links {
        for (index, vis) in link.visual.iter().enumerate() {
            let geometry = match &vis.geometry {
                urdf_rs::Geometry::Box { size } => Geometry::Box { size: size.0 },
                urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
                urdf_rs::Geometry::Mesh { filename, .. } => Geometry::Mesh {
                    filename: filename.clone(),
                },
            };
            out.push(VisualShape {
                link: link.name.clone(),
                index,
                origin: origin_to_isometry(&vis.origin),
                geometry,
                color: material_color(urdf, vis.material.as_ref()),
            });
        }
    }
    out
}

/// The link poses of `urdf` with its root at `root` and joint `joints[i]` at state entry
/// `i` (the others at 0): how a joint-space model's state is drawn.
pub fn joint_poses(
    urdf: std::sync::Arc<UrdfModel>,
    root: Isometry3<f64>,
    joints: &'static [&'static str],
) -> crate::twin::PoseFn {
    Box::new(move |x| {
        let at = |joint: &str| joints.iter().position(|j| *j == joint).map(|i| x[i]);
        twinlab_sim::kinematics::forward_kinematics(&urdf, root, at)
    })
}
