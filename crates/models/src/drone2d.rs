//! The planar (2D) drone of the course notes §5.4 (eqs. 5.18–5.30) and its hover linearisation
//! (5.43–5.48).
//!
//! State `[x, y, θ, ẋ, ẏ, θ̇]` (y up, θ counter-clockwise), input `u1 = F1 + F2` (total
//! thrust), `u2 = (F2 − F1) L` (torque), rotor 2 on the +x side:
//! `ẍ = −(u1/m) sin θ`, `ÿ = (u1/m) cos θ − g`, `θ̈ = u2 / I`.

use crate::dynamics::{Dynamics, ModelError, Scalar};
use crate::linearize::Linearization;
use nalgebra::DMatrix;

/// Parameters of the planar drone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarDrone {
    /// Mass (kg).
    pub mass: f64,
    /// Moment of inertia about the axis normal to the plane (kg·m²).
    pub inertia: f64,
    /// Rotor distance from the centre of mass (m).
    pub arm: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl PlanarDrone {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ModelError> {
        crate::dynamics::check_positive(&[
            ("mass", self.mass),
            ("inertia", self.inertia),
            ("arm", self.arm),
            ("gravity", self.gravity),
        ])
    }

    /// `[u1, u2]` from the two rotor thrusts `F1` (−x side), `F2` (+x side).
    pub fn inputs_of(&self, f1: f64, f2: f64) -> [f64; 2] {
        [f1 + f2, (f2 - f1) * self.arm]
    }

    /// The hover linearisation as printed (5.47–5.48), around `u0 = [m g, 0]`: ones on the
    /// position–velocity couplings, `∂ẍ/∂θ = −g`; `B` with `1/m` at `(ÿ, u1)` and `1/I` at
    /// `(θ̈, u2)`.
    pub fn hover_linearization(&self) -> Linearization {
        let mut a = DMatrix::zeros(6, 6);
        a[(0, 3)] = 1.0;
        a[(1, 4)] = 1.0;
        a[(2, 5)] = 1.0;
        a[(3, 2)] = -self.gravity;
        let mut b = DMatrix::zeros(6, 2);
        b[(4, 0)] = 1.0 / self.mass;
        b[(5, 1)] = 1.0 / self.inertia;
        Linearization { a, b }
    }
}

impl Dynamics for PlanarDrone {
    fn state_dim(&self) -> usize {
        6
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let th = x[2];
        let per_mass = u[0] / self.mass;
        dx[0] = x[3];
        dx[1] = x[4];
        dx[2] = x[5];
        dx[3] = -(per_mass * th.sin());
        dx[4] = per_mass * th.cos() - T::from(self.gravity);
        dx[5] = u[1] / self.inertia;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linearize::jacobians;
    use nalgebra::DVector;

    #[test]
    fn printed_hover_linearisation_equals_the_exact_jacobians() {
        let d = PlanarDrone {
            mass: 0.73,
            inertia: 0.007,
            arm: 0.12,
            gravity: 9.81,
        };
        d.validate().unwrap();
        let x0 = DVector::from_vec(vec![1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        let u0 = DVector::from_vec(vec![d.mass * d.gravity, 0.0]);
        let exact = jacobians::<_, 8>(&d, &x0, &u0).unwrap();
        let printed = d.hover_linearization();
        assert!((exact.a - printed.a).amax() < 1e-12);
        assert!((exact.b - printed.b).amax() < 1e-12);
        // At hover the drone is in equilibrium.
        let f = d.derivative(&x0, &u0).unwrap();
        assert!(f.amax() < 1e-12);
        assert!(PlanarDrone { arm: 0.0, ..d }.validate().is_err());
    }
}
