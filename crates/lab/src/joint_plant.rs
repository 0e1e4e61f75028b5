//! A Rapier multibody seen in joint space: the generic physics plant.
//!
//! State `[q_1 … q_n, q̇_1 … q̇_n]` of the named joints, input the generalised forces on
//! the actuated joints, held until the next input. Every robot whose state is a set of
//! joint coordinates (cart-pole, particle) is one of these.

use crate::twin::Plant;
use nalgebra::DVector;
use std::sync::Arc;
use twinlab_sim::{JointDof, MultibodyWorld, SimError, UrdfModel, WorldOptions};

/// A joint-space view of a multibody world.
pub struct JointSpacePlant {
    /// The world (public for inspection, energy, duplication).
    pub world: MultibodyWorld,
    joints: Vec<JointDof>,
    actuated: Vec<JointDof>,
    /// Viscous friction per measured joint (empty: none), applied as an effort `−c q̇`
    /// set at the start of every step.
    damping: Vec<f64>,
    input: Vec<f64>,
}

impl JointSpacePlant {
    /// Builds the world from `urdf`, measures `joints` and actuates `actuated`, starting
    /// from `x0 = [q…, q̇…]`.
    pub fn new(
        urdf: Arc<UrdfModel>,
        options: WorldOptions,
        joints: &[&str],
        actuated: &[&str],
        x0: &DVector<f64>,
    ) -> Result<Self, SimError> {
        let world = MultibodyWorld::new(urdf, options)?;
        let dofs = |names: &[&str]| -> Result<Vec<_>, SimError> {
            names.iter().map(|j| world.joint(j)).collect()
        };
        let joints = dofs(joints)?;
        let actuated = dofs(actuated)?;
        let mut plant = Self {
            input: vec![0.0; actuated.len()],
            world,
            joints,
            actuated,
            damping: Vec::new(),
        };
        plant.set_state(x0);
        Ok(plant)
    }

    /// The plant with viscous friction `damping[i]` on measured joint `i` (N·s/m or
    /// N·m·s/rad); all zero leaves it without.
    pub fn with_damping(mut self, damping: &[f64]) -> Self {
        self.damping = if damping.iter().all(|c| *c == 0.0) {
            Vec::new()
        } else {
            damping.to_vec()
        };
        self
    }

    /// Sets joint coordinates and rates from `x = [q…, q̇…]`.
    pub fn set_state(&mut self, x: &DVector<f64>) {
        let n = self.joints.len();
        for (i, j) in self.joints.clone().iter().enumerate() {
            self.world.set_joint_state(j, x[i], x[n + i]);
        }
    }

    /// Generalised accelerations of the measured joints in the last substep.
    pub fn accelerations(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| self.world.acceleration(j))
            .collect()
    }

    /// An independent copy (state, inputs, time), e.g. for finite differences.
    pub fn duplicate(&self) -> Self {
        Self {
            world: self.world.duplicate(),
            joints: self.joints.clone(),
            actuated: self.actuated.clone(),
            damping: self.damping.clone(),
            input: self.input.clone(),
        }
    }
}

impl Plant for JointSpacePlant {
    fn state(&self) -> DVector<f64> {
        let q = self.joints.iter().map(|j| self.world.position(j));
        let v = self.joints.iter().map(|j| self.world.velocity(j));
        DVector::from_iterator(2 * self.joints.len(), q.chain(v))
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        for (slot, e) in self.input.iter_mut().zip(u.iter()) {
            *slot = *e;
        }
        if self.damping.is_empty() {
            for (j, e) in self.actuated.clone().iter().zip(u.iter()) {
                self.world.set_effort(j, *e);
            }
        }
    }
    fn step(&mut self) {
        if !self.damping.is_empty() {
            for (j, c) in self.joints.clone().iter().zip(&self.damping) {
                let drive = self
                    .actuated
                    .iter()
                    .position(|a| a.name == j.name)
                    .map_or(0.0, |k| self.input[k]);
                let v = self.world.velocity(j);
                self.world.set_effort(j, drive - c * v);
            }
        }
        self.world.step();
    }
    fn world(&self) -> Option<&MultibodyWorld> {
        Some(&self.world)
    }
}
