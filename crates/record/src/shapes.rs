//! Visual shapes as plain data, drawn as Rerun primitives. The caller turns its own robot
//! description (a URDF, for twinlab) into [`VisualShape`]s; this crate knows no file format.

use nalgebra::{Isometry3, Translation3};
use rerun::{RecordingStream, RecordingStreamResult};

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
    /// Each shape's own colour.
    Solid,
    /// One translucent colour for every shape: the analytic-model ghost.
    Ghost(Rgba),
}

/// A shape's geometry, in its own frame (SI units).
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A box centred on the frame, with these full edge lengths along x, y, z.
    Box {
        /// Edge lengths (m).
        size: [f64; 3],
    },
    /// A cylinder along z, centred on the frame.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A capsule along z, centred on the frame: `length` between the centres of its caps.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A sphere centred on the frame.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file, named but not drawn.
    Mesh {
        /// The file's name as the robot description gives it.
        filename: String,
    },
}

/// One shape of a robot: the link it moves with, its pose in the link's frame, its geometry
/// and colour.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualShape {
    /// The link (the entity `root/<link>` whose pose is logged over time).
    pub link: String,
    /// Its index among the link's shapes (`root/<link>/visual_<index>`).
    pub index: usize,
    /// Its pose relative to the link frame.
    pub origin: Isometry3<f64>,
    /// What it is.
    pub geometry: Geometry,
    /// Its colour, for [`VisualStyle::Solid`].
    pub color: Rgba,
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

/// Logs every shape as static data under `root/<link>/visual_<i>`, each with its origin as
/// a static transform relative to the link frame.
pub fn log_visuals(
    rec: &RecordingStream,
    root: &str,
    shapes: &[VisualShape],
    style: VisualStyle,
) -> RecordingStreamResult<()> {
    for shape in shapes {
        let path = format!("{root}/{}/visual_{}", shape.link, shape.index);
        let color = match style {
            VisualStyle::Solid => shape.color,
            VisualStyle::Ghost(c) => c,
        }
        .to_rerun();
        let mut pose = shape.origin;
        match &shape.geometry {
            Geometry::Box { size } => {
                let h = size.map(|v| (v / 2.0) as f32);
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
                    &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                        .with_colors([color])
                        .with_fill_mode(rerun::FillMode::Solid),
                )?;
            }
            Geometry::Capsule { radius, length } => {
                // Rerun's capsule starts at the origin and extends along +z; this one is centred.
                pose *= Translation3::new(0.0, 0.0, -length / 2.0);
                rec.log_static(
                    path.as_str(),
                    &rerun::Capsules3D::from_lengths_and_radii([*length as f32], [*radius as f32])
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
            Geometry::Mesh { filename } => {
                rec.log_static(
                    path.as_str(),
                    &rerun::TextDocument::new(format!("mesh {filename} (not drawn)")),
                )?;
            }
        }
        rec.log_static(path.as_str(), &transform(&pose))?;
    }
    Ok(())
}
