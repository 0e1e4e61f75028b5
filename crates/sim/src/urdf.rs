//! Parsing and validating URDF files.
//!
//! rapier3d-urdf trusts its input (a joint naming a missing link panics inside it; a
//! missing `<inertial>` silently becomes a massless body), so every file goes through
//! [`UrdfModel::load`] first: XML syntax is checked with positions (roxmltree), the
//! document is read by urdf-rs, and then the values are validated one by one, each error
//! naming the file, the element's line and the field.

use crate::error::{InvalidValue, SimError};
use rapier3d_urdf::urdf_rs::{self, JointType, Robot};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The largest URDF accepted (64 MiB): a ballbot with hundreds of rollers is far below.
pub const MAX_URDF_BYTES: u64 = 64 << 20;

/// A parsed and validated URDF document.
#[derive(Clone, Debug)]
pub struct UrdfModel {
    /// Where it was read from.
    pub path: PathBuf,
    /// The document.
    pub robot: Robot,
    link_lines: HashMap<String, u32>,
    joint_lines: HashMap<String, u32>,
}

impl UrdfModel {
    /// Reads, parses and validates a URDF file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let path = path.as_ref().to_path_buf();
        let io = |source| SimError::Io {
            path: path.clone(),
            source,
        };
        let size = std::fs::metadata(&path).map_err(io)?.len();
        if size > MAX_URDF_BYTES {
            return Err(SimError::Urdf {
                path,
                message: format!(
                    "file is {size} bytes, larger than the {MAX_URDF_BYTES}-byte limit"
                ),
            });
        }
        let text = std::fs::read_to_string(&path).map_err(io)?;
        Self::parse(&text, path)
    }

    /// Parses and validates URDF text; `path` is used in error messages only.
    pub fn parse(text: &str, path: impl Into<PathBuf>) -> Result<Self, SimError> {
        let path = path.into();
        let doc = roxmltree::Document::parse(text).map_err(|e| {
            let pos = e.pos();
            SimError::Xml {
                path: path.clone(),
                line: pos.row,
                column: pos.col,
                message: e.to_string(),
            }
        })?;
        let mut link_lines = HashMap::new();
        let mut joint_lines = HashMap::new();
        for node in doc.root_element().children().filter(|n| n.is_element()) {
            let line = doc.text_pos_at(node.range().start).row;
            if let Some(name) = node.attribute("name") {
                match node.tag_name().name() {
                    "link" => {
                        link_lines.insert(name.to_string(), line);
                    }
                    "joint" => {
                        joint_lines.insert(name.to_string(), line);
                        if let Some(t) = node.attribute("type") {
                            const KNOWN: [&str; 7] = [
                                "revolute",
                                "continuous",
                                "prismatic",
                                "fixed",
                                "floating",
                                "planar",
                                "spherical",
                            ];
                            if !KNOWN.contains(&t) {
                                return Err(SimError::JointType {
                                    path,
                                    line,
                                    name: name.to_string(),
                                    found: format!("of unknown type `{t}`"),
                                    expected: "one of revolute, continuous, prismatic, fixed"
                                        .into(),
                                });
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| SimError::Urdf {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let model = Self {
            path,
            robot,
            link_lines,
            joint_lines,
        };
        model.validate()?;
        Ok(model)
    }

    /// 1-based line of the `<link>` element called `name` (0 when unknown).
    pub fn link_line(&self, name: &str) -> u32 {
        self.link_lines.get(name).copied().unwrap_or(0)
    }

    /// 1-based line of the `<joint>` element called `name` (0 when unknown).
    pub fn joint_line(&self, name: &str) -> u32 {
        self.joint_lines.get(name).copied().unwrap_or(0)
    }

    /// The link called `name`, or an error saying who needed it.
    pub fn link(&self, name: &str, why: &str) -> Result<&urdf_rs::Link, SimError> {
        self.robot
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| SimError::Missing {
                path: self.path.clone(),
                element: "link",
                name: name.to_string(),
                why: why.to_string(),
            })
    }

    /// The joint called `name`, or an error saying who needed it.
    pub fn joint(&self, name: &str, why: &str) -> Result<&urdf_rs::Joint, SimError> {
        self.robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| SimError::Missing {
                path: self.path.clone(),
                element: "joint",
                name: name.to_string(),
                why: why.to_string(),
            })
    }

    /// The joint called `name`, checked to be of one of the `accepted` types.
    pub fn joint_of_type(
        &self,
        name: &str,
        accepted: &[JointType],
        why: &str,
    ) -> Result<&urdf_rs::Joint, SimError> {
        let j = self.joint(name, why)?;
        if !accepted.contains(&j.joint_type) {
            return Err(SimError::JointType {
                path: self.path.clone(),
                line: self.joint_line(name),
                name: name.to_string(),
                found: format!("{:?}", j.joint_type).to_lowercase(),
                expected: accepted
                    .iter()
                    .map(|t| format!("{t:?}").to_lowercase())
                    .collect::<Vec<_>>()
                    .join(" or "),
            });
        }
        Ok(j)
    }

    fn invalid(
        &self,
        element: &'static str,
        name: &str,
        field: &'static str,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> SimError {
        let line = if element == "link" {
            self.link_line(name)
        } else {
            self.joint_line(name)
        };
        SimError::Invalid(Box::new(InvalidValue {
            path: self.path.clone(),
            line,
            element,
            name: name.to_string(),
            field,
            value: value.to_string(),
            expected: expected.into(),
        }))
    }

    fn validate(&self) -> Result<(), SimError> {
        let finite3 = |v: &urdf_rs::Vec3| v.0.iter().all(|c| c.is_finite());
        let mut children = std::collections::HashSet::new();
        for j in &self.robot.joints {
            for (field, link) in [
                ("parent/link", &j.parent.link),
                ("child/link", &j.child.link),
            ] {
                if !self.robot.links.iter().any(|l| &l.name == link) {
                    return Err(self.invalid(
                        "joint",
                        &j.name,
                        field,
                        link,
                        "the name of a <link> in this file",
                    ));
                }
            }
            if !children.insert(j.child.link.clone()) {
                return Err(self.invalid(
                    "joint",
                    &j.name,
                    "child/link",
                    &j.child.link,
                    "a link that is the child of only one joint",
                ));
            }
            if !finite3(&j.origin.xyz) || !finite3(&j.origin.rpy) {
                return Err(self.invalid(
                    "joint",
                    &j.name,
                    "origin",
                    format!("{:?} {:?}", j.origin.xyz.0, j.origin.rpy.0),
                    "finite numbers",
                ));
            }
            let axis = j.axis.xyz.0;
            let norm = axis.iter().map(|c| c * c).sum::<f64>().sqrt();
            let moving = !matches!(j.joint_type, JointType::Fixed);
            if moving && !(norm.is_finite() && norm > 1e-9) {
                return Err(self.invalid(
                    "joint",
                    &j.name,
                    "axis/xyz",
                    format!("{axis:?}"),
                    "a finite, non-zero vector",
                ));
            }
            if matches!(
                j.joint_type,
                JointType::Floating | JointType::Planar | JointType::Spherical
            ) {
                return Err(SimError::JointType {
                    path: self.path.clone(),
                    line: self.joint_line(&j.name),
                    name: j.name.clone(),
                    found: format!("{:?}", j.joint_type).to_lowercase(),
                    expected:
                        "revolute, continuous, prismatic or fixed (the others are not simulated)"
                            .into(),
                });
            }
            if matches!(j.joint_type, JointType::Revolute | JointType::Prismatic) {
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return Err(self.invalid(
                        "joint",
                        &j.name,
                        "limit lower/upper",
                        format!("[{lo}, {hi}]"),
                        "finite numbers with lower <= upper",
                    ));
                }
            }
            if let Some(d) = &j.dynamics {
                if !(d.damping.is_finite() && d.damping >= 0.0) {
                    return Err(self.invalid(
                        "joint",
                        &j.name,
                        "dynamics/damping",
                        d.damping,
                        "a finite number >= 0",
                    ));
                }
            }
        }
        for l in &self.robot.links {
            let i = &l.inertial;
            let m = i.mass.value;
            let is_child = children.contains(&l.name);
            if !m.is_finite() || m < 0.0 {
                return Err(self.invalid(
                    "link",
                    &l.name,
                    "inertial/mass/value",
                    m,
                    "a finite number >= 0",
                ));
            }
            if is_child && m == 0.0 {
                return Err(self.invalid(
                    "link",
                    &l.name,
                    "inertial/mass/value",
                    m,
                    "a moving link needs an <inertial> with mass > 0",
                ));
            }
            if !finite3(&i.origin.xyz) || !finite3(&i.origin.rpy) {
                return Err(self.invalid(
                    "link",
                    &l.name,
                    "inertial/origin",
                    format!("{:?} {:?}", i.origin.xyz.0, i.origin.rpy.0),
                    "finite numbers",
                ));
            }
            let t = &i.inertia;
            let entries = [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
            if entries.iter().any(|v| !v.is_finite()) {
                return Err(self.invalid(
                    "link",
                    &l.name,
                    "inertial/inertia",
                    format!("{entries:?}"),
                    "finite numbers",
                ));
            }
            if m > 0.0 {
                let mat = nalgebra_free_inertia(t);
                if !is_positive_definite(&mat) {
                    return Err(self.invalid(
                        "link",
                        &l.name,
                        "inertial/inertia",
                        format!("{entries:?}"),
                        "a positive-definite inertia tensor",
                    ));
                }
                // Triangle inequality of principal moments (physical realisability), checked
                // on the diagonal of a diagonal tensor.
                if t.ixy == 0.0 && t.ixz == 0.0 && t.iyz == 0.0 {
                    let (a, b, c) = (t.ixx, t.iyy, t.izz);
                    let slack = 1e-9 * (a + b + c);
                    if a + b + slack < c || a + c + slack < b || b + c + slack < a {
                        return Err(self.invalid("link", &l.name, "inertial/inertia", format!("{entries:?}"), "principal moments satisfying the triangle inequality (Ixx + Iyy >= Izz, …)"));
                    }
                }
            }
            for v in l
                .visual
                .iter()
                .map(|v| (&v.geometry, &v.origin))
                .chain(l.collision.iter().map(|c| (&c.geometry, &c.origin)))
            {
                if !finite3(&v.1.xyz) || !finite3(&v.1.rpy) || !geometry_is_valid(v.0) {
                    return Err(self.invalid(
                        "link",
                        &l.name,
                        "visual|collision geometry",
                        format!("{:?}", v.0),
                        "finite, positive dimensions",
                    ));
                }
            }
        }
        Ok(())
    }
}

fn geometry_is_valid(g: &urdf_rs::Geometry) -> bool {
    let pos = |v: f64| v.is_finite() && v >= 0.0;
    match g {
        urdf_rs::Geometry::Box { size } => size.0.iter().all(|&v| pos(v)),
        urdf_rs::Geometry::Cylinder { radius, length }
        | urdf_rs::Geometry::Capsule { radius, length } => pos(*radius) && pos(*length),
        urdf_rs::Geometry::Sphere { radius } => pos(*radius),
        urdf_rs::Geometry::Mesh { scale, .. } => scale
            .map(|s| s.0.iter().all(|v| v.is_finite()))
            .unwrap_or(true),
    }
}

fn nalgebra_free_inertia(t: &urdf_rs::Inertia) -> [[f64; 3]; 3] {
    [
        [t.ixx, t.ixy, t.ixz],
        [t.ixy, t.iyy, t.iyz],
        [t.ixz, t.iyz, t.izz],
    ]
}

/// Sylvester's criterion on a symmetric 3×3 matrix.
fn is_positive_definite(m: &[[f64; 3]; 3]) -> bool {
    let d1 = m[0][0];
    let d2 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let d3 = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    d1 > 0.0 && d2 > 0.0 && d3 > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"<?xml version="1.0"?>
<robot name="t">
  <link name="base"/>
  <link name="arm">
    <inertial><mass value="1.0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="hinge" type="continuous">
    <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
  </joint>
</robot>"#;

    fn err(text: &str) -> String {
        UrdfModel::parse(text, "test.urdf").unwrap_err().to_string()
    }

    #[test]
    fn a_good_file_loads() {
        let m = UrdfModel::parse(GOOD, "test.urdf").unwrap();
        assert_eq!(m.link_line("arm"), 4);
        assert_eq!(m.joint_line("hinge"), 7);
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let e = err(&GOOD.replace("mass value=\"1.0\"", "mass value=\"-2\""));
        assert!(
            e.contains("test.urdf:4") && e.contains("arm") && e.contains("inertial/mass/value"),
            "{e}"
        );
        let e = err(&GOOD.replace("ixx=\"0.1\"", "ixx=\"-0.1\""));
        assert!(e.contains("positive-definite"), "{e}");
        let e = err(&GOOD.replace("<child link=\"arm\"/>", "<child link=\"nope\"/>"));
        assert!(
            e.contains("test.urdf:7") && e.contains("child/link") && e.contains("nope"),
            "{e}"
        );
        let e = err(&GOOD.replace("type=\"continuous\"", "type=\"wobbly\""));
        assert!(e.contains("unknown type `wobbly`"), "{e}");
        let e = err(&GOOD.replace("</robot>", ""));
        assert!(
            e.contains("malformed XML") && e.contains("test.urdf:"),
            "{e}"
        );
        let e = err(&GOOD.replace("<inertial><mass value=\"1.0\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>", ""));
        assert!(e.contains("mass > 0"), "{e}");
        let e = err(&GOOD.replace("axis xyz=\"0 1 0\"", "axis xyz=\"0 0 0\""));
        assert!(e.contains("axis/xyz"), "{e}");
        let e = err(&GOOD.replace("iyy=\"0.1\"", "iyy=\"NaN\""));
        assert!(e.contains("finite"), "{e}");
    }
}
