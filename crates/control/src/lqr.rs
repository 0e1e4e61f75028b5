//! LQR designs: continuous (CARE) or discrete at a controller period (DARE on the exact
//! zero-order-hold discretisation).

use crate::riccati::{care, dare, dlqr_gain, RiccatiError};
use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

/// Which Riccati equation the design solved.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LqrKind {
    /// `u = −Kx` in continuous time, `∫ xᵀQx + uᵀRu dt`.
    Continuous,
    /// `u_k = −K x_k` at period `dt`, `Σ x_kᵀQx_k + u_kᵀRu_k` on the ZOH model.
    Discrete {
        /// Controller period (s).
        dt: f64,
    },
}

/// A finished LQR design with everything a report needs.
#[derive(Clone, Debug)]
pub struct LqrDesign {
    /// Continuous or discrete.
    pub kind: LqrKind,
    /// The gain `K` (inputs × states).
    pub k: DMatrix<f64>,
    /// The Riccati solution.
    pub p: DMatrix<f64>,
    /// Eigenvalues of the closed loop: of `A − BK` (continuous) or `Ad − BdK` (discrete).
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
}

impl LqrDesign {
    /// Continuous-time LQR.
    pub fn continuous(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> Result<Self, RiccatiError> {
        let p = care(a, b, q, r)?;
        let rinv = r.clone().try_inverse().ok_or(RiccatiError::Singular("R"))?;
        let k = rinv * b.transpose() * &p;
        let closed_loop_eigenvalues = (a - b * &k).complex_eigenvalues().iter().copied().collect();
        Ok(Self {
            kind: LqrKind::Continuous,
            k,
            p,
            closed_loop_eigenvalues,
        })
    }

    /// [`LqrDesign::discrete`] with diagonal weights: `Q = diag(q)`, `R = diag(r)`.
    pub fn discrete_diagonal(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &[f64],
        r: &[f64],
        dt: f64,
    ) -> Result<Self, RiccatiError> {
        let diagonal = |w: &[f64]| DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(w));
        Self::discrete(a, b, &diagonal(q), &diagonal(r), dt)
    }

    /// Discrete-time LQR at period `dt` on the zero-order-hold discretisation of `(A, B)`.
    pub fn discrete(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        dt: f64,
    ) -> Result<Self, RiccatiError> {
        let (ad, bd) = zoh(a, b, dt);
        let p = dare(&ad, &bd, q, r)?;
        let k = dlqr_gain(&ad, &bd, r, &p)?;
        let closed_loop_eigenvalues = (&ad - &bd * &k)
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect();
        Ok(Self {
            kind: LqrKind::Discrete { dt },
            k,
            p,
            closed_loop_eigenvalues,
        })
    }

    /// The closed-loop eigenvalues as continuous-time poles: as they are for a continuous
    /// design, `ln(z)/dt` for a discrete one.
    pub fn continuous_poles(&self) -> Vec<Complex<f64>> {
        match self.kind {
            LqrKind::Continuous => self.closed_loop_eigenvalues.clone(),
            LqrKind::Discrete { dt } => self
                .closed_loop_eigenvalues
                .iter()
                .map(|z| z.ln() / dt)
                .collect(),
        }
    }

    /// `u = −K x`.
    pub fn control(&self, x: &DVector<f64>) -> DVector<f64> {
        -(&self.k * x)
    }
}

/// Exact zero-order-hold discretisation: `exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]`.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    big.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = big.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The zero-order-hold model by its defining integrals, summed as power series:
    /// `Ad = Σ (A dt)ᵏ / k!`, `Bd = Σ Aᵏ dt^(k+1) / (k+1)! · B` (no matrix exponential).
    fn zoh_by_series(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = a.nrows();
        let (mut ad, mut integral) = (DMatrix::identity(n, n), DMatrix::identity(n, n) * dt);
        let mut term = DMatrix::identity(n, n);
        for k in 1..40 {
            term = &term * a * (dt / k as f64);
            ad += &term;
            integral += &term * (dt / (k + 1) as f64);
        }
        (ad, integral * b)
    }

    #[test]
    fn the_discrete_design_is_the_dare_of_the_zero_order_hold_model_at_its_step() {
        // An unstable, coupled plant (an inverted pendulum on a cart, linearised): the gain
        // of `discrete` must be the one value iteration of the Riccati recursion converges
        // to on the ZOH model at the same step, built here without `zoh` or `dare`. At two
        // steps, since a forward-Euler model (I + A dt, B dt) agrees with the ZOH to O(dt²)
        // and would pass at one small step with a loose tolerance: with it in place of the
        // ZOH the gains differ by 1.1e-2 relative already at 10 ms, far above the 1e-8
        // allowed here (the recursion converges to round-off).
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.72, 0.0, 0.0, 0.0, 15.8, 0.0, 0.0,
            ],
        );
        let b = DMatrix::from_column_slice(4, 1, &[0.0, 0.0, 0.98, -1.46]);
        let q = DMatrix::from_diagonal(&DVector::from_row_slice(&[10.0, 100.0, 1.0, 1.0]));
        let r = DMatrix::from_element(1, 1, 1.0);
        for dt in [0.01, 0.05] {
            let design = LqrDesign::discrete(&a, &b, &q, &r, dt).unwrap();
            assert_eq!(design.kind, LqrKind::Discrete { dt });
            let (ad, bd) = zoh_by_series(&a, &b, dt);
            let (_, k) = crate::riccati::dare_by_value_iteration(&ad, &bd, &q, &r, 20_000).unwrap();
            let gap = (&k - &design.k).amax() / k.amax();
            assert!(
                gap < 1e-8,
                "dt {dt}: K {} vs {k}, relative gap {gap:.2e}",
                design.k
            );
        }
    }

    #[test]
    fn zoh_of_the_double_integrator_is_exact() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (ad, bd) = zoh(&a, &b, 0.1);
        let ad_exact = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.0, 1.0]);
        let bd_exact = DMatrix::from_row_slice(2, 1, &[0.005, 0.1]);
        assert!((ad - ad_exact).amax() < 1e-14);
        assert!((bd - bd_exact).amax() < 1e-14);
    }

    #[test]
    fn discrete_design_approaches_continuous_as_dt_shrinks() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 2.0, -0.1]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::from_element(1, 1, 0.5);
        let kc = LqrDesign::continuous(&a, &b, &q, &r).unwrap().k;
        // The discrete cost sums per sample; Q·dt, R·dt make it a Riemann sum of the
        // continuous one, so K_d → K_c with an O(dt) difference.
        let dt = 1e-3;
        let kd = LqrDesign::discrete(&a, &b, &(&q * dt), &(&r * dt), dt)
            .unwrap()
            .k;
        assert!((&kd - &kc).amax() / kc.amax() < 5e-3, "{kd} vs {kc}");
    }

    /// An unstable, lightly damped plant (poles at ≈ +1.36 and −1.46 rad/s) and weights.
    fn plant() -> [DMatrix<f64>; 4] {
        [
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 2.0, -0.1]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::identity(2, 2),
            DMatrix::from_element(1, 1, 0.5),
        ]
    }

    fn sorted_by_real_part(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn a_discrete_design_reports_the_stable_poles_of_its_sampled_loop() {
        let [a, b, q, r] = plant();
        let dt = 0.05;
        let d = LqrDesign::discrete(&a, &b, &q, &r, dt).unwrap();
        // The closed loop of the ZOH model under u = −K x, stepped here from two initial
        // states: each step is Ad x − Bd K x, and over many steps the state shrinks as fast
        // as the slowest reported eigenvalue promises.
        let (ad, bd) = zoh(&a, &b, dt);
        let slowest = d
            .closed_loop_eigenvalues
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        assert!(slowest < 1.0, "a stabilising design: |z| = {slowest}");
        for x0 in [[1.0, 0.0], [0.0, 1.0]] {
            let mut x = DVector::from_row_slice(&x0);
            for _ in 0..200 {
                x = &ad * &x + &bd * d.control(&x);
            }
            // 200 steps at the slowest rate; the second eigenvalue's share only lowers it,
            // and a non-normal transient is bounded by the eigenvector conditioning (< 10 here).
            let bound = 10.0 * slowest.powi(200);
            assert!(x.norm() <= bound, "|x_200| = {} > {bound}", x.norm());
            assert!(
                x.norm() >= 1e-3 * slowest.powi(200),
                "decays no faster than promised"
            );
        }
    }

    #[test]
    fn continuous_poles_of_a_discrete_design_approach_those_of_the_continuous_design() {
        let [a, b, q, r] = plant();
        let c = LqrDesign::continuous(&a, &b, &q, &r).unwrap();
        // With Q·dt, R·dt the designs converge as dt → 0, and ln(z)/dt of the sampled loop's
        // poles converges to eig(A − B K_c); the gap is O(dt) (2e-3 of |s| here at 1 ms).
        let dt = 1e-3;
        let d = LqrDesign::discrete(&a, &b, &(&q * dt), &(&r * dt), dt).unwrap();
        let (sc, sd) = (
            sorted_by_real_part(c.continuous_poles()),
            sorted_by_real_part(d.continuous_poles()),
        );
        assert_eq!(sc.len(), 2);
        for (pc, pd) in sc.iter().zip(&sd) {
            assert!(pc.re < 0.0, "continuous design stable: {pc}");
            assert!((pc - pd).norm() < 1e-2 * pc.norm(), "{pd} vs {pc}");
        }
        // And they are the continuous loop's own eigenvalues: det(sI − (A − B K)) = 0.
        let closed = &a - &b * &c.k;
        for s in &sc {
            let m = closed.map(Complex::from) - DMatrix::identity(2, 2) * *s;
            assert!(m.determinant().norm() < 1e-9, "{s} is not a pole");
        }
    }
}
