//! URDF visual geometry drawn as Rerun primitives.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rerun::{RecordingStream, RecordingStreamResult};
use twinlab_sim::urdf_rs::{self, Geometry};
use twinlab_sim::UrdfModel;

/// An RGBA colour, components in 0..=1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgba(pub [f32; 4]);

impl Rgba {
    /// As Rerun's colour type.
    pub fn to_rerun(self) -> rerun::Color {
        let c = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        rerun::Color::from_unmultiplied_rgba(c(self.0[0]), c(self.0[1]), c(self.0[2]), c(self.0[3]))
    }
}

/// How a robot's shapes are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VisualStyle {
    /// The URDF's own material colours (grey where none is given).
    Solid,
    /// One translucent colour for every shape: the analytic-model ghost.
    Ghost(Rgba),
}

/// The pose of a URDF origin element.
pub fn origin_to_isometry(origin: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = origin.xyz.0;
    let [r, p, yaw] = origin.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

/// A Rerun transform from an isometry.
pub fn transform(iso: &Isometry3<f64>) -> rerun::Transform3D {
    let t = iso.translation.vector;
    let q = iso.rotation.coords; // (x, y, z, w)
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
    )
}

fn material_color(urdf: &UrdfModel, m: Option<&urdf_rs::Material>) -> Rgba {
    let named = |name: &str| {
        urdf.robot
            .materials
            .iter()
            .find(|g| g.name == name)
            .and_then(|g| g.color.as_ref())
    };
    let c = m.and_then(|m| m.color.as_ref().or_else(|| named(&m.name)));
    match c {
        Some(c) => {
            let v = c.rgba.0;
            Rgba([v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32])
        }
        None => Rgba([0.6, 0.6, 0.6, 1.0]),
    }
}

/// Logs every `<visual>` of every link as static shapes under `root/<link>/visual_<i>`,
/// each with its URDF origin as a static transform relative to the link frame.
pub fn log_urdf_visuals(
    rec: &RecordingStream,
    root: &str,
    urdf: &UrdfModel,
    style: VisualStyle,
) -> RecordingStreamResult<()> {
    for link in &urdf.robot.links {
        for (i, vis) in link.visual.iter().enumerate() {
            let path = format!("{root}/{}/visual_{i}", link.name);
            let color = match style {
                VisualStyle::Solid => material_color(urdf, vis.material.as_ref()),
                VisualStyle::Ghost(c) => c,
            }
            .to_rerun();
            let mut pose = origin_to_isometry(&vis.origin);
            match &vis.geometry {
                Geometry::Box { size } => {
                    let h = size.0.map(|v| (v / 2.0) as f32);
                    rec.log_static(
                        path.as_str(),
                        &rerun::Boxes3D::from_half_sizes([(h[0], h[1], h[2])])
                            .with_colors([color])
                            .with_fill_mode(rerun::FillMode::Solid),
                    )?;
                }
                Geometry::Cylinder { radius, length } => {
                    rec.log_static(
                        path.as_str(),
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [*length as f32],
                            [*radius as f32],
                        )
                        .with_colors([color])
                        .with_fill_mode(rerun::FillMode::Solid),
                    )?;
                }
                Geometry::Capsule { radius, length } => {
                    // Rerun's capsule starts at the origin and extends along +z; URDF's is centred.
                    pose *= Translation3::new(0.0, 0.0, -length / 2.0);
                    rec.log_static(
                        path.as_str(),
                        &rerun::Capsules3D::from_lengths_and_radii(
                            [*length as f32],
                            [*radius as f32],
                        )
                        .with_colors([color]),
                    )?;
                }
                Geometry::Sphere { radius } => {
                    rec.log_static(
                        path.as_str(),
                        &rerun::Ellipsoids3D::from_radii([*radius as f32])
                            .with_colors([color])
                            .with_fill_mode(rerun::FillMode::Solid),
                    )?;
                }
                Geometry::Mesh { filename, .. } => {
                    rec.log_static(
                        path.as_str(),
                        &rerun::TextDocument::new(format!("mesh {filename} (not drawn)")),
                    )?;
                }
            }
            rec.log_static(path.as_str(), &transform(&pose))?;
        }
    }
    Ok(())
}
