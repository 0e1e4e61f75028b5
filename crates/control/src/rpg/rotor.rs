//! Single-rotor model: thrust and drag torque as quadratic polynomials of the motor command
//! `u ∈ [−1, 1]` (the RPG document eqs. 3–4), and κ(f) = τ(u(f)) / f (eq. 5).

use serde::{Deserialize, Serialize};

/// Coefficients `[k2, k1, k0]` of the thrust `f(u) = k2 u² + k1 u + k0` and drag torque
/// `τ(u) = k2 u² + k1 u + k0` polynomials.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RotorModel {
    /// Thrust polynomial (N).
    pub thrust: [f64; 3],
    /// Drag-torque polynomial (N·m).
    pub torque: [f64; 3],
}

impl RotorModel {
    /// Thrust for motor command `u` (eq. 3).
    pub fn thrust_of(&self, u: f64) -> f64 {
        let [a, b, c] = self.thrust;
        a * u * u + b * u + c
    }

    /// Drag torque for motor command `u` (eq. 4).
    pub fn torque_of(&self, u: f64) -> f64 {
        let [a, b, c] = self.torque;
        a * u * u + b * u + c
    }

    /// The motor command that produces thrust `f` (the positive root of eq. 3).
    pub fn command_for(&self, f: f64) -> f64 {
        let [a, b, c] = self.thrust;
        if a.abs() < 1e-15 {
            return (f - c) / b;
        }
        let disc = (b * b - 4.0 * a * (c - f)).max(0.0);
        (-b + disc.sqrt()) / (2.0 * a)
    }

    /// dτ/df at thrust `f`: the drag torque's slope along the thrust curve, `τ'(u) / f'(u)`
    /// at `u = command_for(f)`. Around a thrust where the rotors' torques cancel (hover),
    /// a thrust change δf turns into yaw torque at this slope, not at τ/f.
    pub fn torque_slope(&self, f: f64) -> f64 {
        let u = self.command_for(f);
        let ([a, b, _], [ta, tb, _]) = (self.thrust, self.torque);
        (2.0 * ta * u + tb) / (2.0 * a * u + b)
    }

    /// κ(f): drag torque per unit thrust at thrust `f` (eq. 5). The fitted polynomials
    /// need not give τ = 0 at f = 0, so κ grows without bound as f → 0; below 1% of the
    /// maximum thrust (where no rotor is run) it is held at its value there.
    pub fn kappa(&self, f: f64) -> f64 {
        let floor = 0.01 * self.thrust_of(1.0).abs().max(1e-9);
        let f = f.max(floor);
        self.torque_of(self.command_for(f)) / f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotor() -> RotorModel {
        // Quadratic through f(1) = 8 N with a small linear term, and τ ≈ 0.016 f.
        RotorModel {
            thrust: [7.0, 1.2, -0.2],
            torque: [0.1, 0.025, -0.003],
        }
    }

    #[test]
    fn the_torque_slope_is_the_derivative_of_kappa_times_thrust() {
        // Central differences of τ(f) = κ(f) f, an independent route through eq. 5; the
        // step 1e-5 N gives a truncation error ~1e-10 on these smooth curves.
        let r = rotor();
        for f in [1.0, 2.0, 4.0, 7.5] {
            let h = 1e-5;
            let tau = |f: f64| r.kappa(f) * f;
            let numeric = (tau(f + h) - tau(f - h)) / (2.0 * h);
            assert!(
                (r.torque_slope(f) - numeric).abs() < 1e-8,
                "f {f}: {} vs {numeric}",
                r.torque_slope(f)
            );
            // It is not τ/f: the curve does not pass through the origin's ray.
            assert!((r.torque_slope(f) - r.kappa(f)).abs() > 1e-4, "f {f}");
        }
    }

    #[test]
    fn command_inverts_thrust() {
        let r = rotor();
        for &f in &[0.0, 0.5, 2.0, 7.9] {
            let u = r.command_for(f);
            assert!((r.thrust_of(u) - f).abs() < 1e-12, "f {f}");
        }
    }

    #[test]
    fn kappa_is_torque_over_thrust_and_finite_near_zero() {
        let r = rotor();
        for &f in &[0.5, 3.0, 7.5] {
            assert!((r.kappa(f) * f - r.torque_of(r.command_for(f))).abs() < 1e-12);
        }
        // It varies with thrust (the point of eq. 5) …
        assert!((r.kappa(0.5) - r.kappa(7.5)).abs() > 1e-4);
        // … and stays finite where the polynomials do not pass through the origin.
        assert!(r.kappa(0.0).is_finite() && r.kappa(-1.0) == r.kappa(0.0));
    }

    #[test]
    fn a_linear_thrust_model_is_inverted_exactly() {
        // k2 = 0: the command is (f − k0) / k1 (no quadratic root to take).
        let r = RotorModel {
            thrust: [0.0, 8.0, 0.5],
            torque: [0.0, 0.1, 0.0],
        };
        for &f in &[0.5, 2.0, 8.5] {
            assert!((r.command_for(f) - (f - 0.5) / 8.0).abs() < 1e-15, "f {f}");
        }
    }
}
