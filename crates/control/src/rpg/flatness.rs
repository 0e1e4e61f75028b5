//! Reference inputs from the flat outputs with rotor drag (the RPG document §4.1.1, eqs. 14–46) and
//! the singular cases of Appendix A.
//!
//! Given position derivatives up to snap and the heading with its two derivatives, computes
//! the reference attitude `R`, the mass-normalised collective thrust `c` (and `c_cmd` with
//! the thrust model 13), the body rates `ω` and the angular accelerations `ω̇`.

use super::hat;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// A point of a reference trajectory: the flat outputs and their derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatState {
    /// Velocity (m/s).
    pub v: Vector3<f64>,
    /// Acceleration (m/s²).
    pub a: Vector3<f64>,
    /// Jerk (m/s³).
    pub j: Vector3<f64>,
    /// Snap (m/s⁴).
    pub s: Vector3<f64>,
    /// Heading ψ (rad) and its first two derivatives.
    pub heading: [f64; 3],
}

/// Rotor-drag parameters: `D = diag(dx, dy, dz)` (eq. 8) and `k_h` (eq. 13).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize)]
pub struct Drag {
    /// Drag coefficients (1/s).
    pub d: [f64; 3],
    /// Thrust model coefficient k_h (1/m).
    pub kh: f64,
}

/// Which singular case of Appendix A applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
pub struct Singularities {
    /// `y_C × α = 0`: x_B from the estimate (eq. 195).
    pub x_axis: bool,
    /// `β × x_B = 0`: y_B from the estimate (eq. 196).
    pub y_axis: bool,
    /// `z_Wᵀ α < 0`: inverted flight, heading off by 180°.
    pub inverted: bool,
    /// A zero denominator in (27)–(29) or (39)–(41): ω = ω̇ = 0 (ballistic flight).
    pub rates: bool,
}

/// The reference inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceInputs {
    /// Reference attitude `R = [x_B y_B z_B]` (eq. 21).
    pub rotation: Matrix3<f64>,
    /// Mass-normalised collective thrust c (eq. 22).
    pub collective: f64,
    /// Commanded collective thrust with the thrust model, c_cmd (eq. 23).
    pub collective_cmd: f64,
    /// Time derivative of c (eq. 45).
    pub collective_rate: f64,
    /// Body rates ω (eqs. 27–29).
    pub body_rates: Vector3<f64>,
    /// Angular accelerations ω̇ (eqs. 39–41).
    pub angular_acceleration: Vector3<f64>,
    /// Singular cases met.
    pub singular: Singularities,
}

const EPS: f64 = 1e-9;

/// Eqs. 14–46 at one point. `estimated` is the current attitude estimate, used only in the
/// singular cases of Appendix A; `g` is gravity (m/s²).
pub fn reference_inputs(
    x: &FlatState,
    drag: &Drag,
    g: f64,
    estimated: &Matrix3<f64>,
) -> ReferenceInputs {
    let [dx, dy, dz] = drag.d;
    let zw = Vector3::z();
    let (psi, dpsi, ddpsi) = (x.heading[0], x.heading[1], x.heading[2]);
    let xc = Vector3::new(psi.cos(), psi.sin(), 0.0);
    let yc = Vector3::new(-psi.sin(), psi.cos(), 0.0);
    let alpha = x.a + g * zw + dx * x.v;
    let beta = x.a + g * zw + dy * x.v;
    let mut singular = Singularities {
        inverted: zw.dot(&alpha) < 0.0,
        ..Default::default()
    };

    // (18) or (195).
    let yxa = yc.cross(&alpha);
    let xb = if yxa.norm() > EPS {
        yxa.normalize()
    } else {
        singular.x_axis = true;
        let est = estimated.column(0).into_owned();
        let proj = est - est.dot(&yc) * yc;
        if proj.norm() > EPS {
            proj.normalize()
        } else {
            xc
        }
    };
    // (19) or (196).
    let bxx = beta.cross(&xb);
    let yb = if bxx.norm() > EPS {
        bxx.normalize()
    } else {
        singular.y_axis = true;
        let zest = estimated.column(2).into_owned();
        let c = zest.cross(&xb);
        if c.norm() > EPS {
            c.normalize()
        } else {
            yc
        }
    };
    let zb = xb.cross(&yb);
    let r = Matrix3::from_columns(&[xb, yb, zb]);

    let c = zb.dot(&(x.a + g * zw + dz * x.v));
    let vh = x.v.dot(&(xb + yb));
    let c_cmd = c - drag.kh * vh * vh;

    // (30)–(38).
    let b1 = c - (dz - dx) * zb.dot(&x.v);
    let c1 = -(dx - dy) * yb.dot(&x.v);
    let d1 = xb.dot(&x.j) + dx * xb.dot(&x.a);
    let a2 = c + (dy - dz) * zb.dot(&x.v);
    let c2 = (dx - dy) * xb.dot(&x.v);
    let d2 = -yb.dot(&x.j) - dy * yb.dot(&x.a);
    let b3 = -yc.dot(&zb);
    let c3 = yc.cross(&zb).norm();
    let d3 = dpsi * xc.dot(&xb);
    let den = b1 * c3 - b3 * c1;
    if a2.abs() < EPS || den.abs() < EPS {
        singular.rates = true;
        return ReferenceInputs {
            rotation: r,
            collective: c,
            collective_cmd: c_cmd,
            collective_rate: zb.dot(&x.j) + dz * zb.dot(&x.a),
            body_rates: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            singular,
        };
    }
    let solve = |e1: f64, e2: f64, e3: f64| {
        Vector3::new(
            (-b1 * c2 * e3 + b1 * c3 * e2 - b3 * c1 * e2 + b3 * c2 * e1) / (a2 * den),
            (-c1 * e3 + c3 * e1) / den,
            (b1 * e3 - b3 * e1) / den,
        )
    };
    let w = solve(d1, d2, d3);
    // (45).
    let dc = zb.dot(&x.j)
        + w.x * (dy - dz) * yb.dot(&x.v)
        + w.y * (dz - dx) * xb.dot(&x.v)
        + dz * zb.dot(&x.a);
    // (46).
    let dm = Matrix3::from_diagonal(&Vector3::new(dx, dy, dz));
    let wh = hat(&w);
    let xi =
        r * (wh * wh * dm + dm * wh * wh + 2.0 * wh * dm * wh.transpose()) * r.transpose() * x.v
            + 2.0 * r * (wh * dm + dm * wh.transpose()) * r.transpose() * x.a
            + r * dm * r.transpose() * x.j;
    // (42)–(44).
    let e1 = xb.dot(&x.s) - 2.0 * dc * w.y - c * w.x * w.z + xb.dot(&xi);
    let e2 = -yb.dot(&x.s) - 2.0 * dc * w.x + c * w.y * w.z - yb.dot(&xi);
    let e3 = ddpsi * xc.dot(&xb) + 2.0 * dpsi * w.z * xc.dot(&yb)
        - 2.0 * dpsi * w.y * xc.dot(&zb)
        - w.x * w.y * yc.dot(&yb)
        - w.x * w.z * yc.dot(&zb);
    ReferenceInputs {
        rotation: r,
        collective: c,
        collective_cmd: c_cmd,
        collective_rate: dc,
        body_rates: w,
        angular_acceleration: solve(e1, e2, e3),
        singular,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A figure-eight with climbing and a varying heading, with every derivative in closed form.
    fn figure_eight(t: f64) -> FlatState {
        let (w, ax, ay, az) = (1.3, 2.0, 1.2, 0.4);
        let (s1, c1) = (w * t).sin_cos();
        let (s2, c2) = (2.0 * w * t).sin_cos();
        let w2 = 2.0 * w;
        FlatState {
            v: Vector3::new(ax * w * c1, ay * w2 * c2, az * w * c1),
            a: Vector3::new(-ax * w * w * s1, -ay * w2 * w2 * s2, -az * w * w * s1),
            j: Vector3::new(
                -ax * w.powi(3) * c1,
                -ay * w2.powi(3) * c2,
                -az * w.powi(3) * c1,
            ),
            s: Vector3::new(
                ax * w.powi(4) * s1,
                ay * w2.powi(4) * s2,
                az * w.powi(4) * s1,
            ),
            heading: [0.4 * s1, 0.4 * w * c1, -0.4 * w * w * s1],
        }
    }

    fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
        Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        ) * 0.5
    }

    fn check(drag: Drag) {
        let g = 9.81;
        let h = 1e-5;
        let eye = Matrix3::identity();
        for k in 0..40 {
            let t = 0.11 * k as f64;
            let x = figure_eight(t);
            let r0 = reference_inputs(&x, &drag, g, &eye);
            assert!(
                r0.singular == Singularities::default(),
                "no singular case on this path"
            );
            let rp = reference_inputs(&figure_eight(t + h), &drag, g, &eye);
            let rm = reference_inputs(&figure_eight(t - h), &drag, g, &eye);
            // The dynamics (8) hold: a = −g z_W + c z_B − R D Rᵀ v.
            let dm = Matrix3::from_diagonal(&Vector3::from(drag.d));
            let a_model = -g * Vector3::z() + r0.collective * r0.rotation.column(2)
                - r0.rotation * dm * r0.rotation.transpose() * x.v;
            assert!(
                (a_model - x.a).norm() < 1e-9,
                "t {t}: (8) residual {}",
                (a_model - x.a).norm()
            );
            // Heading: x_B projected on the x–y plane is along x_C (eq. 16).
            let xb = r0.rotation.column(0);
            assert!((xb.y * x.heading[0].cos() - xb.x * x.heading[0].sin()).abs() < 1e-9);
            // Body rates: ω̂ = Rᵀ Ṙ by central differences (truncation ~h²·|R'''| ≈ 1e-9).
            let rdot = (rp.rotation - rm.rotation) / (2.0 * h);
            let w_fd = vee(&(r0.rotation.transpose() * rdot));
            assert!(
                (w_fd - r0.body_rates).norm() < 1e-6 * (1.0 + w_fd.norm()),
                "t {t}: ω {} vs FD {}",
                r0.body_rates,
                w_fd
            );
            // Angular accelerations and ċ by central differences of ω and c.
            let wdot_fd = (rp.body_rates - rm.body_rates) / (2.0 * h);
            assert!(
                (wdot_fd - r0.angular_acceleration).norm() < 1e-5 * (1.0 + wdot_fd.norm()),
                "t {t}: ω̇ {} vs FD {}",
                r0.angular_acceleration,
                wdot_fd
            );
            let cdot_fd = (rp.collective - rm.collective) / (2.0 * h);
            assert!((cdot_fd - r0.collective_rate).abs() < 1e-5 * (1.0 + cdot_fd.abs()));
        }
    }

    #[test]
    fn body_rates_and_accelerations_match_finite_differences_without_drag() {
        check(Drag::default());
    }

    #[test]
    fn body_rates_and_accelerations_match_finite_differences_with_rotor_drag() {
        // The FPV drag set of rpg_quadrotor_control: dx 0.544, dy 0.386, dz 0 (plus a dz to
        // exercise every term).
        check(Drag {
            d: [0.544, 0.386, 0.1],
            kh: 0.009,
        });
    }

    #[test]
    fn free_fall_and_hover_edge_cases_stay_finite() {
        let eye = Matrix3::identity();
        // Free fall: a = −g z_W, α = 0 → both singular cases, ω = ω̇ = 0.
        let x = FlatState {
            v: Vector3::zeros(),
            a: Vector3::new(0.0, 0.0, -9.81),
            j: Vector3::zeros(),
            s: Vector3::zeros(),
            heading: [0.3, 0.0, 0.0],
        };
        let r = reference_inputs(&x, &Drag::default(), 9.81, &eye);
        assert!(r.singular.x_axis && r.singular.rates, "{:?}", r.singular);
        assert!(r.rotation.iter().all(|v| v.is_finite()) && r.body_rates == Vector3::zeros());
        assert!((r.rotation.determinant() - 1.0).abs() < 1e-9);
        // Inverted flight: downward acceleration beyond g.
        let x = FlatState {
            a: Vector3::new(0.5, 0.0, -15.0),
            ..x
        };
        let r = reference_inputs(&x, &Drag::default(), 9.81, &eye);
        assert!(r.singular.inverted);
        assert!(r
            .body_rates
            .iter()
            .chain(r.angular_acceleration.iter())
            .all(|v| v.is_finite()));
    }
}
