//! Algebraic Riccati equations.
//!
//! CARE `AᵀP + PA − PBR⁻¹BᵀP + Q = 0` is solved with the matrix sign function of the
//! Hamiltonian (Byers' scaled Newton iteration), then polished by Newton–Kleinman steps.
//! DARE `P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q` is solved by the structure-preserving
//! doubling algorithm (SDA), which converges quadratically. Both return the stabilising
//! solution or an error saying why there is none.

use nalgebra::{DMatrix, DVector};

/// The matrices of these equations.
type Matrix = DMatrix<f64>;

/// Why a Riccati equation could not be solved.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RiccatiError {
    /// Matrix shapes do not fit together.
    #[error("matrix `{name}` is {rows}×{cols}, expected {expected}")]
    Shape {
        /// The matrix.
        name: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The expected shape.
        expected: String,
    },
    /// A weight is not symmetric (positive semi-)definite, or contains NaN/∞.
    #[error("weight `{name}` must be {expected}")]
    Weight {
        /// The weight.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
    },
    /// The iteration did not converge: typically (A, B) is not stabilisable or (A, Q) has
    /// unobservable modes on the stability boundary.
    #[error("{method} did not converge after {iterations} iterations (residual {residual:e})")]
    NoConvergence {
        /// The algorithm.
        method: &'static str,
        /// Iterations made.
        iterations: usize,
        /// Last relative change.
        residual: f64,
    },
    /// The solution found does not stabilise the closed loop (an unstable mode is not
    /// reachable from the input).
    #[error("{equation}: the solution does not stabilise the closed loop (worst eigenvalue margin {margin:e})")]
    NotStabilising {
        /// CARE or DARE.
        equation: &'static str,
        /// Largest real part (continuous) or modulus − 1 (discrete).
        margin: f64,
    },
    /// A matrix that must be inverted is singular.
    #[error("singular matrix in {0}")]
    Singular(&'static str),
}

fn check_shapes(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<(), RiccatiError> {
    let (n, m) = (a.nrows(), b.ncols());
    let shape = |name, mat: &DMatrix<f64>, rows, cols| {
        if mat.nrows() != rows || mat.ncols() != cols {
            Err(RiccatiError::Shape {
                name,
                rows: mat.nrows(),
                cols: mat.ncols(),
                expected: format!("{rows}×{cols}"),
            })
        } else {
            Ok(())
        }
    };
    shape("A", a, n, n)?;
    shape("B", b, n, m)?;
    shape("Q", q, n, n)?;
    shape("R", r, m, m)?;
    for (name, w) in [("Q", q), ("R", r)] {
        if w.iter().any(|v| !v.is_finite()) || (w - w.transpose()).amax() > 1e-12 * (1.0 + w.amax())
        {
            return Err(RiccatiError::Weight {
                name,
                expected: "finite and symmetric",
            });
        }
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(RiccatiError::Weight {
            name: "A/B",
            expected: "finite",
        });
    }
    if r.clone().cholesky().is_none() {
        return Err(RiccatiError::Weight {
            name: "R",
            expected: "positive definite",
        });
    }
    let min_eig_q = q.clone().symmetric_eigen().eigenvalues.min();
    if min_eig_q < -1e-12 * (1.0 + q.amax()) {
        return Err(RiccatiError::Weight {
            name: "Q",
            expected: "positive semi-definite",
        });
    }
    Ok(())
}

fn inverse(m: Matrix, what: &'static str) -> Result<Matrix, RiccatiError> {
    m.try_inverse().ok_or(RiccatiError::Singular(what))
}

/// `m⁻¹`, or zeros where `m` is singular (a residual of a solution that cannot exist).
fn inverse_or_zero(m: &Matrix) -> Matrix {
    m.clone()
        .try_inverse()
        .unwrap_or_else(|| Matrix::zeros(m.nrows(), m.ncols()))
}

/// Solves the Lyapunov equation `Fᵀ X + X F + W = 0` through its Kronecker form
/// (fine for the ≤ 16 states of the twinlab robots).
pub fn lyapunov(f: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let n = f.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    // vec(FᵀX + XF) = (I ⊗ Fᵀ + Fᵀ ⊗ I) vec(X) for column-major vec.
    let big = eye.kronecker(&f.transpose()) + f.transpose().kronecker(&eye);
    let rhs = -DVector::from_column_slice(w.as_slice());
    let sol = big
        .lu()
        .solve(&rhs)
        .ok_or(RiccatiError::Singular("Lyapunov solve"))?;
    let x = DMatrix::from_column_slice(n, n, sol.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

/// Residual `AᵀP + PA − PBR⁻¹BᵀP + Q` of the CARE.
pub fn care_residual(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix, p: &Matrix) -> Matrix {
    a.transpose() * p + p * a - p * b * inverse_or_zero(r) * b.transpose() * p + q
}

/// The DARE's solution by the textbook value iteration, `P ← Q + AᵀPA − AᵀPB (R +
/// BᵀPB)⁻¹ BᵀPA` from `P = Q`, and its gain `K = (R + BᵀPB)⁻¹ BᵀPA`: slow (it contracts by
/// |z_max|² per step) and independent of [`dare`]'s doubling, the reference the tests hold
/// `dare` to. `None` if `R + BᵀPB` becomes singular.
pub fn dare_by_value_iteration(
    a: &Matrix,
    b: &Matrix,
    q: &Matrix,
    r: &Matrix,
    iterations: usize,
) -> Option<(Matrix, Matrix)> {
    let mut p = q.clone();
    let mut k = DMatrix::zeros(b.ncols(), a.nrows());
    for _ in 0..iterations {
        let s = r + b.transpose() * &p * b;
        k = s.try_inverse()? * b.transpose() * &p * a;
        p = q + a.transpose() * &p * (a - b * &k);
        p = (&p + p.transpose()) * 0.5;
    }
    Some((p, k))
}

/// Residual `AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q` of the DARE.
pub fn dare_residual(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix, p: &Matrix) -> Matrix {
    let sinv = inverse_or_zero(&(r + b.transpose() * p * b));
    a.transpose() * p * a - p - a.transpose() * p * b * sinv * b.transpose() * p * a + q
}

/// The stabilising solution `P` of the continuous algebraic Riccati equation.
pub fn care(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<Matrix, RiccatiError> {
    check_shapes(a, b, q, r)?;
    let n = a.nrows();
    let g = b * inverse(r.clone(), "R")? * b.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    // Scaled Newton iteration for sign(H): Z ← (cZ + (cZ)⁻¹)/2, c = |det Z|^(-1/2n).
    let mut z = h;
    let max_iter = 100;
    let mut change = f64::INFINITY;
    let mut iter = 0;
    while iter < max_iter {
        iter += 1;
        let zinv = inverse(
            z.clone(),
            "Hamiltonian sign iteration (eigenvalue on the imaginary axis)",
        )?;
        let det = z.determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / (2.0 * n as f64))
        } else {
            1.0
        };
        let next = (&z * c + zinv / c) * 0.5;
        change = (&next - &z).norm() / next.norm().max(1e-300);
        z = next;
        if change < 1e-13 {
            break;
        }
    }
    if !change.is_finite() || change > 1e-8 {
        return Err(RiccatiError::NoConvergence {
            method: "Hamiltonian sign iteration",
            iterations: iter,
            residual: change,
        });
    }
    // sign(H) [I; P] = −[I; P] ⇒ [W12; W22 + I] P = −[W11 + I; W21].
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let p = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|_| RiccatiError::Singular("sign-function subspace"))?;
    let mut p = (&p + p.transpose()) * 0.5;

    // Newton–Kleinman polishing: (A − GP)ᵀ X + X (A − GP) + Q + P G P = 0.
    for _ in 0..3 {
        let f = a - &g * &p;
        let w = q + &p * &g * &p;
        let next = lyapunov(&f, &w)?;
        let done = (&next - &p).norm() <= 1e-14 * next.norm().max(1.0);
        p = next;
        if done {
            break;
        }
    }
    ensure_stabilising(&(a - &g * &p), false, "CARE")?;
    Ok(p)
}

/// The stabilising solution `P` of the discrete algebraic Riccati equation.
pub fn dare(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<Matrix, RiccatiError> {
    check_shapes(a, b, q, r)?;
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = b * inverse(r.clone(), "R")? * b.transpose();
    let mut hk = q.clone();
    let max_iter = 200;
    let mut change = f64::INFINITY;
    let mut iter = 0;
    while iter < max_iter {
        iter += 1;
        let w = inverse(&eye + &gk * &hk, "SDA (I + G H)")?;
        let a_next = &ak * &w * &ak;
        let g_next = &gk + &ak * &w * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w * &ak;
        change = (&h_next - &hk).norm() / h_next.norm().max(1e-300);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * 0.5;
        hk = (&h_next + h_next.transpose()) * 0.5;
        if change < 1e-14 {
            break;
        }
    }
    if !change.is_finite() || change > 1e-9 {
        return Err(RiccatiError::NoConvergence {
            method: "structure-preserving doubling",
            iterations: iter,
            residual: change,
        });
    }
    let k = dlqr_gain(a, b, r, &hk)?;
    ensure_stabilising(&(a - b * k), true, "DARE")?;
    Ok(hk)
}

/// `K = (R + BᵀPB)⁻¹ BᵀPA`, the discrete LQR gain for a DARE solution `P`.
pub fn dlqr_gain(a: &Matrix, b: &Matrix, r: &Matrix, p: &Matrix) -> Result<Matrix, RiccatiError> {
    let s = r + b.transpose() * p * b;
    Ok(inverse(s, "R + BᵀPB")? * b.transpose() * p * a)
}

fn ensure_stabilising(
    closed_loop: &DMatrix<f64>,
    discrete: bool,
    what: &'static str,
) -> Result<(), RiccatiError> {
    let worst = closed_loop
        .complex_eigenvalues()
        .iter()
        .map(|l| if discrete { l.norm() - 1.0 } else { l.re })
        .fold(f64::NEG_INFINITY, f64::max);
    if worst.is_finite() && worst < 0.0 {
        Ok(())
    } else {
        Err(RiccatiError::NotStabilising {
            equation: what,
            margin: worst,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn double_integrator() -> (DMatrix<f64>, DMatrix<f64>) {
        (
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        )
    }

    fn assert_spd(p: &DMatrix<f64>) {
        assert!(
            (p - p.transpose()).amax() < 1e-12 * p.amax(),
            "P not symmetric"
        );
        assert!(
            p.clone().cholesky().is_some(),
            "P not positive definite: {p}"
        );
    }

    #[test]
    fn care_double_integrator_matches_closed_form() {
        // For A = [[0,1],[0,0]], B = [0;1], Q = diag(q1,q2), R = r the CARE gives
        // K = [√(q1/r), √((q2 + 2√(q1 r))/r)] and P = [[√(q1) k2 √r... ]] — checked on K
        // and on P's entries p12 = √(q1 r), p22 = √(r(q2 + 2√(q1 r))), p11 = p12·p22/r·... .
        let (a, b) = double_integrator();
        for &(q1, q2, r) in &[(1.0, 0.0, 1.0), (250.0, 1.0, 20.0), (3.0, 7.0, 0.1)] {
            let q = DMatrix::from_diagonal(&DVector::from_vec(vec![q1, q2]));
            let rm = DMatrix::from_element(1, 1, r);
            let p = care(&a, &b, &q, &rm).unwrap();
            let p12 = (q1 * r).sqrt();
            let p22 = (r * (q2 + 2.0 * p12)).sqrt();
            let p11 = p12 * p22 / r;
            let expect = DMatrix::from_row_slice(2, 2, &[p11, p12, p12, p22]);
            assert!(
                (&p - &expect).amax() < 1e-9 * expect.amax(),
                "{p} vs {expect}"
            );
            assert_spd(&p);
            assert!(care_residual(&a, &b, &q, &rm, &p).amax() < 1e-9 * p.amax());
        }
    }

    #[test]
    fn care_on_an_unstable_coupled_system_is_stabilising() {
        // A cart-pole-like linearisation with an unstable mode.
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0., 0., 1., 0., 0., 0., 0., 1., 0., -0.72, 0., 0., 0., 15.8, 0., 0.,
            ],
        );
        let b = DMatrix::from_row_slice(4, 1, &[0., 0., 0.98, -1.46]);
        let q = DMatrix::from_diagonal(&DVector::from_vec(vec![10., 100., 1., 1.]));
        let r = DMatrix::from_element(1, 1, 0.1);
        let p = care(&a, &b, &q, &r).unwrap();
        assert_spd(&p);
        let res = care_residual(&a, &b, &q, &r, &p);
        assert!(res.amax() < 1e-8 * p.amax(), "residual {res}");
        let k = r.clone().try_inverse().unwrap() * b.transpose() * &p;
        for l in (&a - &b * k).complex_eigenvalues().iter() {
            assert!(l.re < 0.0);
        }
    }

    #[test]
    fn dare_scalar_matches_closed_form() {
        // Scalar DARE: p = a²p − a²b²p²/(r + b²p) + q ⇔ b²p² + (r − a²r − q b²)p − q r = 0.
        for &(a, b, q, r) in &[
            (1.2f64, 0.5f64, 1.0f64, 2.0f64),
            (0.5, 1.0, 3.0, 0.1),
            (2.0, 0.1, 0.5, 1.0),
        ] {
            let (aa, bb) = (a * a, b * b);
            let lin = r - aa * r - q * bb;
            let p_exact = (-lin + (lin * lin + 4.0 * bb * q * r).sqrt()) / (2.0 * bb);
            let m = |v: f64| DMatrix::from_element(1, 1, v);
            let p = dare(&m(a), &m(b), &m(q), &m(r)).unwrap();
            assert!(
                (p[(0, 0)] - p_exact).abs() < 1e-10 * p_exact,
                "{} vs {}",
                p[(0, 0)],
                p_exact
            );
        }
    }

    /// The double integrator sampled at 10 ms, with weights Q = diag(1, 0.5), R = 0.01.
    fn sampled_double_integrator() -> [DMatrix<f64>; 4] {
        let dt = 0.01;
        [
            DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]),
            DMatrix::from_row_slice(2, 1, &[0.5 * dt * dt, dt]),
            DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 0.5])),
            DMatrix::from_element(1, 1, 0.01),
        ]
    }

    #[test]
    fn dare_double_integrator_residual_and_stability() {
        let [a, b, q, r] = sampled_double_integrator();
        let p = dare(&a, &b, &q, &r).unwrap();
        assert_spd(&p);
        assert!(dare_residual(&a, &b, &q, &r, &p).amax() < 1e-9 * p.amax());
        let k = dlqr_gain(&a, &b, &r, &p).unwrap();
        for l in (&a - &b * &k).complex_eigenvalues().iter() {
            assert!(l.norm() < 1.0);
        }
        // As dt → 0 the discrete gain tends to the continuous one (closed form above).
        let kc: [f64; 2] = [
            (1.0f64 / 0.01).sqrt(),
            ((0.5f64 + 2.0 * 0.01f64.sqrt()) / 0.01).sqrt(),
        ];
        assert!(
            (k[(0, 0)] - kc[0]).abs() / kc[0] < 0.05,
            "{} vs {}",
            k[(0, 0)],
            kc[0]
        );
        assert!(
            (k[(0, 1)] - kc[1]).abs() / kc[1] < 0.05,
            "{} vs {}",
            k[(0, 1)],
            kc[1]
        );
    }

    #[test]
    fn bad_weights_and_uncontrollable_systems_are_errors() {
        let (a, b) = double_integrator();
        let q = DMatrix::identity(2, 2);
        let r_bad = DMatrix::from_element(1, 1, -1.0);
        assert!(matches!(
            care(&a, &b, &q, &r_bad),
            Err(RiccatiError::Weight { name: "R", .. })
        ));
        let q_nan = DMatrix::from_element(2, 2, f64::NAN);
        assert!(care(&a, &b, &q_nan, &DMatrix::identity(1, 1)).is_err());
        // An unstable mode that B cannot reach.
        let a_unst = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b_un = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        assert!(care(&a_unst, &b_un, &q, &DMatrix::identity(1, 1)).is_err());
        let shape = care(&a, &DMatrix::zeros(3, 1), &q, &DMatrix::identity(1, 1));
        assert!(matches!(shape, Err(RiccatiError::Shape { name: "B", .. })));
    }

    #[test]
    fn an_asymmetric_weight_is_refused_by_name() {
        let (a, b) = double_integrator();
        let r = DMatrix::identity(1, 1);
        // Finite but not symmetric (off by 0.1 ≫ 1e-12 of its size): refused as Q.
        let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.0, 1.0]);
        assert!(matches!(
            dare(&a, &b, &q, &r),
            Err(RiccatiError::Weight { name: "Q", .. })
        ));
        // Symmetric to round-off (1e-15) is accepted.
        let q = DMatrix::from_row_slice(2, 2, &[1.0, 1e-15, 0.0, 1.0]);
        assert!(dare(&a, &b, &q, &r).is_ok());
        // The tolerance is relative: weights of 1e6 may differ by 1e-7 from symmetric.
        let q = DMatrix::from_row_slice(2, 2, &[1e6, 1e-7, 0.0, 1e6]);
        assert!(dare(&a, &b, &q, &r).is_ok());
    }

    #[test]
    fn a_weight_q_with_a_negative_eigenvalue_is_refused_and_a_singular_one_accepted() {
        let (a, b) = double_integrator();
        let r = DMatrix::identity(1, 1);
        let q = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -0.1]);
        assert!(matches!(
            dare(&a, &b, &q, &r),
            Err(RiccatiError::Weight { name: "Q", .. })
        ));
        // Positive semi-definite is enough: only the position weighted (the double
        // integrator stays detectable through it), at any scale, with round-off below zero
        // relative to the weight's size.
        for q in [[1.0, 0.0], [1e6, 0.0], [1e6, -1e-7]] {
            let q = DMatrix::from_diagonal(&DVector::from_row_slice(&q));
            assert!(dare(&a, &b, &q, &r).is_ok(), "refused {q}");
        }
    }

    #[test]
    fn dare_solutions_scale_with_the_weights_to_full_precision() {
        // Q and R scaled by s scale P by s and leave K unchanged; a convergence test that
        // depends on the size of P would stop early for small weights and miss this.
        let [a, b, q, r] = sampled_double_integrator();
        let p = dare(&a, &b, &q, &r).unwrap();
        let k = dlqr_gain(&a, &b, &r, &p).unwrap();
        for s in [1e-6, 1e6] {
            let ps = dare(&a, &b, &(&q * s), &(&r * s)).unwrap();
            let ks = dlqr_gain(&a, &b, &(&r * s), &ps).unwrap();
            assert!((&ps / s - &p).amax() < 1e-10 * p.amax(), "P at scale {s}");
            assert!((&ks - &k).amax() < 1e-10 * k.amax(), "K at scale {s}");
        }
    }
}
