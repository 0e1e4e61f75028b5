//! Omniwheel–ball kinematics (the thesis §3.2): wheel speeds from the ball's angular velocity
//! relative to the body (3.27–3.29), the ball's rolling rate from its velocity (3.30–3.33)
//! and the tilt correction (3.35–3.37).
//!
//! Two corrections to the printed equations, each checked by a test or the physics:
//! - (3.32) has a stray minus: rolling without slip, `v = −ω × r` with `r = −r_b e_z`
//!   (3.30–3.31), gives `ω_x = −v_y / r_b`, `ω_y = v_x / r_b`;
//! - (3.37)'s axis `n = (−sin θ1, sin θ2, 0)` has length sin α, not 1, and as printed turns
//!   θ1 into a rotation about x; the construction it stands for — the rotation about the
//!   horizontal axis `n = e_z × z_B / |e_z × z_B|` by the total tilt α that takes e_z onto
//!   the body axis z_B (3.36) — is built here from the measured leans.
//!
//! And one extension: the wheels turn relative to the body, so they must produce the ball's
//! rate relative to the body, `Rᵀ(ω_ball − ω_body)`; the thesis's (3.35) rotates the ball
//! rate into the body frame but leaves out the body's own rate (`thesis_form`).

use super::generator::wheel_geometry;
use super::params::BallbotParams;
use nalgebra::{Matrix3, Rotation3, Vector3};

/// The three-wheel kinematics of one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct OmniKinematics {
    /// Ball radius r_b (m).
    pub ball_radius: f64,
    /// Wheel radius r_w (m).
    pub wheel_radius: f64,
    /// The wheel axles a_i in the body frame.
    pub axles: [Vector3<f64>; 3],
}

impl OmniKinematics {
    /// From the robot's parameters.
    pub fn new(p: &BallbotParams) -> Self {
        Self {
            ball_radius: p.ball.radius,
            wheel_radius: p.wheel.radius,
            axles: std::array::from_fn(|i| wheel_geometry(p, i).1),
        }
    }

    /// The matrix of (3.28): `ω_w = M ω_b`, rows `−(r_b/r_w) a_iᵀ`.
    pub fn matrix(&self) -> Matrix3<f64> {
        let k = -self.ball_radius / self.wheel_radius;
        Matrix3::from_rows(&[
            self.axles[0].transpose() * k,
            self.axles[1].transpose() * k,
            self.axles[2].transpose() * k,
        ])
    }

    /// The printed matrix of (3.29) for contact zenith angle θ (wheel 1 at azimuth 90°).
    pub fn thesis_matrix(ball_radius: f64, wheel_radius: f64, zenith: f64) -> Matrix3<f64> {
        let (s, c) = zenith.sin_cos();
        let h = 3f64.sqrt() / 2.0;
        Matrix3::new(0.0, c, -s, -h * c, -0.5 * c, -s, h * c, -0.5 * c, -s)
            * (-ball_radius / wheel_radius)
    }

    /// Wheel speeds (rad/s) for the ball's angular velocity relative to the body, in the
    /// body frame (3.27).
    pub fn wheel_speeds(&self, ball_rate_in_body: &Vector3<f64>) -> [f64; 3] {
        let m = self.matrix() * ball_rate_in_body;
        [m.x, m.y, m.z]
    }

    /// The ball's rate relative to the body (body frame) that wheel speeds `w` produce
    /// (the inverse of 3.28).
    pub fn ball_rate(&self, w: &[f64; 3]) -> Vector3<f64> {
        self.matrix()
            .try_inverse()
            .map(|inv| inv * Vector3::from(*w))
            .unwrap_or_else(Vector3::zeros)
    }

    /// The ball's angular velocity (world) rolling at velocity `(v_x, v_y)` and spinning at
    /// `spin` about the vertical (3.30–3.33, with (3.32)'s sign corrected).
    pub fn rolling_rate(&self, v: [f64; 2], spin: f64) -> Vector3<f64> {
        Vector3::new(-v[1] / self.ball_radius, v[0] / self.ball_radius, spin)
    }

    /// The tilt rotation of (3.36)–(3.37): about the horizontal axis `e_z × z_B` by the
    /// total tilt α, for a body axis `z_B` leaning `lean_x` towards +x and `lean_y` towards
    /// +y (`z_B ∝ (tan lean_x, tan lean_y, 1)`).
    pub fn tilt_rotation(lean_x: f64, lean_y: f64) -> Rotation3<f64> {
        let zb = Vector3::new(lean_x.tan(), lean_y.tan(), 1.0).normalize();
        Rotation3::rotation_between(&Vector3::z(), &zb).unwrap_or_else(Rotation3::identity)
    }

    /// Wheel speeds for a world ball rate with the body at attitude `r` turning at
    /// `body_rate` (body frame); `thesis_form` drops the body's rate as (3.35) does.
    pub fn wheel_speeds_tilted(
        &self,
        r: &Rotation3<f64>,
        ball_rate_world: &Vector3<f64>,
        body_rate: &Vector3<f64>,
        thesis_form: bool,
    ) -> [f64; 3] {
        let mut rel = r.inverse() * ball_rate_world;
        if !thesis_form {
            rel -= body_rate;
        }
        self.wheel_speeds(&rel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axle_geometry_reproduces_the_printed_matrix_3_29() {
        let k = OmniKinematics {
            ball_radius: 0.11,
            wheel_radius: 0.05,
            axles: std::array::from_fn(|i| {
                let (z, psi) = (0.7f64, (90.0 + 120.0 * i as f64).to_radians());
                Vector3::new(z.cos() * psi.cos(), z.cos() * psi.sin(), -z.sin())
            }),
        };
        let printed = OmniKinematics::thesis_matrix(0.11, 0.05, 0.7);
        assert!((k.matrix() - printed).amax() < 1e-12);
        let w = [1.0, -2.0, 0.5];
        let back = k.wheel_speeds(&k.ball_rate(&w));
        assert!(back.iter().zip(w).all(|(a, b)| (a - b).abs() < 1e-12));
    }

    /// The robot's own parameters, as the experiment loads them.
    fn robot_params() -> BallbotParams {
        BallbotParams::load(&twinlab_sim::assets::builtin("ballbot.toml")).unwrap()
    }

    #[test]
    fn the_constructor_builds_the_theses_matrix_3_29_for_the_robots_geometry() {
        // The thesis's layout: wheel 1 at azimuth 90°, wheels 2 and 3 at +120° and +240°,
        // the contact at zenith θ. The robot's file must be that layout for (3.29) to apply.
        let p = robot_params();
        assert_eq!(p.wheel.first_azimuth_deg, 90.0);
        let k = OmniKinematics::new(&p);
        let printed = OmniKinematics::thesis_matrix(
            p.ball.radius,
            p.wheel.radius,
            p.wheel.contact_zenith_deg.to_radians(),
        );
        println!(
            "(3.29) for the robot:\n{printed}constructor:\n{}",
            k.matrix()
        );
        // Both are sums of a few products of sines and cosines: equal to round-off.
        assert!((k.matrix() - printed).amax() < 1e-12, "{}", k.matrix());
        // And the rows are in the wheels' order: a ball turning about +y (rolling towards +x)
        // drives wheel 1 (azimuth 90°, its axle in the y–z plane) hardest.
        let w = k.wheel_speeds(&Vector3::y());
        assert!(w[0].abs() > w[1].abs() && w[0].abs() > w[2].abs(), "{w:?}");
        assert!(
            (w[1] - w[2]).abs() < 1e-12,
            "wheels 2 and 3 mirror each other: {w:?}"
        );
    }

    #[test]
    fn each_row_drives_the_generated_wheel_of_its_index_at_the_radius_ratio() {
        // (3.27), wheel by wheel: ω_w,i = −(r_b/r_w) a_i·ω_b; about an axis perpendicular to
        // the other two axles only wheel i turns.
        let p = robot_params();
        let k = OmniKinematics::new(&p);
        for i in 0..3 {
            let (_, axle) = wheel_geometry(&p, i);
            let (j, l) = ((i + 1) % 3, (i + 2) % 3);
            let only_i = k.axles[j].cross(&k.axles[l]).normalize();
            let w = k.wheel_speeds(&only_i);
            let expected = -(p.ball.radius / p.wheel.radius) * axle.dot(&only_i);
            assert!(
                (w[i] - expected).abs() < 1e-12,
                "wheel {i}: {w:?} vs {expected}"
            );
            assert!(w[j].abs() < 1e-12 && w[l].abs() < 1e-12, "wheel {i}: {w:?}");
        }
    }

    #[test]
    fn a_ball_turning_with_the_tilted_body_leaves_the_wheels_still() {
        // The wheels measure the ball's rate relative to the body: a ball carried round with
        // the body (ω_ball = R ω_body, R the body's attitude) does not turn them. The
        // thesis's (3.35) leaves the body's rate out and would turn them.
        let k = OmniKinematics::new(&robot_params());
        let r = OmniKinematics::tilt_rotation(0.15, -0.08);
        let body_rate = Vector3::new(0.4, -0.3, 0.7);
        let carried = r * body_rate;
        let still = k.wheel_speeds_tilted(&r, &carried, &body_rate, false);
        assert!(still.iter().all(|w| w.abs() < 1e-12), "{still:?}");
        let thesis = k.wheel_speeds_tilted(&r, &carried, &body_rate, true);
        let expected = k.wheel_speeds(&body_rate);
        assert!(thesis
            .iter()
            .zip(expected)
            .all(|(a, b)| (a - b).abs() < 1e-12 && b.abs() > 0.1));
    }

    #[test]
    fn rolling_without_slip_and_the_tilt_axis() {
        let k = OmniKinematics {
            ball_radius: 0.1,
            wheel_radius: 0.05,
            axles: [Vector3::x(), Vector3::y(), Vector3::z()],
        };
        // v = −ω × r, r = −r_b e_z: the contact point is at rest.
        let v = [0.3, -0.2];
        let w = k.rolling_rate(v, 0.0);
        let contact = Vector3::new(v[0], v[1], 0.0) + w.cross(&Vector3::new(0.0, 0.0, -0.1));
        assert!(contact.norm() < 1e-15);
        // The tilt rotation turns z onto the leaning body axis, about a horizontal axis.
        let r = OmniKinematics::tilt_rotation(0.2, -0.1);
        let z = r * Vector3::z();
        assert!((z.x.atan2(z.z) - 0.2).abs() < 1e-12 && (z.y.atan2(z.z) + 0.1).abs() < 1e-12);
        let (axis, _) = r.axis_angle().unwrap();
        assert!(axis.z.abs() < 1e-12);
    }
}
