//! The ballbot's planar model of seed 001 §3.1: a pendulum (the body, point mass `m_p` at
//! distance `L` from the ball centre) on a cart (the ball, mass `m_c`) pushed by the
//! actuating force `F_act = (m_p + m_c) a_ref`:
//!
//! ```text
//! −m_p g sin θ = m_p ẍ cos θ − m_p L θ̈                                   (3.8)
//! (m_p + m_c) a_ref + m_p L θ̈ cos θ − m_p L θ̇² sin θ = (m_p + m_c) ẍ      (3.9)
//! ```
//!
//! State `[θ, θ̇, x, ẋ]` as in the thesis's §4.1, input `[a_ref]`. The sign of θ is the
//! thesis's: with (3.8) a cart accelerating towards +x raises θ, so θ > 0 is the body
//! leaning towards −x. Solved for the accelerations (the thesis prints an inconsistent
//! form, 4.3, and `B`, 4.11; this is (3.8)–(3.9) solved exactly):
//!
//! ```text
//! ẍ = (M a + m_p g sin θ cos θ − m_p L θ̇² sin θ) / (M − m_p cos² θ),  M = m_p + m_c
//! θ̈ = (g sin θ + ẍ cos θ) / L
//! ```
//!
//! The 3D robot is two of these, in the XZ and YZ planes (3.10): [`TwoPlanes`].

use crate::dynamics::{Dynamics, ModelError, Scalar};
use crate::linearize::Linearization;
use nalgebra::DMatrix;

/// Parameters of the planar ballbot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarBallbot {
    /// Body (pendulum) mass m_p (kg).
    pub body_mass: f64,
    /// Ball (cart) mass m_c (kg).
    pub ball_mass: f64,
    /// Ball centre to body centre of mass, L (m).
    pub length: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl PlanarBallbot {
    /// The thesis's constants (§5.2.1): m_c = 0.2 kg, m_p = 3.5 kg, L = 0.5 m, g = 9.806.
    pub fn thesis() -> Self {
        Self {
            body_mass: 3.5,
            ball_mass: 0.2,
            length: 0.5,
            gravity: 9.806,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ModelError> {
        crate::dynamics::check_positive(&[
            ("body_mass", self.body_mass),
            ("ball_mass", self.ball_mass),
            ("length", self.length),
            ("gravity", self.gravity),
        ])
    }

    /// The cart acceleration ẍ for tilt θ, rate θ̇ and input a_ref.
    pub fn cart_acceleration<T: Scalar>(&self, th: T, th_dot: T, a_ref: T) -> T {
        let (mp, m) = (self.body_mass, self.body_mass + self.ball_mass);
        let (s, c) = (th.sin(), th.cos());
        (a_ref * m + s * c * (mp * self.gravity) - th_dot * th_dot * s * (mp * self.length))
            / (T::from(m) - c * c * mp)
    }

    /// The upright linearisation in closed form (derived here from 3.8–3.9):
    /// `θ̈ = g M/(m_c L) θ + M/(m_c L) a`, `ẍ = m_p g/m_c θ + M/m_c a`.
    pub fn upright_linearization(&self) -> Linearization {
        let (mp, mc, l, g) = (self.body_mass, self.ball_mass, self.length, self.gravity);
        let m = mp + mc;
        let mut a = DMatrix::zeros(4, 4);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = g * m / (mc * l);
        a[(2, 3)] = 1.0;
        a[(3, 0)] = mp * g / mc;
        let mut b = DMatrix::zeros(4, 1);
        b[(1, 0)] = m / (mc * l);
        b[(3, 0)] = m / mc;
        Linearization { a, b }
    }
}

impl Dynamics for PlanarBallbot {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let xdd = self.cart_acceleration(x[0], x[1], u[0]);
        dx[0] = x[1];
        dx[1] = (x[0].sin() * self.gravity + xdd * x[0].cos()) / self.length;
        dx[2] = x[3];
        dx[3] = xdd;
    }
}

/// The planar ballbot when the ball's acceleration is the input (speed-controlled wheels
/// that track their references): the body is a pendulum on a pivot accelerating at `a`,
/// `L θ̈ = g sin θ + a cos θ`, `ẍ = a` (the thesis's sign of θ). State `[θ, θ̇, x, ẋ]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationDriven {
    /// Ball centre to body centre of mass (m).
    pub length: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl Dynamics for AccelerationDriven {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        dx[0] = x[1];
        dx[1] = (x[0].sin() * self.gravity + u[0] * x[0].cos()) / self.length;
        dx[2] = x[3];
        dx[3] = u[0];
    }
}

/// The planar ballbot with the ball's and the body's rotational inertia and the wheels'
/// torque as the input (derived here by Lagrange, as in ETH's Rezero report): the ball
/// (mass m_b, inertia I_b, radius r) rolls without slip, the body (mass m_p, inertia I_p
/// about its centre of mass, at L from the ball centre) leans by θ, and the motors put a
/// torque τ on the ball and −τ on the body. Linearised at upright, with `θ_t = −θ` the
/// thesis's sign:
///
/// ```text
/// (m_b + I_b/r² + m_p) ẍ + m_p L θ̈ = τ / r
/// m_p L ẍ + (m_p L² + I_p) θ̈ − m_p g L θ = −τ
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertialPlanar {
    /// Ball mass (kg).
    pub ball_mass: f64,
    /// Ball inertia (kg·m²).
    pub ball_inertia: f64,
    /// Ball radius (m).
    pub ball_radius: f64,
    /// Body mass (kg).
    pub body_mass: f64,
    /// Body inertia about its centre of mass, about the plane's normal (kg·m²).
    pub body_inertia: f64,
    /// Ball centre to body centre of mass (m).
    pub length: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl InertialPlanar {
    /// `A`, `B` at upright for state `[θ_t, θ̇_t, x, ẋ]` (thesis sign) and input τ (N·m).
    pub fn upright_linearization(&self) -> Linearization {
        let (r, mp, l, g) = (self.ball_radius, self.body_mass, self.length, self.gravity);
        let m11 = self.ball_mass + self.ball_inertia / (r * r) + mp;
        let m12 = mp * l;
        let m22 = mp * l * l + self.body_inertia;
        let det = m11 * m22 - m12 * m12;
        // [ẍ, θ̈] = M⁻¹ ([0, m_p g L θ] + [τ/r, −τ]), θ the lean (= −θ_t).
        let inv = [[m22 / det, -m12 / det], [-m12 / det, m11 / det]];
        let g_theta = [inv[0][1] * mp * g * l, inv[1][1] * mp * g * l];
        let g_tau = [inv[0][0] / r - inv[0][1], inv[1][0] / r - inv[1][1]];
        let mut a = DMatrix::zeros(4, 4);
        a[(0, 1)] = 1.0;
        a[(2, 3)] = 1.0;
        // θ_t = −θ: θ̈_t = −θ̈ = −g_θ[1] θ = g_θ[1] θ_t; ẍ = g_θ[0] θ = −g_θ[0] θ_t.
        a[(1, 0)] = g_theta[1];
        a[(3, 0)] = -g_theta[0];
        let mut b = DMatrix::zeros(4, 1);
        b[(1, 0)] = -g_tau[1];
        b[(3, 0)] = g_tau[0];
        Linearization { a, b }
    }
}

/// Either planar model, for code that runs whichever the controller assumes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Planar {
    /// The thesis's force-driven cart (3.8–3.9).
    Thesis(PlanarBallbot),
    /// The acceleration-driven pivot.
    Acceleration(AccelerationDriven),
}

impl Dynamics for Planar {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        match self {
            Planar::Thesis(m) => m.eval(x, u, dx),
            Planar::Acceleration(m) => m.eval(x, u, dx),
        }
    }
}

/// Two decoupled planar ballbots (3.10): state `[θ1, θ̇1, x1, ẋ1, θ2, θ̇2, x2, ẋ2]`, inputs
/// `[a1_ref, a2_ref]`; plane 1 is XZ (x1 = ball x), plane 2 is YZ (x2 = ball y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPlanes(pub Planar);

impl TwoPlanes {
    /// The total tilt α = arcsin √(sin²θ1 + sin²θ2) (3.11).
    pub fn total_tilt(th1: f64, th2: f64) -> f64 {
        (th1.sin().powi(2) + th2.sin().powi(2))
            .sqrt()
            .min(1.0)
            .asin()
    }
}

impl Dynamics for TwoPlanes {
    fn state_dim(&self) -> usize {
        8
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let (first, second) = dx.split_at_mut(4);
        self.0.eval(&x[..4], &u[..1], first);
        self.0.eval(&x[4..], &u[1..], second);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linearize::jacobians;
    use nalgebra::DVector;

    #[test]
    fn the_closed_form_linearisation_is_the_exact_jacobian_and_satisfies_3_8_3_9() {
        let m = PlanarBallbot::thesis();
        m.validate().unwrap();
        let lin = jacobians::<_, 5>(&m, &DVector::zeros(4), &DVector::zeros(1)).unwrap();
        let cf = m.upright_linearization();
        assert!((&lin.a - &cf.a).amax() < 1e-9);
        assert!((&lin.b - &cf.b).amax() < 1e-12);
        // The solved accelerations satisfy the printed equations at an arbitrary state.
        let (th, thd, a) = (0.3, -0.7, 1.9);
        let x = DVector::from_vec(vec![th, thd, 0.0, 0.0]);
        let f = m.derivative(&x, &DVector::from_vec(vec![a])).unwrap();
        let (xdd, thdd) = (f[3], f[1]);
        let (mp, mc, l, g) = (3.5, 0.2, 0.5, 9.806);
        let e38 = -mp * g * th.sin() - (mp * xdd * th.cos() - mp * l * thdd);
        let e39 = (mp + mc) * a + mp * l * thdd * th.cos()
            - mp * l * thd * thd * th.sin()
            - (mp + mc) * xdd;
        assert!(e38.abs() < 1e-12 && e39.abs() < 1e-12, "{e38} {e39}");
        let two = TwoPlanes(Planar::Thesis(m));
        let f2 = two
            .derivative(
                &DVector::from_vec(vec![th, thd, 0.0, 0.0, th, thd, 0.0, 0.0]),
                &DVector::from_vec(vec![a, a]),
            )
            .unwrap();
        assert_eq!(f2.rows(0, 4), f2.rows(4, 4));
        assert!((TwoPlanes::total_tilt(0.1, 0.0) - 0.1).abs() < 1e-12);
    }
}
