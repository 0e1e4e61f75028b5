//! The body-rate LQR (the RPG document §4.2.2, eqs. 60–63).
//!
//! The gain is not typed in: it is the LQR of the linearised body-rate/torque system (60)
//! with the motor time constant α_mot, computed by the project's CARE solver.

use crate::riccati::RiccatiError;
use crate::LqrDesign;
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector3};

/// Weights of `Q = diag(q_ω, q_ω, q_ωz, q_η, q_η, q_ηz)` (R = I, as in the document).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyRateWeights {
    /// Roll/pitch rate weight.
    pub rate_xy: f64,
    /// Yaw rate weight.
    pub rate_z: f64,
    /// Roll/pitch torque weight.
    pub torque_xy: f64,
    /// Yaw torque weight.
    pub torque_z: f64,
}

/// The designed body-rate controller.
#[derive(Clone, Debug)]
pub struct BodyRateController {
    /// `K_lqr` (3 × 6) on `[ω; η]`.
    pub k: SMatrix<f64, 3, 6>,
    /// Inertia J (kg·m²).
    pub inertia: Matrix3<f64>,
    /// The LQR design (P, closed-loop eigenvalues).
    pub design: LqrDesign,
}

/// The linear system (60): `A = [[0, J⁻¹], [0, −I/α]]`, `B = [0; I/α]`.
pub fn body_rate_system(inertia: &Matrix3<f64>, alpha_mot: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let jinv = inertia.try_inverse().unwrap_or_else(Matrix3::zeros);
    let mut a = DMatrix::zeros(6, 6);
    let mut b = DMatrix::zeros(6, 3);
    for r in 0..3 {
        for c in 0..3 {
            a[(r, 3 + c)] = jinv[(r, c)];
        }
        a[(3 + r, 3 + r)] = -1.0 / alpha_mot;
        b[(3 + r, r)] = 1.0 / alpha_mot;
    }
    (a, b)
}

impl BodyRateController {
    /// Designs the LQR (61) on (60).
    pub fn design(
        inertia: Matrix3<f64>,
        alpha_mot: f64,
        w: &BodyRateWeights,
    ) -> Result<Self, RiccatiError> {
        let (a, b) = body_rate_system(&inertia, alpha_mot);
        let q = DMatrix::from_diagonal(&DVector::from_vec(vec![
            w.rate_xy,
            w.rate_xy,
            w.rate_z,
            w.torque_xy,
            w.torque_xy,
            w.torque_z,
        ]));
        let r = DMatrix::identity(3, 3);
        let design = LqrDesign::continuous(&a, &b, &q, &r)?;
        let k = SMatrix::<f64, 3, 6>::from_fn(|i, j| design.k[(i, j)]);
        Ok(Self { k, inertia, design })
    }

    /// The control law (63): `η_des = K [ω_des + ω_fb − ω; η_ref − η] + ω × Jω + J ω̇_des`
    /// with `η_ref = ω_des × J ω_des + J ω̇_des`.
    pub fn torque(
        &self,
        w_des: &Vector3<f64>,
        w_fb: &Vector3<f64>,
        w: &Vector3<f64>,
        eta: &Vector3<f64>,
        wdot_des: &Vector3<f64>,
    ) -> Vector3<f64> {
        let j = &self.inertia;
        let eta_ref = w_des.cross(&(j * w_des)) + j * wdot_des;
        let e_w = w_des + w_fb - w;
        let e_eta = eta_ref - eta;
        let s = nalgebra::Vector6::new(e_w.x, e_w.y, e_w.z, e_eta.x, e_eta.y, e_eta.z);
        self.k * s + w.cross(&(j * w)) + j * wdot_des
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::riccati::care_residual;

    fn controller() -> BodyRateController {
        // rpg_quadrotor_control inertia, α_mot = 0.04 s.
        let j = Matrix3::from_diagonal(&Vector3::new(0.007, 0.007, 0.012));
        BodyRateController::design(
            j,
            0.04,
            &BodyRateWeights {
                rate_xy: 1.0,
                rate_z: 0.5,
                torque_xy: 0.1,
                torque_z: 0.05,
            },
        )
        .unwrap()
    }

    #[test]
    fn the_gain_has_the_structure_of_eq_62() {
        let c = controller();
        let k = &c.k;
        // Zeros off the per-axis pattern.
        for i in 0..3 {
            for j in 0..6 {
                if j != i && j != i + 3 {
                    assert!(
                        k[(i, j)].abs() < 1e-9 * k.amax(),
                        "K[{i},{j}] = {}",
                        k[(i, j)]
                    );
                }
            }
        }
        // Roll and pitch share gains (Jx = Jy); yaw differs.
        assert!((k[(0, 0)] - k[(1, 1)]).abs() < 1e-9 * k[(0, 0)].abs());
        assert!((k[(0, 3)] - k[(1, 4)]).abs() < 1e-9 * k[(0, 3)].abs());
        assert!((k[(0, 0)] - k[(2, 2)]).abs() > 1e-3);
        // Positive gains: a PD on the body rates (rate error and torque error).
        assert!(k[(0, 0)] > 0.0 && k[(0, 3)] > 0.0);
    }

    #[test]
    fn the_gain_solves_the_riccati_equation_and_equals_the_per_axis_design() {
        let c = controller();
        let (a, b) = body_rate_system(&c.inertia, 0.04);
        let q = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1.0, 0.5, 0.1, 0.1, 0.05]));
        let res = care_residual(&a, &b, &q, &DMatrix::identity(3, 3), &c.design.p);
        assert!(res.amax() < 1e-8 * c.design.p.amax());
        // The system decouples per axis: the x-axis 2-state LQR gives the same gains.
        let ax = DMatrix::from_row_slice(2, 2, &[0.0, 1.0 / 0.007, 0.0, -1.0 / 0.04]);
        let bx = DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / 0.04]);
        let qx = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 0.1]));
        let kx = LqrDesign::continuous(&ax, &bx, &qx, &DMatrix::identity(1, 1))
            .unwrap()
            .k;
        assert!((kx[(0, 0)] - c.k[(0, 0)]).abs() < 1e-9 && (kx[(0, 1)] - c.k[(0, 3)]).abs() < 1e-9);
        assert!(c.design.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
    }

    #[test]
    fn at_the_reference_the_law_reduces_to_the_feed_forward() {
        let c = controller();
        let w = Vector3::new(0.3, -0.2, 0.5);
        let wdot = Vector3::new(1.0, 0.5, -0.2);
        let eta_ref = w.cross(&(c.inertia * w)) + c.inertia * wdot;
        let eta = c.torque(&w, &Vector3::zeros(), &w, &eta_ref, &wdot);
        // Zero errors: η_des = ω × Jω + J ω̇_des = η_ref.
        assert!((eta - eta_ref).norm() < 1e-12, "{eta} vs {eta_ref}");
    }
}
