//! The inverted pendulum on a cart, the course notes §5.2 (equations 5.6–5.8, with the typos of 5.7–5.8 corrected).
//!
//! State `x = [p, θ, ṗ, θ̇]`: cart position along +x, pole tilt from upright (positive
//! when the pole leans towards +x), and their rates. Input `u = [F]`: horizontal force on
//! the cart. The seed measures the pole angle `q2` counter-clockwise from +x with upright at
//! `q2 = π/2`; here `θ = π/2 − q2`. [`seed_accelerations`] is the seed's printed form in its
//! own coordinates, kept as an independent check of [`CartPole`].

use crate::dynamics::Scalar;
use crate::dynamics::{Dynamics, ModelError};
use crate::linearize::{jacobians, Linearization};
use nalgebra::DVector;

/// Physical parameters of the cart-pole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartPoleParams {
    /// Cart mass `m1` (kg).
    pub cart_mass: f64,
    /// Pole mass `m2` (kg).
    pub pole_mass: f64,
    /// Distance from the pivot to the pole's centre of mass, `ℓ` (m).
    pub pivot_to_com: f64,
    /// Pole inertia about its centre of mass around the hinge axis, `Ic` (kg·m²).
    pub pole_inertia: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: f64,
}

impl CartPoleParams {
    /// Checks that every parameter is finite and physically meaningful.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = [
            ("cart_mass", self.cart_mass),
            ("pole_mass", self.pole_mass),
            ("pivot_to_com", self.pivot_to_com),
            ("gravity", self.gravity),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ModelError::Parameter {
                    name,
                    value,
                    expected: "a finite number > 0",
                });
            }
        }
        if !(self.pole_inertia.is_finite() && self.pole_inertia >= 0.0) {
            return Err(ModelError::Parameter {
                name: "pole_inertia",
                value: self.pole_inertia,
                expected: "a finite number >= 0",
            });
        }
        Ok(())
    }

    /// Total mechanical energy `T + V` for state `[p, θ, ṗ, θ̇]`, potential zero at the
    /// pivot height.
    pub fn energy(&self, x: &[f64; 4]) -> f64 {
        let (m1, m2, l, ic, g) = self.unpack();
        let (th, pd, thd) = (x[1], x[2], x[3]);
        let kinetic = 0.5 * (m1 + m2) * pd * pd
            + m2 * l * th.cos() * pd * thd
            + 0.5 * (m2 * l * l + ic) * thd * thd;
        kinetic + m2 * g * l * th.cos()
    }

    fn unpack(&self) -> (f64, f64, f64, f64, f64) {
        (
            self.cart_mass,
            self.pole_mass,
            self.pivot_to_com,
            self.pole_inertia,
            self.gravity,
        )
    }
}

/// The nonlinear cart-pole model (state `[p, θ, ṗ, θ̇]`, input `[F]`).
#[derive(Clone, Copy, Debug)]
pub struct CartPole {
    /// Its parameters.
    pub params: CartPoleParams,
}

impl CartPole {
    /// A model with validated parameters.
    pub fn new(params: CartPoleParams) -> Result<Self, ModelError> {
        params.validate()?;
        Ok(Self { params })
    }

    /// Exact `A`, `B` at `(x, u)` by automatic differentiation.
    pub fn linearize(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<Linearization, ModelError> {
        jacobians::<_, 5>(self, x, u)
    }

    /// The upright equilibrium `x = 0, u = 0`.
    pub fn upright() -> (DVector<f64>, DVector<f64>) {
        (DVector::zeros(4), DVector::zeros(1))
    }
}

impl Dynamics for CartPole {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        1
    }
    /// Mass matrix `M(θ) = [[m1+m2, m2ℓ cos θ], [m2ℓ cos θ, m2ℓ² + Ic]]` and right-hand
    /// side `[F + m2ℓ sin θ θ̇², m2 g ℓ sin θ]` (Lagrange), solved by Cramer's rule.
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let (m1, m2, l, ic, g) = self.params.unpack();
        let (th, pd, thd, f) = (x[1], x[2], x[3], u[0]);
        let (s, c) = (th.sin(), th.cos());
        let m11 = T::from(m1 + m2);
        let m12 = c * (m2 * l);
        let m22 = T::from(m2 * l * l + ic);
        let r1 = f + s * thd * thd * (m2 * l);
        let r2 = s * (m2 * g * l);
        let det = m11 * m22 - m12 * m12;
        dx[0] = pd;
        dx[1] = thd;
        dx[2] = (m22 * r1 - m12 * r2) / det;
        dx[3] = (m11 * r2 - m12 * r1) / det;
    }
}

/// The seed's corrected equation (5.8) in its own coordinates: returns `[q̈1, q̈2]` for
/// cart position `q1`, pole angle `q2` (from +x, counter-clockwise, upright `π/2`), their
/// rates, cart force `u1` and pivot torque `u2`.
pub fn seed_accelerations(p: &CartPoleParams, q2: f64, qd2: f64, u1: f64, u2: f64) -> [f64; 2] {
    let (m1, m2, l, ic, g) = p.unpack();
    let (s, c) = (q2.sin(), q2.cos());
    let d = (m1 + m2) * (m2 * l * l + ic) - m2 * m2 * l * l * s * s;
    let a = u1 + m2 * l * c * qd2 * qd2;
    let b = u2 - m2 * g * l * c;
    [
        ((m2 * l * l + ic) * a + m2 * l * s * b) / d,
        (m2 * l * s * a + (m1 + m2) * b) / d,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linearize::finite_difference_jacobians;

    fn gym() -> CartPoleParams {
        // Gymnasium's cart-pole with a uniform 1 m rod: Ic = m L² / 12.
        CartPoleParams {
            cart_mass: 1.0,
            pole_mass: 0.1,
            pivot_to_com: 0.5,
            pole_inertia: 0.1 / 12.0,
            gravity: 9.81,
        }
    }

    #[test]
    fn agrees_with_the_seed_equation_in_seed_coordinates() {
        let p = gym();
        let m = CartPole::new(p).unwrap();
        for &(th, thd, f) in &[(0.3, -1.0, 2.0), (-1.2, 2.5, -7.0), (2.9, 0.1, 0.0)] {
            let x = DVector::from_vec(vec![0.4, th, -0.2, thd]);
            let dx = m.derivative(&x, &DVector::from_vec(vec![f])).unwrap();
            // θ = π/2 − q2 ⇒ q̇2 = −θ̇, q̈2 = −θ̈.
            let [q1dd, q2dd] =
                seed_accelerations(&p, std::f64::consts::FRAC_PI_2 - th, -thd, f, 0.0);
            assert!((dx[2] - q1dd).abs() < 1e-12, "{} vs {}", dx[2], q1dd);
            assert!((dx[3] + q2dd).abs() < 1e-12, "{} vs {}", dx[3], -q2dd);
        }
    }

    #[test]
    fn automatic_jacobian_matches_finite_differences() {
        let m = CartPole::new(gym()).unwrap();
        let x = DVector::from_vec(vec![0.1, 0.7, -0.3, 1.4]);
        let u = DVector::from_vec(vec![3.0]);
        let exact = m.linearize(&x, &u).unwrap();
        let fd = finite_difference_jacobians(&m, &x, &u, 1e-5).unwrap();
        // Central differences: truncation ~h²·f''' ≈ 1e-10·O(10), rounding ~eps/h ≈ 1e-11.
        assert!((&exact.a - &fd.a).amax() < 1e-7, "{}", &exact.a - &fd.a);
        assert!((&exact.b - &fd.b).amax() < 1e-7);
    }

    #[test]
    fn upright_linearisation_has_the_textbook_entries() {
        let p = gym();
        let m = CartPole::new(p).unwrap();
        let (x0, u0) = CartPole::upright();
        let lin = m.linearize(&x0, &u0).unwrap();
        let (m1, m2, l, ic, g) = p.unpack();
        let d = (m1 + m2) * (m2 * l * l + ic) - (m2 * l).powi(2);
        // Closed form of the upright linearisation.
        assert!((lin.a[(2, 1)] + m2 * m2 * l * l * g / d).abs() < 1e-12);
        assert!((lin.a[(3, 1)] - (m1 + m2) * m2 * g * l / d).abs() < 1e-12);
        assert!((lin.b[(2, 0)] - (m2 * l * l + ic) / d).abs() < 1e-12);
        assert!((lin.b[(3, 0)] + m2 * l / d).abs() < 1e-12);
        assert_eq!(lin.a[(0, 2)], 1.0);
        assert_eq!(lin.a[(1, 3)], 1.0);
    }

    #[test]
    fn invalid_parameters_are_rejected_with_their_name() {
        let mut p = gym();
        p.pole_mass = -1.0;
        let e = CartPole::new(p).unwrap_err();
        assert!(e.to_string().contains("pole_mass"), "{e}");
        p.pole_mass = f64::NAN;
        assert!(CartPole::new(p).is_err());
    }
}
