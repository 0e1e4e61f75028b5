//! The high-level position controller (the RPG document §4.1.2, eqs. 47–56) and battery voltage
//! compensation (§4.4, eq. 65).

use super::flatness::ReferenceInputs;
use super::hat;
use nalgebra::{Matrix3, Vector3};

/// PD gains and error clamps of the position controller (rpg_quadrotor_control defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionGains {
    /// `K_pos` diagonal (1/s²).
    pub kp: [f64; 3],
    /// `K_vel` diagonal (1/s).
    pub kd: [f64; 3],
    /// Position error clamps (m).
    pub max_position_error: [f64; 3],
    /// Velocity error clamps (m/s).
    pub max_velocity_error: [f64; 3],
}

impl Default for PositionGains {
    fn default() -> Self {
        Self {
            kp: [10.0, 10.0, 15.0],
            kd: [4.0, 4.0, 6.0],
            max_position_error: [0.6, 0.6, 0.3],
            max_velocity_error: [1.0, 1.0, 0.75],
        }
    }
}

/// What the position controller commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionCommand {
    /// Desired attitude `R_des` (eq. 53).
    pub rotation: Matrix3<f64>,
    /// Collective thrust input `c_cmd` (eq. 54), mass-normalised (m/s²).
    pub collective_cmd: f64,
    /// Desired body rates in the current body frame (eq. 55).
    pub body_rates: Vector3<f64>,
    /// Desired angular accelerations in the current body frame (eq. 56).
    pub angular_acceleration: Vector3<f64>,
    /// The desired acceleration `a_des` (eq. 47), for logging.
    pub acceleration: Vector3<f64>,
}

/// Eqs. 47–56: PD feedback on position and velocity (with clamps), reference
/// acceleration, rotor-drag compensation `a_rd` (49, only if `drag` is given), desired
/// attitude from `a_des` and heading ψ, thrust projected on the current body z axis with
/// the thrust model (54), and the reference body rates and accelerations moved into the
/// current body frame.
#[allow(clippy::too_many_arguments)]
pub fn position_control(
    p: &Vector3<f64>,
    v: &Vector3<f64>,
    r: &Matrix3<f64>,
    w: &Vector3<f64>,
    p_ref: &Vector3<f64>,
    v_ref: &Vector3<f64>,
    a_ref: &Vector3<f64>,
    heading: f64,
    reference: &ReferenceInputs,
    drag: Option<&super::flatness::Drag>,
    gains: &PositionGains,
    g: f64,
) -> PositionCommand {
    let clamp = |e: Vector3<f64>, m: &[f64; 3]| {
        Vector3::new(
            e.x.clamp(-m[0], m[0]),
            e.y.clamp(-m[1], m[1]),
            e.z.clamp(-m[2], m[2]),
        )
    };
    let ep = clamp(p - p_ref, &gains.max_position_error);
    let ev = clamp(v - v_ref, &gains.max_velocity_error);
    let a_fb =
        -Vector3::from(gains.kp).component_mul(&ep) - Vector3::from(gains.kd).component_mul(&ev);
    let a_rd = match drag {
        Some(d) => {
            let dm = Matrix3::from_diagonal(&Vector3::from(d.d));
            -reference.rotation * dm * reference.rotation.transpose() * v_ref
        }
        None => Vector3::zeros(),
    };
    let a_des = a_fb + a_ref - a_rd + g * Vector3::z();
    // (50)–(53).
    let yc = Vector3::new(-heading.sin(), heading.cos(), 0.0);
    let zb = if a_des.norm() > 1e-9 {
        a_des.normalize()
    } else {
        Vector3::z()
    };
    let xc = yc.cross(&zb);
    let xb = if xc.norm() > 1e-9 {
        xc.normalize()
    } else {
        r.column(0).into_owned()
    };
    let yb = zb.cross(&xb);
    let r_des = Matrix3::from_columns(&[xb, yb, zb]);
    // (54) with the thrust model (13).
    let kh = drag.map(|d| d.kh).unwrap_or(0.0);
    let vh = v.dot(&(r.column(0) + r.column(1)));
    let c_cmd = a_des.dot(&r.column(2)) - kh * vh * vh;
    // (55)–(56).
    let rr = r.transpose() * reference.rotation;
    let w_des = rr * reference.body_rates;
    let wdot_des = rr * reference.angular_acceleration - hat(w) * w_des;
    PositionCommand {
        rotation: r_des,
        collective_cmd: c_cmd,
        body_rates: w_des,
        angular_acceleration: wdot_des,
        acceleration: a_des,
    }
}

/// Eq. 65: the collective thrust command compensated for the battery voltage,
/// `(k1 v_bat + k0) c_cmd`.
pub fn battery_compensation(c_cmd: f64, v_bat: f64, k1: f64, k0: f64) -> f64 {
    (k1 * v_bat + k0) * c_cmd
}

#[cfg(test)]
mod tests {
    use super::super::flatness::{reference_inputs, Drag, FlatState};
    use super::*;

    #[test]
    fn on_the_reference_the_command_is_the_reference() {
        let x = FlatState {
            v: Vector3::new(3.0, -1.0, 0.2),
            a: Vector3::new(1.0, 2.0, -0.5),
            j: Vector3::new(0.3, 0.0, 0.1),
            s: Vector3::zeros(),
            heading: [0.2, 0.1, 0.0],
        };
        let drag = Drag {
            d: [0.544, 0.386, 0.0],
            kh: 0.0,
        };
        let g = 9.81;
        let re = reference_inputs(&x, &drag, g, &Matrix3::identity());
        let p = Vector3::new(1.0, 2.0, 3.0);
        let cmd = position_control(
            &p,
            &x.v,
            &re.rotation,
            &re.body_rates,
            &p,
            &x.v,
            &x.a,
            0.2,
            &re,
            Some(&drag),
            &PositionGains::default(),
            g,
        );
        // No error: R_des = R_ref, c_cmd = c, ω_des = ω_ref (the body frame is the reference's).
        assert!(
            (cmd.rotation - re.rotation).amax() < 1e-9,
            "{}",
            cmd.rotation - re.rotation
        );
        assert!((cmd.collective_cmd - re.collective).abs() < 1e-9);
        assert!((cmd.body_rates - re.body_rates).norm() < 1e-12);
    }

    #[test]
    fn errors_are_clamped_and_battery_compensation_scales() {
        let re = reference_inputs(
            &FlatState {
                v: Vector3::zeros(),
                a: Vector3::zeros(),
                j: Vector3::zeros(),
                s: Vector3::zeros(),
                heading: [0.0; 3],
            },
            &Drag::default(),
            9.81,
            &Matrix3::identity(),
        );
        let z = Vector3::zeros();
        let far = Vector3::new(100.0, 0.0, 0.0);
        let cmd = position_control(
            &far,
            &z,
            &Matrix3::identity(),
            &z,
            &z,
            &z,
            &z,
            0.0,
            &re,
            None,
            &PositionGains::default(),
            9.81,
        );
        // Clamp 0.6 m × kp 10 = 6 m/s² towards the reference, however far away.
        assert!(
            (cmd.acceleration.x + 6.0).abs() < 1e-12,
            "{}",
            cmd.acceleration
        );
        assert!(
            (battery_compensation(10.0, 11.1, -0.05, 1.6) - 10.0 * (1.6 - 0.555)).abs() < 1e-12
        );
    }

    /// A hover reference at the origin with given body rates and angular accelerations.
    fn hover_reference(
        body_rates: Vector3<f64>,
        angular_acceleration: Vector3<f64>,
    ) -> ReferenceInputs {
        ReferenceInputs {
            rotation: Matrix3::identity(),
            collective: 9.81,
            collective_cmd: 9.81,
            collective_rate: 0.0,
            body_rates,
            angular_acceleration,
            singular: Default::default(),
        }
    }

    /// `position_control` at the origin with zero reference motion but for what is given.
    fn command(
        v: Vector3<f64>,
        r: Matrix3<f64>,
        w: Vector3<f64>,
        heading: f64,
        reference: &ReferenceInputs,
        drag: Option<&Drag>,
    ) -> PositionCommand {
        let z = Vector3::zeros();
        position_control(
            &z,
            &v,
            &r,
            &w,
            &z,
            &z,
            &z,
            heading,
            reference,
            drag,
            &PositionGains::default(),
            9.81,
        )
    }

    #[test]
    fn a_velocity_error_is_damped_against_its_direction() {
        // a_fb = −kd ∘ (v − v_ref) (eq. 47) with kd = (4, 4, 6), within the 1 m/s clamp.
        let re = hover_reference(Vector3::zeros(), Vector3::zeros());
        let cmd = command(
            Vector3::new(0.5, -0.25, 0.1),
            Matrix3::identity(),
            Vector3::zeros(),
            0.0,
            &re,
            None,
        );
        let expected = Vector3::new(-2.0, 1.0, 9.81 - 0.6);
        assert!(
            (cmd.acceleration - expected).norm() < 1e-12,
            "{}",
            cmd.acceleration
        );
    }

    #[test]
    fn the_desired_x_axis_follows_the_heading_not_the_current_attitude() {
        // Hovering with the body at yaw 0 and a heading of 0.5 rad: z_B = e_z, and
        // x_B = y_C × z_B / |…| = (cos 0.5, sin 0.5, 0) (eqs. 50–52).
        let re = hover_reference(Vector3::zeros(), Vector3::zeros());
        let cmd = command(
            Vector3::zeros(),
            Matrix3::identity(),
            Vector3::zeros(),
            0.5,
            &re,
            None,
        );
        let xb = cmd.rotation.column(0);
        assert!(
            (xb - Vector3::new(0.5f64.cos(), 0.5f64.sin(), 0.0)).norm() < 1e-12,
            "{xb}"
        );
        assert!((cmd.rotation.column(2) - Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn the_thrust_model_takes_off_kh_times_the_squared_horizontal_body_speed() {
        // (54) with (13): c_cmd = a_des·z_B − kh (v·(x_B + y_B))². Level body, v = (1, 2, 0):
        // v·(x_B + y_B) = 3; with kh = 0.01 the command drops by 0.09 below a_des·z_B. The
        // velocity error tilts a_des only sideways (−kd ∘ clamp(v) = (−4, −4, 0)), so
        // a_des·z_B stays 9.81.
        let re = hover_reference(Vector3::zeros(), Vector3::zeros());
        let drag = Drag {
            d: [0.0; 3],
            kh: 0.01,
        };
        let v = Vector3::new(1.0, 2.0, 0.0);
        let cmd = command(
            v,
            Matrix3::identity(),
            Vector3::zeros(),
            0.0,
            &re,
            Some(&drag),
        );
        assert!(
            (cmd.collective_cmd - (9.81 - 0.09)).abs() < 1e-12,
            "{}",
            cmd.collective_cmd
        );
    }

    #[test]
    fn desired_angular_acceleration_carries_the_transport_term() {
        // (56): ω̇_des = Rᵀ R_ref ω̇_ref − ω × ω_des; level body on a level reference, so
        // ω_des = ω_ref = (0, 0.3, 0) and with ω = (0.5, 0, 0): ω × ω_des = (0, 0, 0.15).
        let re = hover_reference(Vector3::new(0.0, 0.3, 0.0), Vector3::new(0.1, 0.2, 0.3));
        let cmd = command(
            Vector3::zeros(),
            Matrix3::identity(),
            Vector3::new(0.5, 0.0, 0.0),
            0.0,
            &re,
            None,
        );
        assert!((cmd.body_rates - Vector3::new(0.0, 0.3, 0.0)).norm() < 1e-12);
        let expected = Vector3::new(0.1, 0.2, 0.3 - 0.15);
        assert!(
            (cmd.angular_acceleration - expected).norm() < 1e-12,
            "{}",
            cmd.angular_acceleration
        );
    }
}
