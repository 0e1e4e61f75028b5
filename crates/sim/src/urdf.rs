//! Parsing and validating URDF files.
//!
//! rapier3d-urdf trusts its input (a joint naming a missing link panics inside it; a
//! missing `<inertial>` silently becomes a massless body), so every file goes through
//! [`UrdfModel::load`] first: XML syntax is checked with positions (roxmltree), the
//! document is read by urdf-rs, and then the values are validated one by one, each error
//! naming the file, the element's line and the field. Inertia tensors given in rotated
//! inertial frames are then turned into the link frames, which is how rapier3d-urdf reads
//! them.

use crate::error::{InvalidValue, SimError};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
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
    /// Reads (a file, or a built-in asset named `builtin:<name>`), parses and validates a
    /// URDF document.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let path = path.as_ref().to_path_buf();
        let text = crate::assets::read_text(&path, MAX_URDF_BYTES).map_err(|error| {
            if error.kind() == std::io::ErrorKind::InvalidData {
                SimError::Urdf {
                    path: path.clone(),
                    message: error.to_string(),
                }
            } else {
                SimError::Io {
                    path: path.clone(),
                    error,
                }
            }
        })?;
        Self::parse(&text, path)
    }

    /// [`UrdfModel::load`], with `builtin:<name>` looked up first among `own`, a
    /// downstream crate's own built-in URDFs `(name, text)` (its `include_str!`s).
    pub fn load_among(path: impl AsRef<Path>, own: &[(&str, &str)]) -> Result<Self, SimError> {
        let path = path.as_ref();
        let name = path
            .to_str()
            .and_then(|p| p.strip_prefix(crate::assets::BUILTIN_PREFIX));
        match name.and_then(|n| own.iter().find(|(o, _)| *o == n)) {
            Some((_, text)) => Self::parse(text, path),
            None => Self::load(path),
        }
    }

    /// Parses and validates URDF text; `path` is used in error messages only.
    pub fn parse(text: &str, path: impl Into<PathBuf>) -> Result<Self, SimError> {
        let path = path.into();
        check_depth(text, &path)?;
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
                let element = node.tag_name().name();
                let lines = match element {
                    "link" => Some(&mut link_lines),
                    "joint" => Some(&mut joint_lines),
                    _ => None,
                };
                if let Some(first) = lines.and_then(|l| l.insert(name.to_string(), line)) {
                    // urdf-rs would keep both and the engine and the models could each
                    // read another one.
                    return Err(SimError::Structure {
                        path,
                        line,
                        message: format!(
                            "{element} `{name}` is defined twice, on lines {first} and {line}: names must be unique"
                        ),
                    });
                }
                match element {
                    "link" => {}
                    "joint" => {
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
        let mut model = Self {
            path,
            robot,
            link_lines,
            joint_lines,
        };
        model.validate()?;
        model.express_inertias_in_link_frames();
        Ok(model)
    }

    /// Turns every inertia tensor given in a rotated `<inertial><origin rpy>` frame into the
    /// link frame (`R I Rᵀ`) and zeroes the rotation. rapier3d-urdf takes the tensor as if it
    /// were in the link frame and drops the rotation, so without this a URDF with rotated
    /// inertial frames would simulate the wrong body. Links without a rotation are left
    /// untouched, bit for bit.
    fn express_inertias_in_link_frames(&mut self) {
        for link in &mut self.robot.links {
            let inertial = &mut link.inertial;
            if inertial.origin.rpy.0 == [0.0; 3] {
                continue;
            }
            let (_, r) = pose_parts(&inertial.origin);
            let i = &inertial.inertia;
            let local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            let m = r * local * r.transpose();
            let t = &mut inertial.inertia;
            (t.ixx, t.iyy, t.izz) = (m[(0, 0)], m[(1, 1)], m[(2, 2)]);
            (t.ixy, t.ixz, t.iyz) = (m[(0, 1)], m[(0, 2)], m[(1, 2)]);
            inertial.origin.rpy.0 = [0.0; 3];
        }
    }

    /// 1-based line of the `<link>` element called `name` (0 when unknown).
    pub fn link_line(&self, name: &str) -> u32 {
        self.link_lines.get(name).copied().unwrap_or(0)
    }

    /// 1-based line of the `<joint>` element called `name` (0 when unknown).
    pub fn joint_line(&self, name: &str) -> u32 {
        self.joint_lines.get(name).copied().unwrap_or(0)
    }

    /// A copy of the model with one link's body scaled, for a physics plant whose true
    /// parameters differ from the nominal ones its controller was designed on: the mass by
    /// `mass_scale`, and lengths by `length_scale` — the centre of mass's offset from the
    /// joint and the inertia's lever arms (`I → mass_scale · length_scale² · I`). The
    /// link's shapes and child joints are left as they are (a body as drawn and touched,
    /// whose mass is distributed differently). Errors name the link or the scale.
    pub fn with_link_scaled(
        &self,
        link: &str,
        mass_scale: f64,
        length_scale: f64,
    ) -> Result<Self, SimError> {
        for (field, v) in [("mass_scale", mass_scale), ("length_scale", length_scale)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::Urdf {
                    path: self.path.clone(),
                    message: format!(
                        "scaling link `{link}`: {field} = {v}: expected a finite number > 0"
                    ),
                });
            }
        }
        self.link(link, "it is scaled")?;
        let mut scaled = self.clone();
        if let Some(l) = scaled.robot.links.iter_mut().find(|l| l.name == link) {
            let inertial = &mut l.inertial;
            inertial.mass.value *= mass_scale;
            for c in inertial.origin.xyz.0.iter_mut() {
                *c *= length_scale;
            }
            let k = mass_scale * length_scale * length_scale;
            let i = &mut inertial.inertia;
            for v in [
                &mut i.ixx, &mut i.ixy, &mut i.ixz, &mut i.iyy, &mut i.iyz, &mut i.izz,
            ] {
                *v *= k;
            }
        }
        Ok(scaled)
    }

    /// The link called `name`, or an error saying who needed it.
    pub fn link(&self, name: &str, why: &str) -> Result<&urdf_rs::Link, SimError> {
        let found = self.robot.links.iter().find(|l| l.name == name);
        found.ok_or_else(|| self.missing("link", name, why))
    }

    /// The joint called `name`, or an error saying who needed it.
    pub fn joint(&self, name: &str, why: &str) -> Result<&urdf_rs::Joint, SimError> {
        let found = self.robot.joints.iter().find(|j| j.name == name);
        found.ok_or_else(|| self.missing("joint", name, why))
    }

    /// The error for an `element` (`link` or `joint`) called `name` that this file lacks,
    /// saying `why` it was needed.
    pub fn missing(&self, element: &'static str, name: &str, why: &str) -> SimError {
        SimError::Missing {
            path: self.path.clone(),
            element,
            name: name.to_string(),
            why: why.to_string(),
        }
    }

    /// How far joint `name` may travel either way from zero: the smaller magnitude of its
    /// limits (infinite for a joint without limits or one not in the model).
    pub fn travel(&self, name: &str) -> f64 {
        self.robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| j.limit.lower.abs().min(j.limit.upper.abs()))
            .filter(|l| *l > 0.0)
            .unwrap_or(f64::INFINITY)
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

    /// Mass, centre of mass (in `root`'s frame) and inertia about that centre of `root`
    /// and every link attached to it through fixed joints, recursively.
    pub fn composite(&self, root: &str) -> Result<(f64, Vector3<f64>, Matrix3<f64>), SimError> {
        let mut mass = 0.0;
        let mut first = Vector3::zeros();
        let mut parts = Vec::new();
        for (name, pos, rot) in self.fixed_group(root) {
            let link = self.link(&name, "a rigid group of links")?;
            let (t, r) = pose_parts(&link.inertial.origin);
            let m = link.inertial.mass.value;
            let i = &link.inertial.inertia;
            let local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            let rr = rot * r;
            let c = pos + rot * t;
            parts.push((m, c, rr * local * rr.transpose()));
            mass += m;
            first += m * c;
        }
        let com = if mass > 0.0 {
            first / mass
        } else {
            Vector3::zeros()
        };
        let inertia = parts.iter().fold(Matrix3::zeros(), |acc, (m, c, i)| {
            let d = c - com;
            acc + i + *m * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        });
        Ok((mass, com, inertia))
    }

    /// `root` and the links attached to it through fixed joints, with each link frame's
    /// position and rotation in `root`'s frame.
    fn fixed_group(&self, root: &str) -> Vec<(String, Vector3<f64>, Matrix3<f64>)> {
        let mut frames = vec![(root.to_string(), Vector3::zeros(), Matrix3::identity())];
        let mut i = 0;
        while i < frames.len() {
            let (name, pos, rot) = frames[i].clone();
            for j in self
                .robot
                .joints
                .iter()
                .filter(|j| j.parent.link == name && j.joint_type == JointType::Fixed)
            {
                let (t, r) = pose_parts(&j.origin);
                frames.push((j.child.link.clone(), pos + rot * t, rot * r));
            }
            i += 1;
        }
        frames
    }

    /// The same robot with every link attached to `root` by fixed joints merged into
    /// `root`: one rigid body with the composite inertial and every visual and collision
    /// shape. The engine then simulates a plain rigid body instead of a multibody of fixed
    /// links, which is several times cheaper. Moving joints hanging off merged links are
    /// re-attached to `root`.
    pub fn merged_fixed(&self, root: &str) -> Result<Self, SimError> {
        let group = self.fixed_group(root);
        let (mass, com, inertia) = self.composite(root)?;
        let in_group = |n: &str| group.iter().any(|(g, _, _)| g == n);
        let frame_of = |n: &str| {
            group
                .iter()
                .find(|(g, _, _)| g == n)
                .map(|(_, p, r)| (*p, *r))
        };
        let to_pose = |p: Vector3<f64>, r: Matrix3<f64>| {
            let (roll, pitch, yaw) = nalgebra::Rotation3::from_matrix_unchecked(r).euler_angles();
            urdf_rs::Pose {
                xyz: urdf_rs::Vec3([p.x, p.y, p.z]),
                rpy: urdf_rs::Vec3([roll, pitch, yaw]),
            }
        };
        let mut robot = self.robot.clone();
        let mut merged = self.link(root, "the merge root")?.clone();
        merged.inertial = urdf_rs::Inertial {
            origin: to_pose(com, Matrix3::identity()),
            mass: urdf_rs::Mass { value: mass },
            inertia: urdf_rs::Inertia {
                ixx: inertia[(0, 0)],
                ixy: inertia[(0, 1)],
                ixz: inertia[(0, 2)],
                iyy: inertia[(1, 1)],
                iyz: inertia[(1, 2)],
                izz: inertia[(2, 2)],
            },
        };
        merged.visual.clear();
        merged.collision.clear();
        for (name, pos, rot) in &group {
            let link = self.link(name, "the merge")?;
            for v in &link.visual {
                let (t, r) = pose_parts(&v.origin);
                let mut v = v.clone();
                v.origin = to_pose(pos + rot * t, rot * r);
                merged.visual.push(v);
            }
            for c in &link.collision {
                let (t, r) = pose_parts(&c.origin);
                let mut c = c.clone();
                c.origin = to_pose(pos + rot * t, rot * r);
                merged.collision.push(c);
            }
        }
        robot.links.retain(|l| !in_group(&l.name));
        robot.links.insert(0, merged);
        robot.joints.retain(|j| {
            !(j.joint_type == JointType::Fixed
                && in_group(&j.parent.link)
                && in_group(&j.child.link))
        });
        for j in robot.joints.iter_mut() {
            if in_group(&j.parent.link) && j.parent.link != root {
                if let Some((p, r)) = frame_of(&j.parent.link) {
                    let (t, rr) = pose_parts(&j.origin);
                    j.origin = to_pose(p + r * t, r * rr);
                    j.parent.link = root.to_string();
                }
            }
        }
        Ok(Self {
            path: self.path.clone(),
            robot,
            link_lines: self.link_lines.clone(),
            joint_lines: self.joint_lines.clone(),
        })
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
            if matches!(j.joint_type, JointType::Planar | JointType::Spherical) {
                return Err(SimError::JointType {
                    path: self.path.clone(),
                    line: self.joint_line(&j.name),
                    name: j.name.clone(),
                    found: format!("{:?}", j.joint_type).to_lowercase(),
                    expected:
                        "revolute, continuous, prismatic, fixed or floating (planar and spherical are not simulated)"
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
                if !finite3(&v.1.xyz) || !finite3(&v.1.rpy) {
                    return Err(self.invalid(
                        "link",
                        &l.name,
                        "visual|collision origin",
                        format!("xyz {:?} rpy {:?}", v.1.xyz.0, v.1.rpy.0),
                        "finite numbers",
                    ));
                }
                if !geometry_is_valid(v.0) {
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

/// Translation and rotation matrix of a URDF origin.
fn pose_parts(p: &urdf_rs::Pose) -> (Vector3<f64>, Matrix3<f64>) {
    let [r, pi, y] = p.rpy.0;
    (
        Vector3::from(p.xyz.0),
        UnitQuaternion::from_euler_angles(r, pi, y)
            .to_rotation_matrix()
            .into_inner(),
    )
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

/// The deepest element nesting a URDF file may have. A URDF needs five levels
/// (`robot/link/visual/geometry/mesh`); urdf-rs's deserialiser recurses once per level and
/// overflows the stack at a few thousand, so deeper files are refused first.
pub const MAX_XML_DEPTH: usize = 64;

/// Refuses elements nested deeper than [`MAX_XML_DEPTH`], naming the line of the first.
/// It runs before any tree is built: roxmltree and urdf-rs both recurse once per level, so
/// this uses quick-xml's streaming reader, which does not. Malformed XML is left to
/// roxmltree, which reports it with its position.
fn check_depth(text: &str, path: &std::path::Path) -> Result<(), SimError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0usize;
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    let at = (reader.buffer_position() as usize).min(text.len());
                    let line = text.as_bytes()[..at]
                        .iter()
                        .filter(|&&b| b == b'\n')
                        .count()
                        + 1;
                    return Err(SimError::Structure {
                        path: path.to_path_buf(),
                        line: line as u32,
                        message: format!(
                            "<{}> is nested {depth} elements deep; a URDF needs at most {MAX_XML_DEPTH}",
                            String::from_utf8_lossy(e.name().as_ref())
                        ),
                    });
                }
            }
            Ok(Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(Event::Eof) | Err(_) => return Ok(()),
            Ok(_) => {}
        }
    }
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
    fn merging_fixed_links_keeps_mass_inertia_and_shapes() {
        let text = r#"<robot name="m">
  <link name="a"><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <visual><geometry><box size="1 1 1"/></geometry></visual></link>
  <link name="b"><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <visual><geometry><sphere radius="0.1"/></geometry></visual></link>
  <joint name="f" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1 0 0" rpy="0 0 1.5"/></joint>
</robot>"#;
        let m = UrdfModel::parse(text, "m.urdf").unwrap();
        let (mass, com, j) = m.composite("a").unwrap();
        // Two unit masses 1 m apart: COM halfway, parallel-axis term 2·(0.5)² about y and z.
        assert!((mass - 2.0).abs() < 1e-12 && (com.x - 0.5).abs() < 1e-12);
        assert!((j[(1, 1)] - (0.2 + 0.5)).abs() < 1e-12 && (j[(0, 0)] - 0.2).abs() < 1e-12);
        let merged = m.merged_fixed("a").unwrap();
        assert_eq!(merged.robot.links.len(), 1);
        assert!(merged.robot.joints.is_empty());
        let l = &merged.robot.links[0];
        assert_eq!(l.visual.len(), 2);
        assert!(
            (l.visual[1].origin.xyz.0[0] - 1.0).abs() < 1e-12
                && (l.visual[1].origin.rpy.0[2] - 1.5).abs() < 1e-9
        );
        let (m2, c2, j2) = merged.composite("a").unwrap();
        assert!((m2 - mass).abs() < 1e-12 && (c2 - com).norm() < 1e-12 && (j2 - j).amax() < 1e-12);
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
