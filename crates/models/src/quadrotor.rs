//! The quadrotor as a rigid body with quaternion attitude (the RPG document §7.3.3, eqs. 188–194,
//! with the rotor drag of eq. 8) and the exact zero-order quaternion integration of
//! Appendix B (eq. 204).
//!
//! State `[p (3), v (3), q = (w, x, y, z) (4), ω (3)]`: world position and velocity,
//! attitude `q_WB`, body rates in the body frame. Input `[c, η_x, η_y, η_z]`: mass-normalised
//! collective thrust and body torques. Note on the source: it writes the rates as `_W ω_WB`,
//! but its eq. 193 multiplies them on the right (`q̇ = ½ q ⊗ [0, ω]`) and eq. 191 uses them
//! with the body inertia, i.e. they are body-frame rates; that is how they are used here.

use crate::dynamics::{Dynamics, ModelError, Scalar};

/// Rigid-body parameters of the quadrotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadrotorBody {
    /// Mass (kg).
    pub mass: f64,
    /// Principal inertia `diag(Jx, Jy, Jz)` (kg·m²).
    pub inertia: [f64; 3],
    /// Rotor-drag coefficients `D = diag(dx, dy, dz)` (1/s), eq. 8; zeros for none.
    pub drag: [f64; 3],
    /// Thrust-model coefficient `k_h` (1/m), eq. 13: `c = c_cmd + k_h v_h²`,
    /// `v_h = vᵀ(x_B + y_B)`; 0 for none.
    pub kh: f64,
    /// The two entries `[A₀₁, A₁₀]` of the rotor-drag torque matrix `A` (N·s), eqs. 10, 12:
    /// torque `−A Rᵀ v`; zeros for none.
    pub drag_torque: [f64; 2],
    /// The diagonal of `B` (N·m·s), eqs. 10, 12: torque `−B ω`; zeros for none.
    pub rate_damping: [f64; 3],
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl QuadrotorBody {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(ModelError::Parameter {
                name: "mass",
                value: self.mass,
                expected: "a finite number > 0",
            });
        }
        for &j in &self.inertia {
            if !(j.is_finite() && j > 0.0) {
                return Err(ModelError::Parameter {
                    name: "inertia",
                    value: j,
                    expected: "finite numbers > 0",
                });
            }
        }
        for &d in self.drag.iter().chain(&self.rate_damping).chain([&self.kh]) {
            if !(d.is_finite() && d >= 0.0) {
                return Err(ModelError::Parameter {
                    name: "drag, kh, rate_damping",
                    value: d,
                    expected: "finite numbers >= 0",
                });
            }
        }
        Ok(())
    }
}

/// Rotation matrix of a unit quaternion `(w, x, y, z)`, row-major, generic over the scalar.
pub fn rotation_of<T: Scalar>(q: &[T]) -> [[T; 3]; 3] {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    let one = T::from(1.0);
    let two = T::from(2.0);
    [
        [
            one - two * (y * y + z * z),
            two * (x * y - w * z),
            two * (x * z + w * y),
        ],
        [
            two * (x * y + w * z),
            one - two * (x * x + z * z),
            two * (y * z - w * x),
        ],
        [
            two * (x * z - w * y),
            two * (y * z + w * x),
            one - two * (x * x + y * y),
        ],
    ]
}

impl Dynamics for QuadrotorBody {
    fn state_dim(&self) -> usize {
        13
    }
    fn input_dim(&self) -> usize {
        4
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let v = [x[3], x[4], x[5]];
        let q = &x[6..10];
        let w = [x[10], x[11], x[12]];
        let r = rotation_of(q);
        // (188)
        dx[0] = v[0];
        dx[1] = v[1];
        dx[2] = v[2];
        // (189) with the rotor drag of (8): v̇ = −g z_W + c z_B − R D Rᵀ v, and the thrust
        // model (13): c = c_cmd + k_h v_h², v_h = vᵀ(x_B + y_B).
        let body_v: [T; 3] =
            std::array::from_fn(|i| r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2]);
        let vb: [T; 3] = std::array::from_fn(|i| body_v[i] * self.drag[i]);
        let vh = body_v[0] + body_v[1];
        let c = u[0] + vh * vh * self.kh;
        for i in 0..3 {
            let drag = r[i][0] * vb[0] + r[i][1] * vb[1] + r[i][2] * vb[2];
            dx[3 + i] = r[i][2] * c - drag;
        }
        dx[5] -= T::from(self.gravity);
        // (190)–(194): q̇ = ½ q ⊗ [0, ω].
        let (qw, qx, qy, qz) = (q[0], q[1], q[2], q[3]);
        let h = T::from(0.5);
        dx[6] = h * (-qx * w[0] - qy * w[1] - qz * w[2]);
        dx[7] = h * (qw * w[0] + qy * w[2] - qz * w[1]);
        dx[8] = h * (qw * w[1] + qz * w[0] - qx * w[2]);
        dx[9] = h * (qw * w[2] + qx * w[1] - qy * w[0]);
        // (191) with the rotor-drag torques of (10): ω̇ = J⁻¹ (η − ω × J ω − A Rᵀ v − B ω),
        // A = [[0, A₀₁, 0], [A₁₀, 0, 0], 0] and B diagonal as in (12); τ_g (rotor
        // gyroscopic torque) is zero: the rotors' spin inertia is not modelled.
        let [jx, jy, jz] = self.inertia;
        let [a01, a10] = self.drag_torque;
        let [b0, b1, b2] = self.rate_damping;
        dx[10] = (u[1] - (w[1] * w[2] * (jz - jy)) - body_v[1] * a01 - w[0] * b0) / jx;
        dx[11] = (u[2] - (w[2] * w[0] * (jx - jz)) - body_v[0] * a10 - w[1] * b1) / jy;
        dx[12] = (u[3] - (w[0] * w[1] * (jy - jx)) - w[2] * b2) / jz;
    }
}

/// Eq. 204: exact integration of `q̇ = ½ q ⊗ [0, ω]` over `dt` with constant body rates ω,
/// `q(t + dt) = (I cos(‖ω‖dt/2) + (2/‖ω‖) Λ(ω) sin(‖ω‖dt/2)) q(t)`, which keeps `q` unit
/// without normalisation. Quaternions as `(w, x, y, z)`.
pub fn integrate_quaternion(q: [f64; 4], w: [f64; 3], dt: f64) -> [f64; 4] {
    let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if n * dt < 1e-12 {
        return q;
    }
    let (s, c) = (0.5 * n * dt).sin_cos();
    let k = s / n; // (2/‖ω‖)·sin(·) times the ½ inside Λ.
    let [p, qq, r] = w;
    // Λ(ω) q with Λ = ½ Q̄([0, ω]) of eq. 192 (right multiplication by [0, ω]).
    let lam = |q: &[f64; 4]| {
        [
            -p * q[1] - qq * q[2] - r * q[3],
            p * q[0] + r * q[2] - qq * q[3],
            qq * q[0] - r * q[1] + p * q[3],
            r * q[0] + qq * q[1] - p * q[2],
        ]
    };
    let l = lam(&q);
    [
        c * q[0] + k * l[0],
        c * q[1] + k * l[1],
        c * q[2] + k * l[2],
        c * q[3] + k * l[3],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Quaternion, UnitQuaternion, Vector3};

    #[test]
    fn zero_order_integration_is_exact_and_unit_for_constant_rates() {
        let w = [0.7, -1.9, 3.1];
        let q0 = [0.9, 0.1, -0.3, 0.2];
        let norm = (q0.iter().map(|v| v * v).sum::<f64>()).sqrt();
        let mut q = q0.map(|v| v / norm);
        let start = q;
        let dt = 1e-3;
        for _ in 0..100_000 {
            q = integrate_quaternion(q, w, dt);
        }
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((n - 1.0).abs() < 1e-10, "norm drifted to {n}");
        // Closed form: q(t) = q0 ⊗ exp(ω t / 2) for body rates.
        let t = 100.0;
        let q0 = UnitQuaternion::from_quaternion(Quaternion::new(
            start[0], start[1], start[2], start[3],
        ));
        let wv = Vector3::from(w);
        let expected = q0 * UnitQuaternion::from_scaled_axis(wv * t);
        let got = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
        assert!(
            got.angle_to(&expected) < 1e-8,
            "{}",
            got.angle_to(&expected)
        );
    }

    #[test]
    fn the_model_matches_the_zero_order_integration_and_euler_equations() {
        let body = QuadrotorBody {
            mass: 0.73,
            inertia: [0.007, 0.007, 0.012],
            drag: [0.0; 3],
            kh: 0.0,
            drag_torque: [0.0; 2],
            rate_damping: [0.0; 3],
            gravity: 9.81,
        };
        // Torque-free, thrust = g upright: ṗ = 0 stays, attitude spins at constant ω about z.
        let mut x = vec![0.0f64; 13];
        x[6] = 1.0;
        x[12] = 2.0;
        let u = [9.81, 0.0, 0.0, 0.0];
        let mut dx = vec![0.0f64; 13];
        body.eval(&x, &u, &mut dx);
        assert!(dx[..6].iter().all(|v| v.abs() < 1e-12), "{dx:?}");
        let q1 = integrate_quaternion([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 2.0], 1e-6);
        for i in 0..4 {
            assert!(((q1[i] - x[6 + i]) / 1e-6 - dx[6 + i]).abs() < 1e-5);
        }
        // Euler's equation couples axes with Jx ≠ Jz: ω̇x = −ωy ωz (Jz − Jy)/Jx.
        x[11] = 1.0;
        body.eval(&x, &u, &mut dx);
        assert!((dx[10] + 1.0 * 2.0 * (0.012 - 0.007) / 0.007).abs() < 1e-12);
    }
}
