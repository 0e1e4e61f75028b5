//! The normal equations of a least-squares problem in blocks, assembled block by block and
//! solved by eliminating each block's own unknowns (a Schur complement), so that memory and
//! time are linear in the number of blocks.
//!
//! The unknowns are `p` global ones (the keys), shared by every block, and `n` local ones
//! per block (a segment's start state), which touch only their own block's residuals. The
//! Jacobian of block `s` is `[A_s | B_s]`, and `JᵀJ` is an arrowhead:
//!
//! ```text
//! | U    W_1  W_2  … |      U   = Σ A_sᵀ A_s      (p × p)
//! | W_1ᵀ V_1         |      W_s = A_sᵀ B_s        (p × n)
//! | W_2ᵀ      V_2    |      V_s = B_sᵀ B_s        (n × n)
//! | …             …  |
//! ```
//!
//! with the gradient `g = Jᵀ r` in the same blocks. A damped step `(JᵀJ + λ D) δ = −g` is
//! solved by eliminating every `δ_s`: `(U' − Σ W_s V_s'⁻¹ W_sᵀ) δ_k = −g_k + Σ W_s V_s'⁻¹ g_s`,
//! then `δ_s = V_s'⁻¹ (−g_s − W_sᵀ δ_k)`, each primed block damped by `λ` times its diagonal.
//! The keys' block of `(JᵀJ)⁻¹` is the inverse of the undamped Schur complement.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// One block's share of the normal equations.
#[derive(Clone, Debug)]
pub struct BlockShare {
    /// `W_s = A_sᵀ B_s`.
    pub w: DMatrix<f64>,
    /// `V_s = B_sᵀ B_s`.
    pub v: DMatrix<f64>,
    /// `B_sᵀ r_s`.
    pub g: DVector<f64>,
}

impl BlockShare {
    /// The share of a block whose Jacobian is `[a | b]` at residuals `r`, and its part of
    /// the keys' `U = Aᵀ A` and `Aᵀ r`.
    pub fn of(a: &DMatrix<f64>, b: &DMatrix<f64>, r: &[f64]) -> (Self, DMatrix<f64>, DVector<f64>) {
        let r = DVector::from_column_slice(r);
        let share = Self {
            w: a.transpose() * b,
            v: b.transpose() * b,
            g: b.transpose() * &r,
        };
        (share, a.transpose() * a, a.transpose() * r)
    }
}

/// The normal equations of every block at one point.
#[derive(Clone, Debug)]
pub struct Normal {
    /// `U = Σ A_sᵀ A_s`.
    pub u: DMatrix<f64>,
    /// `g_k = Σ A_sᵀ r_s`.
    pub g: DVector<f64>,
    /// Each block's share.
    pub blocks: Vec<BlockShare>,
}

/// A step of every unknown: the keys', then each block's.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The keys' step.
    pub keys: DVector<f64>,
    /// Each block's step.
    pub blocks: Vec<DVector<f64>>,
}

/// `m` with `λ` times its diagonal added, each diagonal entry at least [`DAMPING_FLOOR`] of
/// the largest, so that a direction the residuals hardly see is damped like one they do
/// see a little, and the step does not wander along it.
fn damped(m: &DMatrix<f64>, lambda: f64) -> DMatrix<f64> {
    let largest = (0..m.nrows()).map(|i| m[(i, i)]).fold(0.0, f64::max);
    // A group the residuals do not see at all is damped by 1: its gradient is zero, and so
    // is its step.
    let floor = if largest > 0.0 {
        DAMPING_FLOOR * largest
    } else {
        1.0
    };
    let mut d = m.clone();
    for i in 0..m.nrows() {
        d[(i, i)] += lambda * m[(i, i)].max(floor);
    }
    d
}

/// The smallest damping of an unknown, as a share of the largest diagonal entry of its
/// group (the keys', or one block's start state).
const DAMPING_FLOOR: f64 = 1e-6;

/// The pseudo-inverse of a symmetric positive semi-definite `m`, from its eigenvalues: the
/// directions whose eigenvalue is below [`INFORMATION_CUT`] of the largest are dropped (an
/// unknown the residuals do not see gets no variance, and does not swamp the others).
pub fn spd_inverse(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    if n == 0 || !m.iter().all(|v| v.is_finite()) {
        return DMatrix::zeros(n, n);
    }
    let eigen = m.clone().symmetric_eigen();
    let largest = eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
    let mut inverse = DMatrix::zeros(n, n);
    for (k, e) in eigen.eigenvalues.iter().enumerate() {
        if *e > INFORMATION_CUT * largest && *e > 0.0 {
            let v = eigen.eigenvectors.column(k);
            inverse += v * v.transpose() / *e;
        }
    }
    inverse
}

/// The share of the largest eigenvalue below which [`spd_inverse`] drops a direction: the
/// square of the `1e-6` of the largest key's information below which a key is reported as
/// not excited by the log.
pub const INFORMATION_CUT: f64 = 1e-12;

impl Normal {
    /// The number of keys.
    pub fn keys(&self) -> usize {
        self.u.nrows()
    }

    /// The damped step `(JᵀJ + λ D) δ = −g` with `D` the diagonal of `JᵀJ` (floored in
    /// each group, [`damped`]).
    pub fn step(&self, lambda: f64) -> Step {
        let p = self.keys();
        // Each block's damped inverse and what it takes off the keys' system.
        let parts: Vec<(DMatrix<f64>, DMatrix<f64>, DVector<f64>)> = self
            .blocks
            .par_iter()
            .map(|b| {
                let inv = spd_inverse(&damped(&b.v, lambda));
                let wv = &b.w * &inv;
                (inv, &wv * b.w.transpose(), wv * &b.g)
            })
            .collect();
        let mut schur = damped(&self.u, lambda);
        let mut rhs = -&self.g;
        for (_, less, more) in &parts {
            schur -= less;
            rhs += more;
        }
        let keys = if p == 0 {
            DVector::zeros(0)
        } else {
            spd_inverse(&schur) * rhs
        };
        let blocks = self
            .blocks
            .par_iter()
            .zip(&parts)
            .map(|(b, (inv, _, _))| inv * (-&b.g - b.w.transpose() * &keys))
            .collect();
        Step { keys, blocks }
    }

    /// `gᵀ δ`.
    pub fn gradient_dot(&self, step: &Step) -> f64 {
        let blocks: f64 = (self.blocks.iter().zip(&step.blocks))
            .map(|(b, d)| b.g.dot(d))
            .sum();
        self.g.dot(&step.keys) + blocks
    }

    /// `δᵀ JᵀJ δ`.
    pub fn curvature(&self, step: &Step) -> f64 {
        let k = &step.keys;
        let mut total = k.dot(&(&self.u * k));
        for (b, d) in self.blocks.iter().zip(&step.blocks) {
            total += 2.0 * k.dot(&(&b.w * d)) + d.dot(&(&b.v * d));
        }
        total
    }

    /// The largest cosine between the residuals and a column of the Jacobian,
    /// `|g_j| / (‖r‖ ‖J_j‖)` (MINPACK's `gnorm`): zero at a stationary point.
    pub fn gradient_cosine(&self, cost: f64) -> f64 {
        let norm = cost.sqrt().max(1e-300);
        let cosine = |g: f64, jj: f64| {
            if jj > 0.0 {
                g.abs() / (jj.sqrt() * norm)
            } else {
                0.0
            }
        };
        let keys = (0..self.keys()).map(|i| cosine(self.g[i], self.u[(i, i)]));
        let blocks = self
            .blocks
            .iter()
            .flat_map(|b| (0..b.g.len()).map(move |i| cosine(b.g[i], b.v[(i, i)])));
        keys.chain(blocks).fold(0.0, f64::max)
    }

    /// `‖D^½ δ‖`, the scaled length of a step.
    pub fn scaled_length(&self, step: &Step) -> f64 {
        let keys = (0..self.keys()).map(|i| self.u[(i, i)] * step.keys[i].powi(2));
        let blocks = (self.blocks.iter().zip(&step.blocks))
            .flat_map(|(b, d)| (0..d.len()).map(move |i| b.v[(i, i)] * d[i].powi(2)));
        keys.chain(blocks).sum::<f64>().sqrt()
    }

    /// The keys' block of `(JᵀJ)⁻¹`: the inverse of `U − Σ W_s V_s⁻¹ W_sᵀ`, the start states
    /// eliminated (pseudo-inverses where a block or the complement is singular).
    pub fn key_covariance_per_unit_variance(&self) -> DMatrix<f64> {
        spd_inverse(&self.schur())
    }

    /// `U − Σ W_s V_s⁻¹ W_sᵀ`: the keys' information with the start states eliminated.
    pub fn schur(&self) -> DMatrix<f64> {
        let less: Vec<DMatrix<f64>> = self
            .blocks
            .par_iter()
            .map(|b| &b.w * spd_inverse(&b.v) * b.w.transpose())
            .collect();
        less.iter().fold(self.u.clone(), |s, l| s - l)
    }

    /// The keys' part of the least-squares step `−(JᵀJ)⁻¹ Jᵀ d` for residual differences
    /// whose projections are `a_d = Σ A_sᵀ d_s` and, per block, `b_d = B_sᵀ d_s`.
    pub fn key_step_of(&self, a_d: &DVector<f64>, b_d: &[DVector<f64>]) -> DVector<f64> {
        let mut rhs = a_d.clone();
        for (b, bd) in self.blocks.iter().zip(b_d) {
            rhs -= &b.w * spd_inverse(&b.v) * bd;
        }
        -(self.key_covariance_per_unit_variance() * rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random-looking but fixed arrowhead problem: two keys and three blocks of two
    /// locals each, its Jacobian written out whole.
    fn problem() -> (Normal, DMatrix<f64>, DVector<f64>) {
        let (p, n, rows) = (2, 2, 5);
        let value = |i: usize, j: usize| ((i * 7 + j * 13) % 11) as f64 / 5.0 - 1.0;
        let blocks = 3;
        let mut j = DMatrix::zeros(blocks * rows, p + blocks * n);
        let mut r = DVector::zeros(blocks * rows);
        let mut normal = Normal {
            u: DMatrix::zeros(p, p),
            g: DVector::zeros(p),
            blocks: Vec::new(),
        };
        for s in 0..blocks {
            let a = DMatrix::from_fn(rows, p, |i, k| value(s * rows + i, k));
            let b = DMatrix::from_fn(rows, n, |i, k| {
                value(s * rows + i, k + 5) + 2.0 * f64::from(u8::from(i == k))
            });
            let rs: Vec<f64> = (0..rows).map(|i| value(i + s, 9)).collect();
            let (share, u, g) = BlockShare::of(&a, &b, &rs);
            normal.u += u;
            normal.g += g;
            normal.blocks.push(share);
            j.view_mut((s * rows, 0), (rows, p)).copy_from(&a);
            j.view_mut((s * rows, p + s * n), (rows, n)).copy_from(&b);
            r.rows_mut(s * rows, rows).copy_from_slice(&rs);
        }
        (normal, j, r)
    }

    /// The block elimination against the dense solve of the whole system: the damped step,
    /// its gradient product and curvature, and the keys' covariance block.
    #[test]
    fn the_block_solve_equals_the_dense_solve_of_the_whole_system() {
        let (normal, j, r) = problem();
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        for lambda in [0.0, 1e-3, 1.0] {
            let mut damped = jtj.clone();
            for i in 0..jtj.nrows() {
                damped[(i, i)] += lambda * jtj[(i, i)];
            }
            let dense = damped.clone().lu().solve(&(-&g)).unwrap();
            let step = normal.step(lambda);
            let flat: Vec<f64> = step
                .keys
                .iter()
                .chain(step.blocks.iter().flatten())
                .copied()
                .collect();
            for (a, b) in flat.iter().zip(dense.iter()) {
                assert!(
                    (a - b).abs() < 1e-9 * (1.0 + b.abs()),
                    "λ {lambda}: {a} vs {b}"
                );
            }
            let d = DVector::from_vec(flat);
            assert!((normal.gradient_dot(&step) - g.dot(&d)).abs() < 1e-9);
            assert!((normal.curvature(&step) - d.dot(&(&jtj * &d))).abs() < 1e-9);
        }
        let inverse = jtj.clone().try_inverse().unwrap();
        let keys = normal.key_covariance_per_unit_variance();
        for a in 0..2 {
            for b in 0..2 {
                assert!((keys[(a, b)] - inverse[(a, b)]).abs() < 1e-9, "({a}, {b})");
            }
        }
        // The keys' step for a residual difference d, against the dense least squares.
        let d = DVector::from_fn(r.len(), |i, _| (i as f64).sin());
        let a_d = j.columns(0, 2).transpose() * &d;
        let b_d: Vec<DVector<f64>> = (0..3)
            .map(|s| j.view((0, 2 + 2 * s), (j.nrows(), 2)).transpose() * &d)
            .collect();
        let dense = -(&inverse * (j.transpose() * &d));
        let blocked = normal.key_step_of(&a_d, &b_d);
        assert!((blocked - dense.rows(0, 2)).amax() < 1e-9);
    }
}
