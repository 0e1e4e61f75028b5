//! A Rapier multibody world built from a validated URDF.

use crate::error::SimError;
use crate::extension::{EngineExtension, ExtensionHooks};
use crate::urdf::UrdfModel;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use rapier3d_urdf::urdf_rs::JointType;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};
use std::collections::HashMap;
use std::sync::Arc;

/// How the world is stepped and set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldOptions {
    /// Physics step (s).
    pub dt: f64,
    /// Rapier solver substeps per step (`num_solver_iterations`); multibody integration
    /// error is first order in `dt / substeps`.
    pub substeps: usize,
    /// Gravity in world coordinates (m/s²), z up.
    pub gravity: [f64; 3],
    /// Make the URDF's root link fixed to the world.
    pub fixed_root: bool,
    /// Let links of one robot collide with each other (adjacent links never do).
    pub self_contacts: bool,
    /// Where the URDF's root frame is placed in the world (m).
    pub root_position: [f64; 3],
    /// Coulomb friction coefficient of every collider (the ground's too).
    pub friction: f64,
    /// Add a fixed ground, the plane z = 0, for robots that stand or roll on it.
    pub ground: bool,
    /// Distance (m) within which the engine makes speculative contacts ahead of touching
    /// (Rapier's `normalized_prediction_distance`, 0.02 m by default). Bodies that move
    /// millimetres per step need far less; every speculative contact on a multibody link
    /// costs a solve with its mass matrix.
    pub prediction_distance: f64,
    /// Softness of contacts between moving bodies: the natural frequency (Hz) and damping
    /// ratio with which the engine pushes a penetration out (Rapier's `contact_softness`,
    /// 30 Hz and 10 by default); contacts with fixed bodies get twice the frequency, as
    /// in Rapier. Softer contacts let bodies sink into each other under load.
    pub contact_softness: [f64; 2],
    /// Reuse a contact pair's contacts on steps where the pair barely moved (Rapier's
    /// `contact_recycling`, on by default): the recycled contact points ride rigidly with
    /// both bodies instead of sliding over their surfaces, which for rolling contacts is
    /// an approximation of its own.
    pub contact_recycling: bool,
}

/// How a URDF's links and joints become Rapier objects where a robot with many small links
/// (an omniwheel's rollers) needs other choices than the defaults, which build every joint
/// as a multibody joint without armature and let every collider touch every other.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Assembly {
    /// Armature (added inertia, kg·m² or kg) on every multibody joint DOF except a free
    /// root's: a numerical stabiliser for very light links (e.g. omniwheel rollers).
    pub joint_armature: f64,
    /// Simulate `continuous` joints whose name starts with this prefix as impulse joints
    /// (full coordinates) instead of multibody joints: splits one large multibody into
    /// several small ones, whose cost grows steeply with their DOF count.
    pub impulse_joint_prefix: Option<&'static str>,
    /// `(prefix, partner)`: colliders of links whose name starts with `prefix` touch only
    /// the link `partner` and the ground — e.g. omniwheel rollers, which otherwise overlap
    /// each other and leave the engine dozens of pairs to filter out every step.
    pub exclusive_contacts: Option<(&'static str, &'static str)>,
}

impl Assembly {
    /// Checks the armature.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.joint_armature.is_finite() && self.joint_armature >= 0.0) {
            return Err(format!(
                "joint_armature = {}: expected a finite number >= 0",
                self.joint_armature
            ));
        }
        Ok(())
    }
}

/// Rapier's default contact softness: 30 Hz, damping ratio 10.
pub const DEFAULT_CONTACT_SOFTNESS: [f64; 2] = [30.0, 10.0];

impl Default for WorldOptions {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            substeps: 4,
            gravity: [0.0, 0.0, -9.81],
            fixed_root: true,
            self_contacts: false,
            root_position: [0.0; 3],
            friction: 0.5,
            ground: false,
            prediction_distance: 0.02,
            contact_softness: DEFAULT_CONTACT_SOFTNESS,
            contact_recycling: true,
        }
    }
}

impl WorldOptions {
    /// Checks the step and substeps.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.1) {
            return Err(format!("dt = {} s: expected 0 < dt <= 0.1", self.dt));
        }
        if !(1..=64).contains(&self.substeps) {
            return Err(format!("substeps = {}: expected 1..=64", self.substeps));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(format!(
                "friction = {}: expected a finite number >= 0",
                self.friction
            ));
        }
        if self.root_position.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "root_position = {:?}: expected finite numbers",
                self.root_position
            ));
        }
        if !(self.prediction_distance.is_finite()
            && self.prediction_distance > 0.0
            && self.prediction_distance <= 0.1)
        {
            return Err(format!(
                "prediction_distance = {}: expected 0 < distance <= 0.1 m",
                self.prediction_distance
            ));
        }
        let [frequency, damping] = self.contact_softness;
        if !(frequency.is_finite() && frequency > 0.0 && frequency <= 1e4) {
            return Err(format!(
                "contact frequency = {frequency} Hz: expected 0 < frequency <= 10000"
            ));
        }
        if !(damping.is_finite() && damping > 0.0 && damping <= 1e3) {
            return Err(format!(
                "contact damping ratio = {damping}: expected 0 < ratio <= 1000"
            ));
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err(format!(
                "gravity = {:?}: expected finite numbers",
                self.gravity
            ));
        }
        Ok(())
    }
}

/// Translational or rotational joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Prismatic: coordinate in metres, effort is a force (N).
    Prismatic,
    /// Revolute or continuous: coordinate in radians, effort is a torque (N·m).
    Revolute,
}

/// How a joint DOF is simulated.
#[derive(Clone, Copy, Debug, PartialEq)]
enum DofHandle {
    /// A multibody joint: coordinate index and DOF index in its multibody.
    Multibody {
        handle: MultibodyJointHandle,
        coord: usize,
        dof: usize,
    },
    /// A revolute impulse joint: the axis in the parent's frame and the child's rotation
    /// relative to the parent at coordinate 0.
    Impulse {
        axis_in_parent: Vector,
        rest: Rotation,
    },
}

/// How a URDF joint went into the engine.
enum InsertedJoint {
    Free,
    Impulse {
        axis_in_parent: Vector,
        rest: Rotation,
    },
    Multibody(Option<MultibodyJointHandle>),
}

/// One actuated or measured degree of freedom of the multibody, found by URDF joint name.
#[derive(Clone, Debug)]
pub struct JointDof {
    /// The URDF joint's name.
    pub name: String,
    /// Prismatic or revolute.
    pub kind: JointKind,
    handle: DofHandle,
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
}

/// The physics plant: Rapier's world plus the URDF's names.
pub struct MultibodyWorld {
    /// The Rapier world (all fields public in Rapier, for advanced use).
    pub physics: PhysicsWorld,
    urdf: Arc<UrdfModel>,
    options: WorldOptions,
    links: Vec<(String, RigidBodyHandle)>,
    joints: HashMap<String, JointDof>,
    efforts: Vec<(JointDof, f64)>,
    wrenches: Vec<(RigidBodyHandle, Vector, Vector)>,
    time: f64,
    steps: u64,
    /// Physics the engine lacks (omniwheel constraints, contact surfaces, torsional
    /// friction), stepped and duplicated without the world naming any.
    extensions: Vec<Box<dyn EngineExtension>>,
}

/// The collision groups [`Assembly::exclusive_contacts`] gives link `name`'s colliders
/// (`None`: the engine's default, everything with everything). The partner and the ground
/// keep group 1, the exclusive links are group 2 and test only group 1, every other link
/// leaves group 1.
fn exclusive_groups(assembly: &Assembly, name: &str) -> Option<InteractionGroups> {
    let (prefix, partner) = assembly.exclusive_contacts?;
    if name == partner {
        None
    } else if name.starts_with(prefix) {
        Some(InteractionGroups::new(
            Group::GROUP_2,
            Group::GROUP_1,
            InteractionTestMode::And,
        ))
    } else {
        Some(InteractionGroups::new(
            Group::ALL.difference(Group::GROUP_1),
            Group::ALL,
            InteractionTestMode::And,
        ))
    }
}

fn glam3(v: Vector3<f64>) -> Vector {
    Vector::new(v.x as Real, v.y as Real, v.z as Real)
}

fn iso(p: &Pose) -> Isometry3<f64> {
    let t = p.translation;
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        )),
    )
}

impl MultibodyWorld {
    /// Builds the world from a validated URDF: every joint becomes a multibody joint,
    /// bodies never sleep, and every passive joint damping is set from `<dynamics damping>`
    /// (0 when absent) instead of Rapier's default 0.1.
    pub fn new(urdf: Arc<UrdfModel>, options: WorldOptions) -> Result<Self, SimError> {
        Self::assembled(urdf, options, Assembly::default())
    }

    /// [`MultibodyWorld::new`] with the URDF assembled as `assembly` says (armature,
    /// impulse joints, exclusive contacts).
    pub fn assembled(
        urdf: Arc<UrdfModel>,
        options: WorldOptions,
        assembly: Assembly,
    ) -> Result<Self, SimError> {
        options
            .validate()
            .and_then(|()| assembly.validate())
            .map_err(|message| SimError::Engine {
                path: urdf.path.clone(),
                message,
            })?;
        let loader = UrdfLoaderOptions {
            make_roots_fixed: options.fixed_root,
            // Wheels and rollers turn more than Rapier's default 45° cap per step allows.
            rigid_body_blueprint: RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .allow_fast_rotation(true),
            enable_joint_collisions: false,
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .friction(options.friction as Real),
            shift: Pose::from_translation(glam3(Vector3::from(options.root_position))),
            ..Default::default()
        };
        let mesh_dir = urdf
            .path
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default();
        let robot = UrdfRobot::from_robot(&urdf.robot, loader, &mesh_dir);
        let link_index: Vec<usize> = robot.links.iter().map(|l| l.urdf_link_index).collect();

        let mut physics = PhysicsWorld {
            gravity: glam3(Vector3::from(options.gravity)),
            ..Default::default()
        };
        physics.integration_parameters.dt = options.dt as Real;
        physics.integration_parameters.num_solver_iterations = options.substeps;
        physics
            .integration_parameters
            .normalized_prediction_distance = options.prediction_distance as Real;
        // One Coulomb friction constraint per contact point: the default "simplified"
        // model adds a twist constraint that would stop a wheel from steering in place.
        physics.integration_parameters.friction_model = FrictionModel::Coulomb;
        let [frequency, damping] = options.contact_softness.map(|v| v as Real);
        let softness = &mut physics.integration_parameters;
        softness.contact_softness.natural_frequency = frequency;
        softness.contact_softness.damping_ratio = damping;
        softness.static_contact_softness.natural_frequency = 2.0 * frequency;
        softness.static_contact_softness.damping_ratio = damping;
        softness.contact_recycling = options.contact_recycling;
        if options.ground {
            let ground = physics
                .bodies
                .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.5)));
            physics.colliders.insert_with_parent(
                ColliderBuilder::cuboid(500.0, 500.0, 0.5).friction(options.friction as Real),
                ground,
                &mut physics.bodies,
            );
        }
        // Insert every link, then every joint: floating joints leave their child a free
        // body (only contacts connect it), continuous joints named with the impulse prefix
        // become impulse joints, the rest multibody joints.
        let link_bodies: Vec<RigidBodyHandle> = robot
            .links
            .into_iter()
            .zip(&link_index)
            .map(|(link, &li)| {
                let body = physics.bodies.insert(link.body);
                let groups = exclusive_groups(&assembly, &urdf.robot.links[li].name);
                for mut co in link.colliders {
                    if let Some(g) = groups {
                        co.collider.set_collision_groups(g);
                    }
                    physics
                        .colliders
                        .insert_with_parent(co.collider, body, &mut physics.bodies);
                }
                body
            })
            .collect();
        let impulse = |uj: &rapier3d_urdf::urdf_rs::Joint| {
            uj.joint_type == JointType::Continuous
                && assembly
                    .impulse_joint_prefix
                    .is_some_and(|p| uj.name.starts_with(p))
        };
        let mut inserted: Vec<(usize, InsertedJoint)> = Vec::new();
        for j in robot.joints {
            let uj = &urdf.robot.joints[j.urdf_joint_index];
            let (b1, b2) = (link_bodies[j.link1], link_bodies[j.link2]);
            let how = if uj.joint_type == JointType::Floating {
                InsertedJoint::Free
            } else if impulse(uj) {
                let rest = physics.bodies[b1].rotation().inverse() * *physics.bodies[b2].rotation();
                let axis_in_parent = j.joint.local_frame1.rotation * Vector::X;
                physics.impulse_joints.insert(b1, b2, j.joint, false);
                InsertedJoint::Impulse {
                    axis_in_parent,
                    rest,
                }
            } else {
                let h = physics.multibody_joints.insert(b1, b2, j.joint, false);
                if let Some((mb, _)) = h.and_then(|h| physics.multibody_joints.get_mut(h)) {
                    mb.set_self_contacts_enabled(options.self_contacts);
                }
                InsertedJoint::Multibody(h)
            };
            inserted.push((j.urdf_joint_index, how));
        }
        let links: Vec<(String, RigidBodyHandle)> = link_bodies
            .iter()
            .zip(&link_index)
            .map(|(h, &i)| (urdf.robot.links[i].name.clone(), *h))
            .collect();
        let body_of = |name: &str| links.iter().find(|(n, _)| n == name).map(|(_, h)| *h);

        let engine_err = |message: String| SimError::Engine {
            path: urdf.path.clone(),
            message,
        };
        // Mass properties are otherwise only computed at the first step: do it now so that
        // the initial state (COM shifts, energy) is right before anything steps.
        for (_, h) in &links {
            if let Some(b) = physics.bodies.get_mut(*h) {
                b.recompute_mass_properties_from_colliders(&physics.colliders);
            }
        }
        // Settle each multibody's root type (fixed or free) so that DOF indices are final,
        // then zero every passive damping (Rapier gives free angular DOFs 0.1) and set the
        // armature of every joint DOF (a free root's six keep none).
        for h in inserted.iter().filter_map(|(_, j)| match j {
            InsertedJoint::Multibody(h) => *h,
            _ => None,
        }) {
            if let Some((mb, _)) = physics.multibody_joints.get_mut(h) {
                mb.forward_kinematics(&physics.bodies, true);
                mb.damping_mut().fill(0.0);
                let root_dofs = mb.root().joint().ndofs();
                let armature = mb.armature_mut();
                for (i, a) in armature.iter_mut().enumerate() {
                    *a = if i < root_dofs {
                        0.0
                    } else {
                        assembly.joint_armature as Real
                    };
                }
            }
        }
        let mut joints = HashMap::new();
        for (ji, how) in &inserted {
            let uj = &urdf.robot.joints[*ji];
            let kind = match uj.joint_type {
                JointType::Prismatic => JointKind::Prismatic,
                JointType::Revolute | JointType::Continuous => JointKind::Revolute,
                _ => continue,
            };
            let parent = body_of(&uj.parent.link)
                .ok_or_else(|| engine_err(format!("parent link of `{}` not created", uj.name)))?;
            let (handle, child) = match how {
                InsertedJoint::Free => continue,
                InsertedJoint::Impulse {
                    axis_in_parent,
                    rest,
                } => (
                    DofHandle::Impulse {
                        axis_in_parent: *axis_in_parent,
                        rest: *rest,
                    },
                    body_of(&uj.child.link).ok_or_else(|| {
                        engine_err(format!("child link of `{}` not created", uj.name))
                    })?,
                ),
                InsertedJoint::Multibody(h) => {
                    let handle = h.ok_or_else(|| {
                        engine_err(format!(
                            "joint `{}` was not created as a multibody joint",
                            uj.name
                        ))
                    })?;
                    let (mb, link_id) =
                        physics.multibody_joints.get_mut(handle).ok_or_else(|| {
                            engine_err(format!("joint `{}` has no multibody", uj.name))
                        })?;
                    let link = mb
                        .link(link_id)
                        .ok_or_else(|| engine_err(format!("joint `{}` has no link", uj.name)))?;
                    let locked = link.joint().data.locked_axes.bits();
                    let coord = (0..6).find(|i| locked & (1 << i) == 0).ok_or_else(|| {
                        engine_err(format!("joint `{}` has no free axis", uj.name))
                    })?;
                    let dof = link.assembly_id();
                    let child = link.rigid_body_handle();
                    let damping = uj.dynamics.as_ref().map(|d| d.damping).unwrap_or(0.0);
                    mb.damping_mut()[dof] = damping as Real;
                    (DofHandle::Multibody { handle, coord, dof }, child)
                }
            };
            joints.insert(
                uj.name.clone(),
                JointDof {
                    name: uj.name.clone(),
                    kind,
                    handle,
                    parent,
                    child,
                },
            );
        }
        Ok(Self {
            physics,
            urdf,
            options,
            links,
            joints,
            efforts: Vec::new(),
            wrenches: Vec::new(),
            time: 0.0,
            steps: 0,
            extensions: Vec::new(),
        })
    }

    /// The links and their bodies, in URDF order.
    pub(crate) fn links(&self) -> &[(String, RigidBodyHandle)] {
        &self.links
    }

    /// The URDF this world was built from.
    pub fn urdf(&self) -> &Arc<UrdfModel> {
        &self.urdf
    }

    /// The options it was built with.
    pub fn options(&self) -> &WorldOptions {
        &self.options
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The moving joint called `name`.
    pub fn joint(&self, name: &str) -> Result<JointDof, SimError> {
        self.joints.get(name).cloned().ok_or_else(|| {
            let why = "a moving (revolute, continuous or prismatic) joint of this name";
            self.urdf.missing("joint", name, why)
        })
    }

    /// Joint coordinate (m or rad).
    pub fn position(&self, j: &JointDof) -> f64 {
        match j.handle {
            DofHandle::Multibody { handle, coord, .. } => self
                .physics
                .multibody_joints
                .get(handle)
                .and_then(|(mb, id)| mb.link(id).map(|l| l.joint().coords()[coord] as f64))
                .unwrap_or(f64::NAN),
            DofHandle::Impulse {
                axis_in_parent,
                rest,
            } => {
                let (p, c) = (
                    &self.physics.bodies[j.parent],
                    &self.physics.bodies[j.child],
                );
                let turn = p.rotation().inverse() * *c.rotation() * rest.inverse();
                let sin_half = Vector::new(turn.x, turn.y, turn.z).dot(axis_in_parent);
                2.0 * (sin_half as f64).atan2(turn.w as f64)
            }
        }
    }

    /// Joint rate (m/s or rad/s).
    pub fn velocity(&self, j: &JointDof) -> f64 {
        match j.handle {
            DofHandle::Multibody { handle, dof, .. } => self
                .physics
                .multibody_joints
                .get(handle)
                .map(|(mb, _)| mb.generalized_velocity()[dof] as f64)
                .unwrap_or(f64::NAN),
            DofHandle::Impulse { .. } => {
                let (p, c) = (
                    &self.physics.bodies[j.parent],
                    &self.physics.bodies[j.child],
                );
                (c.angvel() - p.angvel()).dot(self.joint_axis_world(j)) as f64
            }
        }
    }

    /// Generalised acceleration of the joint computed in the last step's last substep
    /// (multibody joints; NaN for impulse joints, which have no generalised coordinates).
    pub fn acceleration(&self, j: &JointDof) -> f64 {
        match j.handle {
            DofHandle::Multibody { handle, dof, .. } => self
                .physics
                .multibody_joints
                .get(handle)
                .map(|(mb, _)| mb.generalized_acceleration()[dof] as f64)
                .unwrap_or(f64::NAN),
            DofHandle::Impulse { .. } => f64::NAN,
        }
    }

    /// Sets a joint's coordinate and rate, and moves the bodies accordingly (multibody
    /// joints; an impulse joint's child is turned about the joint's axis through its own
    /// centre of mass, which is where an axle-centred wheel has it).
    pub fn set_joint_state(&mut self, j: &JointDof, q: f64, v: f64) {
        match j.handle {
            DofHandle::Multibody { handle, dof, .. } => {
                let current = self.position(j);
                let bodies = &mut self.physics.bodies;
                if let Some((mb, _)) = self.physics.multibody_joints.get_mut(handle) {
                    let mut disp = vec![0.0; mb.ndofs()];
                    disp[dof] = (q - current) as Real;
                    mb.apply_displacements(&disp);
                    mb.generalized_velocity_mut()[dof] = v as Real;
                    mb.forward_kinematics(bodies, false);
                    mb.update_rigid_bodies(bodies, true);
                }
            }
            DofHandle::Impulse {
                axis_in_parent,
                rest,
            } => {
                let parent = self.physics.bodies[j.parent].clone();
                let axis = parent.rotation() * axis_in_parent;
                let turn = Rotation::from_axis_angle(axis_in_parent, q as Real);
                let rot = *parent.rotation() * turn * rest;
                if let Some(c) = self.physics.bodies.get_mut(j.child) {
                    let mut pose = *c.position();
                    let com = c.center_of_mass();
                    pose.rotation = rot;
                    c.set_position(pose, true);
                    // Keep the centre of mass where it was (on the axle).
                    let shift = com - c.center_of_mass();
                    pose.translation += shift;
                    c.set_position(pose, true);
                    c.set_angvel(parent.angvel() + axis * v as Real, true);
                }
            }
        }
    }

    /// Sets the generalised force (N or N·m) on a joint DOF, held until changed. It is
    /// applied as equal and opposite wrenches on the child and parent links (at the same
    /// point for prismatic joints), so no other DOF feels it.
    pub fn set_effort(&mut self, j: &JointDof, effort: f64) {
        if let Some(slot) = self
            .efforts
            .iter_mut()
            .find(|(k, _)| k.handle == j.handle && k.child == j.child)
        {
            slot.1 = effort;
        } else {
            self.efforts.push((j.clone(), effort));
        }
    }

    /// Sets an external wrench on a link, held until changed: a force through its centre of
    /// mass and a torque, both in world coordinates (N, N·m). Returns false if there is no
    /// such link.
    pub fn set_link_wrench(&mut self, link: &str, force: [f64; 3], torque: [f64; 3]) -> bool {
        let Some(h) = self.links.iter().find(|(n, _)| n == link).map(|(_, h)| *h) else {
            return false;
        };
        let (f, t) = (glam3(Vector3::from(force)), glam3(Vector3::from(torque)));
        if let Some(slot) = self.wrenches.iter_mut().find(|(k, _, _)| *k == h) {
            slot.1 = f;
            slot.2 = t;
        } else {
            self.wrenches.push((h, f, t));
        }
        true
    }

    /// Linear velocity of a link's centre of mass and its angular velocity, world frame.
    pub fn link_velocity(&self, link: &str) -> Option<([f64; 3], [f64; 3])> {
        let (_, h) = self.links.iter().find(|(n, _)| n == link)?;
        let b = self.physics.bodies.get(*h)?;
        let (v, w) = (b.linvel(), b.angvel());
        Some((
            [v.x as f64, v.y as f64, v.z as f64],
            [w.x as f64, w.y as f64, w.z as f64],
        ))
    }

    /// World position of a link's centre of mass.
    pub fn link_center_of_mass(&self, link: &str) -> Option<[f64; 3]> {
        let (_, h) = self.links.iter().find(|(n, _)| n == link)?;
        let c = self.physics.bodies.get(*h)?.center_of_mass();
        Some([c.x as f64, c.y as f64, c.z as f64])
    }

    /// Sets a link's pose and velocities (a free-flying root, e.g. the quadrotor): pose of
    /// the link frame, linear velocity of its centre of mass and angular velocity (world).
    pub fn set_root_state(&mut self, pose: &Isometry3<f64>, linvel: [f64; 3], angvel: [f64; 3]) {
        let Some((_, h)) = self.links.first().cloned() else {
            return;
        };
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        let p = Pose::from_parts(
            Vector::new(t.x as Real, t.y as Real, t.z as Real),
            Rotation::from_xyzw(q.i as Real, q.j as Real, q.k as Real, q.w as Real),
        );
        if let Some(b) = self.physics.bodies.get_mut(h) {
            b.set_position(p, true);
            b.set_linvel(glam3(Vector3::from(linvel)), true);
            b.set_angvel(glam3(Vector3::from(angvel)), true);
        }
        let bodies = &self.physics.bodies;
        if let Some(id) = self.physics.multibody_joints.rigid_body_link(h).copied() {
            if let Some(mb) = self
                .physics
                .multibody_joints
                .get_multibody_mut(id.multibody)
            {
                mb.forward_kinematics(bodies, true);
            }
        }
        if let Some(id) = self.physics.multibody_joints.rigid_body_link(h).copied() {
            let bodies = &mut self.physics.bodies;
            if let Some(mb) = self
                .physics
                .multibody_joints
                .get_multibody_mut(id.multibody)
            {
                mb.update_rigid_bodies(bodies, true);
                let v = mb.generalized_velocity_mut();
                let mut v = v;
                if v.len() >= 6 {
                    for i in 0..3 {
                        v[i] = linvel[i] as Real;
                        v[3 + i] = angvel[i] as Real;
                    }
                }
            }
        }
    }

    /// Moves every link for which `moved(name)` holds rigidly by `motion` (world frame:
    /// `pose ← motion · pose`; velocities are rotated with it), then brings every
    /// multibody's coordinates in line with its root body — e.g. to tilt a robot about
    /// the point it stands on.
    pub fn move_links(&mut self, moved: impl Fn(&str) -> bool, motion: &Isometry3<f64>) {
        let t = motion.translation.vector;
        let q = motion.rotation.quaternion();
        let m = Pose::from_parts(
            Vector::new(t.x as Real, t.y as Real, t.z as Real),
            Rotation::from_xyzw(q.i as Real, q.j as Real, q.k as Real, q.w as Real),
        );
        for (name, h) in &self.links {
            if !moved(name) {
                continue;
            }
            if let Some(b) = self.physics.bodies.get_mut(*h) {
                let pose = m * *b.position();
                let (v, w) = (b.linvel(), b.angvel());
                b.set_position(pose, true);
                b.set_linvel(m.rotation * v, true);
                b.set_angvel(m.rotation * w, true);
            }
        }
        self.sync_multibodies();
    }

    /// Sets the velocities of a link's body (centre-of-mass linear, angular; world frame).
    /// Returns false if there is no such link.
    pub fn set_link_velocity(&mut self, link: &str, linvel: [f64; 3], angvel: [f64; 3]) -> bool {
        let Some(h) = self.links.iter().find(|(n, _)| n == link).map(|(_, h)| *h) else {
            return false;
        };
        if let Some(b) = self.physics.bodies.get_mut(h) {
            b.set_linvel(glam3(Vector3::from(linvel)), true);
            b.set_angvel(glam3(Vector3::from(angvel)), true);
        }
        self.sync_multibodies();
        true
    }

    /// Re-reads every multibody's root pose from its rigid body and places its links.
    fn sync_multibodies(&mut self) {
        let roots: Vec<RigidBodyHandle> = self
            .physics
            .multibody_joints
            .multibodies()
            .filter_map(|mb| mb.link(0).map(|l| l.rigid_body_handle()))
            .collect();
        for root in roots {
            let Some(id) = self.physics.multibody_joints.rigid_body_link(root).copied() else {
                continue;
            };
            let bodies = &mut self.physics.bodies;
            if let Some(mb) = self
                .physics
                .multibody_joints
                .get_multibody_mut(id.multibody)
            {
                mb.forward_kinematics(bodies, true);
                mb.update_rigid_bodies(bodies, true);
            }
        }
    }

    /// World-frame unit axis of a joint.
    fn joint_axis_world(&self, j: &JointDof) -> Vector {
        match j.handle {
            DofHandle::Multibody { handle, coord, .. } => {
                let Some((mb, id)) = self.physics.multibody_joints.get(handle) else {
                    return Vector::ZERO;
                };
                let Some(link) = mb.link(id) else {
                    return Vector::ZERO;
                };
                let frame2 = link.joint().data.local_frame2;
                let child = &self.physics.bodies[j.child];
                let axis_local = Vector::ith(coord % 3, 1.0);
                child.position().rotation * (frame2.rotation * axis_local)
            }
            DofHandle::Impulse { axis_in_parent, .. } => {
                self.physics.bodies[j.parent].rotation() * axis_in_parent
            }
        }
    }

    fn apply_efforts(&mut self) {
        for (_, h) in &self.links {
            if let Some(b) = self.physics.bodies.get_mut(*h) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        for (h, f, t) in &self.wrenches {
            if let Some(b) = self.physics.bodies.get_mut(*h) {
                b.add_force(*f, false);
                b.add_torque(*t, false);
            }
        }
        for e in &self.extensions {
            e.apply_forces(&mut self.physics, self.options.dt);
        }
        for k in 0..self.efforts.len() {
            // No clone of the joint (its name is a String): this runs every step.
            let (j, e) = (&self.efforts[k].0, self.efforts[k].1);
            let (child, parent, kind) = (j.child, j.parent, j.kind);
            let axis = self.joint_axis_world(j) * e as Real;
            let point = self.physics.bodies[child].center_of_mass();
            for (body, sign) in [(child, 1.0), (parent, -1.0)] {
                if let Some(b) = self.physics.bodies.get_mut(body) {
                    if !b.is_dynamic() {
                        continue;
                    }
                    match kind {
                        JointKind::Revolute => b.add_torque(axis * sign, false),
                        JointKind::Prismatic => b.add_force_at_point(axis * sign, point, false),
                    }
                }
            }
        }
    }

    /// Adds an engine extension; it acts from the next step on, after those added before.
    pub fn add_extension(&mut self, extension: Box<dyn EngineExtension>) {
        self.extensions.push(extension);
    }

    /// The extensions, in the order they act.
    pub fn extensions(&self) -> &[Box<dyn EngineExtension>] {
        &self.extensions
    }

    /// The first extension of type `E`, if any.
    pub fn extension<E: EngineExtension>(&self) -> Option<&E> {
        self.extensions
            .iter()
            .find_map(|e| e.as_any().downcast_ref())
    }

    /// The first extension of type `E`, mutably, if any.
    pub fn extension_mut<E: EngineExtension>(&mut self) -> Option<&mut E> {
        self.extensions
            .iter_mut()
            .find_map(|e| e.as_any_mut().downcast_mut())
    }

    /// Removes every extension for which `remove` is true.
    pub fn remove_extensions(&mut self, remove: impl Fn(&dyn EngineExtension) -> bool) {
        self.extensions.retain(|e| !remove(e.as_ref()));
    }

    /// Advances one step of `dt`.
    pub fn step(&mut self) {
        self.apply_efforts();
        for e in self.extensions.iter_mut() {
            e.before_step(&mut self.physics);
        }
        if self.extensions.iter().any(|e| e.modifies_contacts()) {
            let hooks = ExtensionHooks(&self.extensions);
            self.physics.step_with_events(&hooks, &());
        } else {
            self.physics.step();
        }
        self.steps += 1;
        self.time = self.steps as f64 * self.options.dt;
    }

    /// The engine's body of a link, for direct access through [`Self::physics`].
    pub fn link_handle(&self, name: &str) -> Option<RigidBodyHandle> {
        self.links.iter().find(|(n, _)| n == name).map(|(_, h)| *h)
    }

    /// World pose of a link's frame.
    pub fn link_pose(&self, name: &str) -> Option<Isometry3<f64>> {
        self.links
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, h)| self.physics.bodies.get(*h))
            .map(|b| iso(b.position()))
    }

    /// World poses of every link, by URDF name.
    pub fn link_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        self.links
            .iter()
            .filter_map(|(n, h)| {
                self.physics
                    .bodies
                    .get(*h)
                    .map(|b| (n.clone(), iso(b.position())))
            })
            .collect()
    }

    /// Total mechanical energy of the dynamic bodies: kinetic plus gravitational
    /// potential (zero at z = 0), from the bodies' own velocities and masses.
    pub fn mechanical_energy(&self) -> f64 {
        let g = self.options.gravity;
        self.physics
            .bodies
            .iter()
            .filter(|(_, b)| b.is_dynamic())
            .map(|(_, b)| {
                let m = b.mass() as f64;
                let c = b.center_of_mass();
                let potential = -m * (g[0] * c.x as f64 + g[1] * c.y as f64 + g[2] * c.z as f64);
                b.kinetic_energy() as f64 + potential
            })
            .sum()
    }

    /// An independent copy of the world (state, efforts and time), for finite differences
    /// or look-ahead. The pipeline's scratch buffers are not state and start empty.
    pub fn duplicate(&self) -> Self {
        let p = &self.physics;
        Self {
            physics: PhysicsWorld {
                gravity: p.gravity,
                integration_parameters: p.integration_parameters,
                physics_pipeline: PhysicsPipeline::new(),
                collision_pipeline: CollisionPipeline::new(),
                islands: p.islands.clone(),
                broad_phase: p.broad_phase.clone(),
                narrow_phase: p.narrow_phase.clone(),
                bodies: p.bodies.clone(),
                colliders: p.colliders.clone(),
                impulse_joints: p.impulse_joints.clone(),
                multibody_joints: p.multibody_joints.clone(),
                soft_bodies: p.soft_bodies.clone(),
                ccd_solver: p.ccd_solver.clone(),
            },
            urdf: self.urdf.clone(),
            options: self.options,
            links: self.links.clone(),
            joints: self.joints.clone(),
            efforts: self.efforts.clone(),
            wrenches: self.wrenches.clone(),
            time: self.time,
            steps: self.steps,
            extensions: self.extensions.iter().map(|e| e.clone_box()).collect(),
        }
    }
}
