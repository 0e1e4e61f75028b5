//! Roller contact surfaces that the engine has no primitive for: a surface of revolution
//! about the roller's own axis whose profile is a circular arc, touched by a ball.
//!
//! An omniwheel roller is a barrel: revolve an arc of radius `R`, whose centre lies
//! `a` from the roller's axis, about that axis. With `R = r_w` and `a` the roller axis's
//! distance from the wheel's axle, every roller's surface lies on the wheel's rim circle,
//! so the wheel touches a ball at one constant radius however it turns; a sphere on the
//! roller (`a = 0`) reaches the rim only at the roller's middle and leaves a scalloped
//! envelope. Parry has no barrel shape and a convex-hull barrel is both faceted and ~2×
//! slower to collide, so the roller keeps a bounding collider (any shape that contains the
//! barrel: the engine finds the candidate pair with it) and [`MultibodyWorld::set_roller_surface`]
//! registers the true surface; before the solver sees the pair, a contact-modification
//! hook replaces the bounding collider's contact with the barrel's, computed in closed
//! form: in the meridian half-plane through the ball's centre the profile is a circle, so
//! the closest point, normal and gap follow from one distance. The roller stays a jointed
//! body that the contact force spins; only the contact geometry is computed here.

use crate::error::SimError;
use crate::extension::EngineExtension;
use crate::world::MultibodyWorld;
use nalgebra::{Point3, Vector3};
use rapier3d::prelude::*;
use std::collections::HashMap;

/// A surface of revolution about a roller's axis with a circular-arc profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollerSurface {
    /// The roller's spin axis in its link's frame (unit), through the link's origin.
    pub axis: Vector3<f64>,
    /// Distance (m) of the profile circle's centre from the axis, on the far side from
    /// the contact (0 makes the surface a sphere about the link's origin).
    pub profile_offset: f64,
    /// Radius (m) of the profile circle.
    pub profile_radius: f64,
    /// Half the roller's length along its axis (m): contacts whose point falls beyond
    /// it are dropped (the barrel ends there; the next roller takes over).
    pub half_length: f64,
}

/// A contact between a roller surface and a ball, all in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceContact {
    /// The touching point on the roller's surface.
    pub on_roller: Point3<f64>,
    /// The touching point on the ball's surface.
    pub on_ball: Point3<f64>,
    /// Unit normal out of the roller, towards the ball.
    pub normal: Vector3<f64>,
    /// Signed gap between the surfaces (m; < 0 where they overlap).
    pub gap: f64,
}

impl RollerSurface {
    /// Checks that the surface is well defined.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.axis.norm();
        if !n.is_finite() || (n - 1.0).abs() > 1e-6 {
            return Err(format!("axis must be a unit vector, got {:?}", self.axis));
        }
        if !(self.profile_offset.is_finite() && self.profile_offset >= 0.0) {
            return Err(format!(
                "profile_offset must be finite and >= 0, got {}",
                self.profile_offset
            ));
        }
        if !(self.profile_radius.is_finite() && self.profile_radius > self.profile_offset) {
            return Err(format!(
                "profile_radius must be finite and larger than profile_offset ({}), got {}",
                self.profile_offset, self.profile_radius
            ));
        }
        if self.half_length.is_nan() || self.half_length <= 0.0 {
            return Err(format!("half_length must be > 0, got {}", self.half_length));
        }
        Ok(())
    }

    /// The farthest the surface reaches from the link's origin (m): at the roller's
    /// ends, where the profile circle meets `|along| = half_length`.
    pub fn reach(&self) -> f64 {
        let (a, r) = (self.profile_offset, self.profile_radius);
        let along = self.half_length.min(r);
        let radial = (r * r - along * along).sqrt() - a;
        let middle = r - a;
        (along * along + radial * radial).sqrt().max(middle)
    }

    /// The contact with a ball of `radius` centred at `centre`, the roller's link at
    /// `origin` with its axis along `axis_world`; `None` where the closest point falls
    /// beyond the roller's ends.
    pub fn contact(
        &self,
        origin: &Point3<f64>,
        axis_world: &Vector3<f64>,
        centre: &Point3<f64>,
        radius: f64,
    ) -> Option<SurfaceContact> {
        let d = centre - origin;
        let along = d.dot(axis_world);
        let radial = d - axis_world * along;
        let rho = radial.norm();
        // The meridian half-plane through the ball's centre; on the axis any will do.
        let e = if rho > 1e-12 {
            radial / rho
        } else {
            axis_world
                .cross(&Vector3::x())
                .try_normalize(1e-9)
                .unwrap_or_else(|| axis_world.cross(&Vector3::y()).normalize())
        };
        let profile_centre = origin - e * self.profile_offset;
        let to_ball = centre - profile_centre;
        let distance = to_ball.norm();
        if distance < 1e-12 {
            return None;
        }
        let normal = to_ball / distance;
        let on_roller = profile_centre + normal * self.profile_radius;
        if (on_roller - origin).dot(axis_world).abs() > self.half_length {
            return None;
        }
        Some(SurfaceContact {
            on_roller,
            on_ball: centre - normal * radius,
            normal,
            gap: distance - self.profile_radius - radius,
        })
    }
}

fn na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as Real, v.y as Real, v.z as Real)
}

/// The registered roller surfaces, by the roller collider that bounds each: one
/// [`EngineExtension`] whose contact hook solves every registered pair.
#[derive(Clone, Debug, Default)]
pub struct RollerSurfaces {
    surfaces: HashMap<ColliderHandle, RollerSurface>,
    /// Contacts with a larger gap are dropped (the world's prediction distance, m).
    prediction_distance: f64,
}

/// The contact of collider `roller` (registered with `surface`) and the ball collider
/// `ball`; `None` if `ball` is not a ball or the contact falls beyond the roller.
pub(crate) fn surface_contact(
    colliders: &ColliderSet,
    surface: &RollerSurface,
    roller: ColliderHandle,
    ball: ColliderHandle,
) -> Option<SurfaceContact> {
    let (r, b) = (colliders.get(roller)?, colliders.get(ball)?);
    let radius = b.shape().as_ball()?.radius as f64;
    let pose = r.position();
    let origin = Point3::from(na(pose.translation));
    let axis = na(pose.rotation * glam(&surface.axis));
    let centre = Point3::from(na(b.position().translation));
    surface.contact(&origin, &axis, &centre, radius)
}

impl EngineExtension for RollerSurfaces {
    fn name(&self) -> &'static str {
        "roller surfaces"
    }
    fn modifies_contacts(&self) -> bool {
        !self.surfaces.is_empty()
    }
    /// Replaces a bounding collider's contact by its registered surface's.
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (c1, c2) = (context.collider1, context.collider2);
        let (roller_first, surface, roller, ball) =
            match (self.surfaces.get(&c1), self.surfaces.get(&c2)) {
                (Some(s), _) => (true, s, c1, c2),
                (None, Some(s)) => (false, s, c2, c1),
                (None, None) => return,
            };
        let contact = surface_contact(context.colliders, surface, roller, ball);
        let Some(rigid) = context.rigid_mut() else {
            return;
        };
        let Some(c) = contact.filter(|c| c.gap < self.prediction_distance) else {
            rigid.solver_contacts.clear();
            return;
        };
        if rigid.solver_contacts.is_empty() {
            return;
        }
        rigid.solver_contacts.truncate(1);
        let (p1, p2, n) = if roller_first {
            (c.on_roller, c.on_ball, c.normal)
        } else {
            (c.on_ball, c.on_roller, -c.normal)
        };
        *rigid.normal = glam(&n);
        let sc = &mut rigid.solver_contacts[0];
        sc.anchor1 = glam(&p1.coords);
        sc.anchor2 = glam(&p2.coords);
        sc.dist = c.gap as Real;
    }
}

impl MultibodyWorld {
    /// Gives `link` the contact surface `surface` against balls: every collider of the
    /// link becomes a ball of `bound_radius` about the link's origin, which must contain
    /// the surface (the engine finds candidate pairs with it), and the engine solves the
    /// surface's contact instead (module docs). Pairs with a surface are never recycled
    /// (Rapier re-runs hooked pairs every step).
    pub fn set_roller_surface(
        &mut self,
        link: &str,
        surface: RollerSurface,
        bound_radius: f64,
    ) -> Result<(), SimError> {
        let err = |message: String| SimError::Engine {
            path: self.urdf().path.clone(),
            message: format!("roller surface of link `{link}`: {message}"),
        };
        surface.validate().map_err(err)?;
        let reach = surface.reach();
        if !(bound_radius.is_finite() && bound_radius >= reach) {
            return Err(err(format!(
                "bound_radius {bound_radius} does not contain the surface (it reaches {reach})"
            )));
        }
        let handle = self
            .link_handle(link)
            .ok_or_else(|| err("no such link".into()))?;
        let colliders: Vec<ColliderHandle> = self.physics.bodies[handle].colliders().to_vec();
        for c in colliders {
            if let Some(co) = self.physics.colliders.get_mut(c) {
                co.set_shape(SharedShape::ball(bound_radius as Real));
                co.set_position_wrt_parent(Pose::IDENTITY);
                co.set_active_hooks(co.active_hooks() | ActiveHooks::MODIFY_SOLVER_CONTACTS);
            }
            self.register_roller_surface(c, surface);
        }
        Ok(())
    }

    /// Registers `surface` for `collider` in the roller-surface extension, added on first use.
    fn register_roller_surface(&mut self, collider: ColliderHandle, surface: RollerSurface) {
        let prediction_distance = self.options().prediction_distance;
        match self.extension_mut::<RollerSurfaces>() {
            Some(r) => {
                r.surfaces.insert(collider, surface);
            }
            None => {
                let mut r = RollerSurfaces {
                    surfaces: HashMap::new(),
                    prediction_distance,
                };
                r.surfaces.insert(collider, surface);
                self.add_extension(Box::new(r));
            }
        }
    }

    /// The registered surface of a collider, if any.
    pub(crate) fn roller_surface(&self, collider: ColliderHandle) -> Option<&RollerSurface> {
        self.extension::<RollerSurfaces>()?.surfaces.get(&collider)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn barrel() -> RollerSurface {
        RollerSurface {
            axis: Vector3::y(),
            profile_offset: 0.02,
            profile_radius: 0.05,
            half_length: 0.03,
        }
    }

    #[test]
    fn a_ball_facing_the_roller_touches_its_middle_at_the_profile_radius() {
        let s = barrel();
        // Ball of radius 0.1 centred 0.17 from the profile centre's side: gap 0.02.
        let c = s
            .contact(
                &Point3::origin(),
                &Vector3::y(),
                &Point3::new(0.0, 0.0, 0.15),
                0.1,
            )
            .unwrap();
        assert!((c.gap - (0.17 - 0.05 - 0.1)).abs() < 1e-12);
        assert!((c.normal - Vector3::z()).norm() < 1e-12);
        assert!((c.on_roller.z - 0.03).abs() < 1e-12);
    }

    #[test]
    fn the_barrel_keeps_the_rim_radius_off_its_middle_where_a_sphere_does_not() {
        // Rolling the ball around the profile centre (the wheel's axle) keeps the gap of
        // a barrel constant; a sphere of the same middle radius opens up.
        let s = barrel();
        let sphere = RollerSurface {
            profile_offset: 0.0,
            profile_radius: 0.03,
            half_length: 1.0,
            ..s
        };
        let axle = Point3::new(0.0, 0.0, -0.02);
        for angle in [0.0f64, 0.2, 0.4] {
            let centre = axle + Vector3::new(0.0, angle.sin(), angle.cos()) * 0.16;
            let g = s
                .contact(&Point3::origin(), &Vector3::y(), &centre, 0.1)
                .unwrap()
                .gap;
            assert!((g - 0.01).abs() < 1e-12, "{angle}: {g}");
            let gs = sphere
                .contact(&Point3::origin(), &Vector3::y(), &centre, 0.1)
                .unwrap()
                .gap;
            assert!(angle == 0.0 || gs > g + 1e-4, "{angle}: {gs}");
        }
    }

    #[test]
    fn beyond_the_roller_ends_there_is_no_contact() {
        let s = barrel();
        let axle = Point3::new(0.0, 0.0, -0.02);
        let centre = axle + Vector3::new(0.0, 0.8f64.sin(), 0.8f64.cos()) * 0.16;
        assert!(s
            .contact(&Point3::origin(), &Vector3::y(), &centre, 0.1)
            .is_none());
    }

    #[test]
    fn bad_surfaces_are_named() {
        let mut s = barrel();
        s.profile_radius = 0.01;
        assert!(s.validate().unwrap_err().contains("profile_radius"));
        s = barrel();
        s.axis = Vector3::new(0.0, 2.0, 0.0);
        assert!(s.validate().unwrap_err().contains("axis"));
    }
}
