//! Torsional (spinning) friction of a contact patch, which the engine's point contacts lack.
//!
//! Rapier's contacts are points with Coulomb friction in the tangent plane: a ball standing
//! on the floor can spin about the contact normal with no resistance at all. A real ball
//! flattens into a patch, and Coulomb friction over a patch of radius `a` under uniform
//! pressure resists spin with up to `τ = ⅔ μ N a` (MuJoCo's condim-4 torsional friction
//! is the same idea with a coefficient in metres). [`MultibodyWorld::set_torsional_friction`]
//! applies that torque to a link's contacts with fixed bodies before every step: the normal
//! force `N` is the engine's normal impulse of the previous step over `dt`, `μ` the pair's
//! friction, and below the Coulomb bound the torque is a stiff viscous law (a regularised
//! Coulomb friction) whose slope is a quarter of the largest an explicit step keeps stable
//! for the link's own inertia about the normal.

use crate::error::SimError;
use crate::extension::EngineExtension;
use crate::world::MultibodyWorld;
use rapier3d::prelude::*;

/// One link whose contacts with fixed bodies get torsional friction (an
/// [`EngineExtension`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorsionalFriction {
    body: RigidBodyHandle,
    /// Contact patch radius (m).
    patch_radius: f64,
}

/// Fraction of the explicit stability limit (`c dt / I < 2`) used as the stick slope.
const STICK_FRACTION: f64 = 0.25;

impl MultibodyWorld {
    /// Gives the contacts of `link` with fixed bodies (the ground) torsional friction of a
    /// circular patch of `patch_radius` metres (module docs); 0 removes it.
    pub fn set_torsional_friction(
        &mut self,
        link: &str,
        patch_radius: f64,
    ) -> Result<(), SimError> {
        let err = |message: String| SimError::Engine {
            path: self.urdf().path.clone(),
            message: format!("torsional friction of link `{link}`: {message}"),
        };
        if !(patch_radius.is_finite() && patch_radius >= 0.0) {
            return Err(err(format!(
                "patch_radius must be finite and >= 0, got {patch_radius}"
            )));
        }
        let body = self
            .link_handle(link)
            .ok_or_else(|| err("no such link".into()))?;
        self.remove_extensions(|e| {
            e.as_any()
                .downcast_ref::<TorsionalFriction>()
                .is_some_and(|t| t.body == body)
        });
        if patch_radius > 0.0 {
            self.add_extension(Box::new(TorsionalFriction { body, patch_radius }));
        }
        Ok(())
    }
}

impl EngineExtension for TorsionalFriction {
    fn name(&self) -> &'static str {
        "torsional friction"
    }
    fn apply_forces(&self, physics: &mut PhysicsWorld, dt: f64) {
        let torque = self.torque(physics, dt);
        if let Some(b) = physics.bodies.get_mut(self.body) {
            b.add_torque(torque, false);
        }
    }
}

impl TorsionalFriction {
    /// The torsional friction torque (world, N·m) on the link for this step.
    fn torque(&self, p: &PhysicsWorld, dt: f64) -> Vector {
        let t = self;
        let mut torque = Vector::ZERO;
        let Some(body) = p.bodies.get(t.body) else {
            return torque;
        };
        for &collider in body.colliders() {
            for pair in p.narrow_phase.contact_pairs_with(collider) {
                let other = if pair.collider1 == collider {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let fixed = p
                    .colliders
                    .get(other)
                    .and_then(|c| c.parent())
                    .and_then(|h| p.bodies.get(h))
                    .is_none_or(|b| b.is_fixed());
                if !fixed {
                    continue;
                }
                for m in pair.manifolds() {
                    let impulse: Real = m.points.iter().map(|pt| pt.data.impulse).sum();
                    if impulse <= 0.0 || m.data.solver_contacts.is_empty() {
                        continue;
                    }
                    let normal = m.data.normal;
                    let normal_force = impulse as f64 / dt;
                    let bound = 2.0 / 3.0 * m.data.friction as f64 * normal_force * t.patch_radius;
                    // The body's inertia about the normal, from its world inverse inertia.
                    let inv = body.mass_properties().effective_world_inv_inertia * normal;
                    let inv_n = inv.dot(normal) as f64;
                    if inv_n <= 0.0 {
                        continue;
                    }
                    let slope = STICK_FRACTION * 2.0 / (inv_n * dt);
                    let spin = body.angvel().dot(normal) as f64;
                    let tau = (-slope * spin).clamp(-bound, bound);
                    torque += normal * tau as Real;
                }
            }
        }
        torque
    }
}

#[cfg(test)]
mod tests {
    use crate::urdf::UrdfModel;
    use crate::world::{MultibodyWorld, WorldOptions};
    use std::sync::Arc;

    const BALL: &str = r#"<?xml version="1.0"?>
<robot name="ball">
  <link name="ball">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
  </link>
</robot>
"#;

    /// The ball resting on the floor (friction 1).
    fn ball_on_floor() -> MultibodyWorld {
        let urdf = Arc::new(UrdfModel::parse(BALL, "ball.urdf").unwrap());
        MultibodyWorld::new(
            urdf,
            WorldOptions {
                fixed_root: false,
                ground: true,
                friction: 1.0,
                root_position: [0.0, 0.0, 0.1],
                ..Default::default()
            },
        )
        .unwrap()
    }

    /// The spin rate about the floor normal at `times` of a 1 kg, I = 0.004 ball set
    /// spinning at 5 rad/s on the floor, with the given patch radius.
    fn spin_down(patch_radius: f64, times: &[f64]) -> Vec<f64> {
        let mut world = ball_on_floor();
        world.set_torsional_friction("ball", patch_radius).unwrap();
        world.set_link_velocity("ball", [0.0; 3], [0.0, 0.0, 5.0]);
        times
            .iter()
            .map(|&t| {
                while world.time() < t - 1e-9 {
                    world.step();
                }
                world.link_velocity("ball").unwrap().1[2]
            })
            .collect()
    }

    #[test]
    fn a_patch_stops_a_spinning_ball_at_the_coulomb_rate_and_a_point_never_does() {
        // Closed form: τ = ⅔ μ m g a = ⅔ · 1 · 9.81 · 0.01 = 0.0654 N·m decelerates the
        // spin at τ / I = 16.35 rad/s², so 5 rad/s falls to 2.55 rad/s at 0.15 s and stops
        // at 0.306 s. Tolerance 3%: the normal force lags one step and the ball settles
        // onto the floor over the first steps.
        let w = spin_down(0.01, &[0.15, 0.5]);
        let expected = 5.0 - 2.0 / 3.0 * 9.81 * 0.01 / 0.004 * 0.15;
        assert!(
            (w[0] - expected).abs() < 0.03 * expected,
            "{w:?} vs {expected}"
        );
        assert!(w[1].abs() < 0.01, "{w:?}");
        // The engine's point contact alone: no torsional friction, the spin persists.
        let free = spin_down(0.0, &[0.5]);
        println!(
            "spin at 0.15 s {:.4} rad/s (closed form {expected:.4}), at 0.5 s {:.5}; point contact at 0.5 s {:.4}",
            w[0], w[1], free[0]
        );
        assert!((free[0] - 5.0).abs() < 0.05, "{free:?}");
    }

    #[test]
    fn a_negative_patch_is_an_error_naming_the_link() {
        let mut world = ball_on_floor();
        let e = world.set_torsional_friction("ball", -1.0).unwrap_err();
        assert!(e.to_string().contains("ball") && e.to_string().contains("patch_radius"));
        assert!(world.set_torsional_friction("wheel", 0.01).is_err());
    }
}
