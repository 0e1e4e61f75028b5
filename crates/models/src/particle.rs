//! The particle of the course notes §5.1: `p̈ = u/m` (5.1), state `x = [p, v]`, input `[u]` (5.2).
//!
//! Closed forms: under a constant force (5.3–5.4) and under the PD law
//! `u = −kP (p − p*) − kD v` (5.5), whose closed loop `m p̈ + kD ṗ + kP (p − p*) = 0` is a
//! damped oscillator solved here for the under-, critically and over-damped cases.

use crate::dynamics::{Dynamics, ModelError, Scalar};

/// A point mass on a line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Mass (kg).
    pub mass: f64,
}

impl Particle {
    /// A particle with a positive, finite mass.
    pub fn new(mass: f64) -> Result<Self, ModelError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(ModelError::Parameter {
                name: "mass",
                value: mass,
                expected: "a finite number > 0",
            });
        }
        Ok(Self { mass })
    }

    /// Eq. 5.3–5.4: `[p(t), v(t)]` from `[p0, v0]` under the constant force `u`.
    pub fn constant_force(&self, p0: f64, v0: f64, u: f64, t: f64) -> [f64; 2] {
        let a = u / self.mass;
        [p0 + v0 * t + 0.5 * a * t * t, v0 + a * t]
    }

    /// `[p(t), v(t)]` of the continuous PD closed loop towards `target` from `[p0, v0]`.
    pub fn pd_response(&self, kp: f64, kd: f64, target: f64, p0: f64, v0: f64, t: f64) -> [f64; 2] {
        // e = p − p*, ë + 2ζω ė + ω² e = 0.
        let w = (kp / self.mass).sqrt();
        let zeta = kd / (2.0 * (kp * self.mass).sqrt());
        let (e0, de0) = (p0 - target, v0);
        let (e, de) = if (zeta - 1.0).abs() < 1e-9 {
            // Critically damped: e = (c1 + c2 t) e^{−ωt}.
            let (c1, c2) = (e0, de0 + w * e0);
            let ex = (-w * t).exp();
            ((c1 + c2 * t) * ex, (c2 - w * (c1 + c2 * t)) * ex)
        } else if zeta < 1.0 {
            let wd = w * (1.0 - zeta * zeta).sqrt();
            let s = zeta * w;
            let (c1, c2) = (e0, (de0 + s * e0) / wd);
            let ex = (-s * t).exp();
            let (sn, cs) = (wd * t).sin_cos();
            let e = ex * (c1 * cs + c2 * sn);
            let de = ex * (-s * (c1 * cs + c2 * sn) + wd * (-c1 * sn + c2 * cs));
            (e, de)
        } else {
            let r = w * (zeta * zeta - 1.0).sqrt();
            let (l1, l2) = (-zeta * w + r, -zeta * w - r);
            // e = a e^{l1 t} + b e^{l2 t}, a + b = e0, l1 a + l2 b = de0.
            let a = (de0 - l2 * e0) / (l1 - l2);
            let b = e0 - a;
            let (x1, x2) = ((l1 * t).exp(), (l2 * t).exp());
            (a * x1 + b * x2, a * l1 * x1 + b * l2 * x2)
        };
        [target + e, de]
    }
}

impl Dynamics for Particle {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        dx[0] = x[1];
        dx[1] = u[0] / self.mass;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step;
    use nalgebra::DVector;

    #[test]
    fn pd_closed_form_matches_rk4_in_every_damping_regime() {
        let m = Particle::new(2.0).unwrap();
        // ζ = kd / (2√(kp m)) with kp m = 16: ζ = 0.25, 1, 2.5.
        for &(kp, kd) in &[(8.0, 2.0), (8.0, 8.0), (8.0, 20.0)] {
            let mut x = DVector::from_vec(vec![0.0, 0.3]);
            let dt = 1e-3;
            for k in 1..=3000 {
                // The continuous closed loop, input re-evaluated at every RK4 stage.
                let f = |x: &DVector<f64>| {
                    DVector::from_vec(vec![x[1], (-kp * (x[0] - 1.0) - kd * x[1]) / 2.0])
                };
                let k1 = f(&x);
                let k2 = f(&(&x + &k1 * (dt / 2.0)));
                let k3 = f(&(&x + &k2 * (dt / 2.0)));
                let k4 = f(&(&x + &k3 * dt));
                x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
                if k % 500 == 0 {
                    let [p, v] = m.pd_response(kp, kd, 1.0, 0.0, 0.3, k as f64 * dt);
                    assert!(
                        (p - x[0]).abs() < 1e-10 && (v - x[1]).abs() < 1e-10,
                        "kd {kd}: {p} vs {}",
                        x[0]
                    );
                }
            }
        }
    }

    #[test]
    fn constant_force_closed_form_matches_rk4() {
        let m = Particle::new(0.5).unwrap();
        let mut x = DVector::from_vec(vec![0.2, -1.0]);
        let u = DVector::from_element(1, 3.0);
        for _ in 0..100 {
            x = rk4_step(&m, &x, &u, 0.01).unwrap();
        }
        let [p, v] = m.constant_force(0.2, -1.0, 3.0, 1.0);
        assert!((p - x[0]).abs() < 1e-12 && (v - x[1]).abs() < 1e-12);
    }
}
