//! The ballbot's planar model of the thesis §3.1: a pendulum (the body, point mass `m_p` at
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

/// The planar ballbot with the ball's, the body's and the wheels' rotational inertia and
/// the wheels' torque as the input (derived here by Lagrange, as in ETH's Rezero report):
/// the ball (mass m_b, inertia I_b, radius r) rolls without slip, the body (mass m_p,
/// inertia I_p about its centre of mass, at L from the ball centre) leans by θ (towards +x
/// in the XZ plane), the wheels spin relative to the body at `s_i = β_i q̇`, q̇ = ẋ/r − θ̇
/// the ball's rate relative to the body (β_i = M_i·e, M the wheel matrix of 3.28, e the
/// plane's axis), about axles a_i with `a_i·e = α_i`, and the motors put a torque τ on the
/// ball and −τ on the body (generalised forces τ/r on x and −τ on θ). A wheel of axial
/// inertia I_a turns at `α_i θ̇ + s_i` in all; the body's inertia I_p holds its `α_i θ̇`
/// part, which leaves `½ I_w q̇² + C q̇ θ̇` with `I_w = I_a Σ β_i²`, `C = I_a Σ α_i β_i`:
///
/// ```text
/// m11 ẍ + m12 θ̈ − m_p L sin θ θ̇² = τ / r,       m11 = m_b + I_b/r² + m_p + I_w/r²
/// m12 ẍ + m22 θ̈ − m_p g L sin θ  = −τ,          m12 = m_p L cos θ + (C − I_w)/r
///                                                m22 = m_p L² + I_p + I_w − 2C
/// ```
///
/// As a [`Dynamics`] the state is `[θ_t, θ̇_t, x, ẋ]` with the thesis's sign `θ_t = −θ`
/// and the input `[τ]` (N·m).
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
    /// The wheels' inertia on the ball's rate relative to the body, `I_w` above (kg·m²);
    /// 0 (with `wheel_coupling` 0) leaves the wheels' spin out.
    pub wheel_inertia: f64,
    /// The wheels' coupling of that rate with the lean rate, `C` above (kg·m²).
    pub wheel_coupling: f64,
}

impl InertialPlanar {
    /// The mass matrix at lean θ: `[[m11, m12], [m12, m22]]` for `[ẍ, θ̈]`.
    fn mass_matrix<T: Scalar>(&self, th: T) -> (f64, T, f64) {
        let (r, mp, l, iw, c) = (
            self.ball_radius,
            self.body_mass,
            self.length,
            self.wheel_inertia,
            self.wheel_coupling,
        );
        let m11 = self.ball_mass + self.ball_inertia / (r * r) + mp + iw / (r * r);
        let m12 = th.cos() * (mp * l) + T::from((c - iw) / r);
        let m22 = mp * l * l + self.body_inertia + iw - 2.0 * c;
        (m11, m12, m22)
    }

    /// `A`, `B` at upright for state `[θ_t, θ̇_t, x, ẋ]` (thesis sign) and input τ (N·m),
    /// in closed form.
    pub fn upright_linearization(&self) -> Linearization {
        let (r, mp, l, g) = (self.ball_radius, self.body_mass, self.length, self.gravity);
        let (m11, m12, m22) = self.mass_matrix(0.0);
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

impl Dynamics for InertialPlanar {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let (r, mp, l, g) = (self.ball_radius, self.body_mass, self.length, self.gravity);
        // The lean θ = −θ_t and its rate.
        let (th, th_dot) = (-x[0], -x[1]);
        let (m11, m12, m22) = self.mass_matrix(th);
        let s = th.sin();
        let f1 = u[0] * (1.0 / r) + s * th_dot * th_dot * (mp * l);
        let f2 = -u[0] + s * (mp * g * l);
        let det = -(m12 * m12) + m11 * m22;
        let x_dd = (f1 * m22 - m12 * f2) / det;
        let th_dd = (f2 * m11 - m12 * f1) / det;
        dx[0] = x[1];
        dx[1] = -th_dd;
        dx[2] = x[3];
        dx[3] = x_dd;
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

    fn rezero_like(wheel_inertia: f64) -> InertialPlanar {
        // A wheel pair with β = −2.2 α: C = I_w / (−2.2).
        InertialPlanar {
            ball_mass: 0.2,
            ball_inertia: 2.0 / 3.0 * 0.2 * 0.11 * 0.11,
            ball_radius: 0.11,
            body_mass: 4.45,
            body_inertia: 0.5,
            length: 0.46,
            gravity: 9.81,
            wheel_inertia,
            wheel_coupling: -wheel_inertia / 2.2,
        }
    }

    #[test]
    fn the_inertial_models_closed_form_linearisation_is_its_exact_jacobian() {
        for iw in [0.0, 3e-3] {
            let m = rezero_like(iw);
            let lin = jacobians::<_, 5>(&m, &DVector::zeros(4), &DVector::zeros(1)).unwrap();
            let cf = m.upright_linearization();
            assert!((&lin.a - &cf.a).amax() < 1e-9, "{iw}");
            assert!((&lin.b - &cf.b).amax() < 1e-9, "{iw}");
        }
        // The wheels' inertia slows the lean: it resists the relative rolling a fall needs.
        let (bare, wheeled) = (
            rezero_like(0.0).upright_linearization(),
            rezero_like(3e-3).upright_linearization(),
        );
        assert!(wheeled.a[(1, 0)] < bare.a[(1, 0)]);
    }

    #[test]
    fn the_inertial_model_conserves_its_energy_without_torque() {
        // T = ½ m11 ẋ² + m12(θ) ẋ θ̇ + ½ m22 θ̇², V = m_p g L cos θ (the wheel terms expand
        // `½ I_w q̇² + C q̇ θ̇` with q̇ = ẋ/r − θ̇ into m11, m12, m22): the equations come from
        // this Lagrangian, so with τ = 0 a fine RK4 run keeps T + V, from 0.3 rad to a fall
        // of more than a radian.
        let m = rezero_like(3e-3);
        let energy = |x: &DVector<f64>| {
            let (th, thd, xd) = (-x[0], -x[1], x[3]);
            let (m11, m12, m22) = m.mass_matrix(th);
            0.5 * m11 * xd * xd
                + m12 * xd * thd
                + 0.5 * m22 * thd * thd
                + m.body_mass * m.gravity * m.length * th.cos()
        };
        let mut x = DVector::from_vec(vec![-0.3, 0.2, 0.0, 0.1]);
        let u = DVector::zeros(1);
        let e0 = energy(&x);
        for _ in 0..600 {
            x = crate::integrate::rk4_step(&m, &x, &u, 1e-3).unwrap();
        }
        assert!(x[0].abs() > 1.0, "it falls: {}", x[0]);
        assert!(
            (energy(&x) - e0).abs() < 1e-8 * e0.abs(),
            "{} {}",
            energy(&x),
            e0
        );
    }
}
