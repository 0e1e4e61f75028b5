//! The quaternion attitude controller (the RPG document §4.2.1, eqs. 57–59).

use nalgebra::{UnitQuaternion, Vector3};

/// Gains `k_rp` (roll/pitch) and `k_y` (yaw) of `K_att` (eq. 59), in 1/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeGains {
    /// Roll and pitch gain.
    pub krp: f64,
    /// Yaw gain.
    pub ky: f64,
}

/// Feedback body rates `ω_fb = ±2 K_att q_e` with `q_e = q⁻¹ ⊗ q_des` (eqs. 57–58), the sign
/// chosen by `q_e,w` so that the shorter rotation is taken.
pub fn feedback_rates(
    q: &UnitQuaternion<f64>,
    q_des: &UnitQuaternion<f64>,
    k: &AttitudeGains,
) -> Vector3<f64> {
    let qe = q.inverse() * q_des;
    let c = qe.quaternion();
    let sign = if c.w >= 0.0 { 2.0 } else { -2.0 };
    Vector3::new(sign * k.krp * c.i, sign * k.krp * c.j, sign * k.ky * c.k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_errors_give_gain_times_angle_about_the_error_axis() {
        let k = AttitudeGains { krp: 12.0, ky: 5.0 };
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        // Desired = current rotated by a small body-frame rotation of 0.01 rad about x.
        let d = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.01);
        let w = feedback_rates(&q, &(q * d), &k);
        // 2 k sin(θ/2) ≈ k θ for small θ.
        assert!(
            (w.x - 12.0 * 2.0 * (0.005f64).sin()).abs() < 1e-12
                && w.y.abs() < 1e-12
                && w.z.abs() < 1e-12,
            "{w}"
        );
        let dy = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.04);
        let w = feedback_rates(&q, &(q * dy), &k);
        assert!(
            (w.y - 12.0 * 2.0 * (0.02f64).sin()).abs() < 1e-12 && w.x.abs() < 1e-12,
            "{w}"
        );
        let dz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.02);
        let w = feedback_rates(&q, &(q * dz), &k);
        assert!((w.z + 5.0 * 2.0 * (0.01f64).sin()).abs() < 1e-12, "{w}");
        assert!(feedback_rates(&q, &q, &k).norm() < 1e-15);
    }

    #[test]
    fn the_shorter_way_round_is_taken() {
        let k = AttitudeGains { krp: 1.0, ky: 1.0 };
        let q = UnitQuaternion::identity();
        // 350° about z is −10°: the feedback must turn negatively, whichever quaternion sign.
        let d = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 350f64.to_radians());
        let w = feedback_rates(&q, &d, &k);
        assert!(w.z < 0.0, "{w}");
        let flipped = UnitQuaternion::new_unchecked(-*d.quaternion());
        assert!((feedback_rates(&q, &flipped, &k) - w).norm() < 1e-15);
    }
}
