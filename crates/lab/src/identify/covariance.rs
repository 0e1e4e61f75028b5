//! The statistics of a fit: the covariance of a least-squares problem at its optimum,
//! `s² (JᵀJ)⁺`, for a linear fit ([`linear_fit`]: equation errors) and for the keys of a
//! replay fit ([`key_statistics`], the start states eliminated), the degrees of freedom of
//! a variance in shares ([`effective_dof`]), and Student's t quantile for the intervals.
//!
//! The quantiles are written here rather than taken from `statrs`, whose releases pin a
//! different nalgebra than the workspace's (one version of each core crate): the normal
//! quantile by Acklam's rational approximation (relative error below 1.2e-9), and the t
//! quantile from it by the Cornish–Fisher expansion in 1/ν (Abramowitz and Stegun 26.7.5),
//! exact to 1e-4 for ν ≥ 10; below that by bisection on the t CDF through the regularised
//! incomplete beta function's continued fraction.

use nalgebra::{DMatrix, DVector};

/// The relative cut-off of the pseudo-inverses: a noise-free log's covariance can lie far
/// below any absolute one, so singular values below this share of the largest are dropped.
const RELATIVE_CUT: f64 = 1e-13;

/// `(JᵀJ)⁺`: the covariance of a least-squares problem's unknowns per unit of residual
/// variance, at its optimum `J`.
pub fn normal_inverse(j: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let jtj = j.transpose() * j;
    let cut = RELATIVE_CUT * jtj.norm().max(1e-300);
    jtj.pseudo_inverse(cut).ok()
}

/// A linear least-squares fit `X c ≈ y` and its statistics.
#[derive(Clone, Debug)]
pub struct LinearFit {
    /// The coefficients.
    pub coefficients: DVector<f64>,
    /// Their covariance, `s² (XᵀX)⁺`.
    pub covariance: DMatrix<f64>,
    /// Degrees of freedom, rows − coefficients.
    pub dof: usize,
    /// The residual variance `s² = RSS / dof`.
    pub s2: f64,
    /// Singular values of `X` with each column scaled as asked, largest first.
    pub singular: Vec<f64>,
}

impl LinearFit {
    /// Coefficient `i`'s standard error.
    pub fn std_error(&self, i: usize) -> f64 {
        self.covariance[(i, i)].max(0.0).sqrt()
    }

    /// Half the 95% interval of coefficient `i`.
    pub fn half_interval(&self, i: usize) -> f64 {
        t_quantile(0.975, self.dof as f64) * self.std_error(i)
    }
}

/// The least-squares fit of `y` on the columns of `x` (by SVD), with its covariance and the
/// singular values of `x` with column `j` scaled by `scales[j]` (to one unit of each
/// regressor); none with no more rows than columns or no solution.
pub fn linear_fit(x: &DMatrix<f64>, y: &DVector<f64>, scales: &[f64]) -> Option<LinearFit> {
    let (m, p) = x.shape();
    if m <= p {
        return None;
    }
    let coefficients = x.clone().svd(true, true).solve(y, 1e-12).ok()?;
    let dof = m - p;
    let s2 = (y - x * &coefficients).norm_squared() / dof as f64;
    let covariance = normal_inverse(x)? * s2;
    let scaled = DMatrix::from_fn(m, p, |i, j| x[(i, j)] * scales[j]);
    let mut singular: Vec<f64> = scaled
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    singular.sort_by(|a, b| b.total_cmp(a));
    Some(LinearFit {
        coefficients,
        covariance,
        dof,
        s2,
        singular,
    })
}

/// The keys' statistics at a replay fit's optimum.
#[derive(Clone, Debug)]
pub struct KeyStatistics {
    /// The keys' covariance: `s²` times their block of `(JᵀJ)⁺` over keys and start states
    /// together (the start states' uncertainty included), plus any other share given.
    pub covariance: DMatrix<f64>,
    /// Singular values of the keys' information (the start states eliminated), each key
    /// scaled by its range, largest first.
    pub singular: Vec<f64>,
    /// Each key's information, scaled by its range (the square root of its diagonal).
    pub information: Vec<f64>,
    /// Their correlation matrix.
    pub correlation: Vec<Vec<f64>>,
}

/// The statistics of the keys from their block of `(JᵀJ)⁻¹` (`key_block`, the start states
/// eliminated), the residual variance `s2`, and a further covariance of the keys (`extra`:
/// the engine floor's) added to theirs; `widths` are the keys' ranges.
pub fn key_statistics(
    key_block: &DMatrix<f64>,
    s2: f64,
    extra: Option<&DMatrix<f64>>,
    widths: &[f64],
) -> Option<KeyStatistics> {
    let p = widths.len();
    let mut covariance = key_block * s2;
    if let Some(extra) = extra {
        covariance += extra;
    }
    let w = DMatrix::from_diagonal(&DVector::from_column_slice(widths));
    // Information about the keys (start states eliminated), each scaled by its range. The
    // cut-off is relative: a noise-free log's covariance can lie far below any absolute one.
    let cut = RELATIVE_CUT * key_block.norm().max(1e-300);
    let information = key_block.clone().pseudo_inverse(cut).ok()?;
    let scaled = &w * &information * &w;
    let mut singular: Vec<f64> = scaled
        .clone()
        .symmetric_eigenvalues()
        .iter()
        .map(|e| e.max(0.0).sqrt())
        .collect();
    singular.sort_by(|a, b| b.total_cmp(a));
    let correlation = (0..p)
        .map(|a| {
            (0..p)
                .map(|b| covariance[(a, b)] / (covariance[(a, a)] * covariance[(b, b)]).sqrt())
                .collect()
        })
        .collect();
    Some(KeyStatistics {
        information: (0..p).map(|c| scaled[(c, c)].max(0.0).sqrt()).collect(),
        covariance,
        singular,
        correlation,
    })
}

/// The Welch–Satterthwaite degrees of freedom of a sum of variance estimates, each
/// `(variance, its degrees of freedom)`: the t quantile of an interval whose variance has
/// shares estimated from different numbers of values (the noise's from the residuals, the
/// engine floor's from a few replays). A share of zero variance does not count.
pub fn effective_dof(parts: &[(f64, f64)]) -> f64 {
    let total: f64 = parts.iter().map(|(v, _)| v.max(0.0)).sum();
    let spread: f64 = parts
        .iter()
        .filter(|(v, _)| *v > 0.0)
        .map(|(v, dof)| v * v / dof)
        .sum();
    if spread > 0.0 {
        total * total / spread
    } else {
        parts.iter().map(|(_, d)| *d).fold(f64::INFINITY, f64::min)
    }
}

/// The standard normal quantile: `P(Z ≤ z) = p`.
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let low = 0.02425;
    if p < low {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - low {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}

/// The quantile of Student's t with `dof` degrees of freedom: `P(T ≤ t) = p`.
pub fn t_quantile(p: f64, dof: f64) -> f64 {
    if dof.is_nan() || dof <= 0.0 {
        return f64::NAN;
    }
    if dof < 10.0 {
        return t_quantile_bisection(p, dof);
    }
    let z = normal_quantile(p);
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    let g1 = (z3 + z) / 4.0;
    let g2 = (5.0 * z5 + 16.0 * z3 + 3.0 * z) / 96.0;
    let g3 = (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / 384.0;
    z + g1 / dof + g2 / dof.powi(2) + g3 / dof.powi(3)
}

fn ln_gamma(x: f64) -> f64 {
    // Lanczos (g = 7, n = 9).
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.5203681218851,
        -1259.1392167224028,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507343278686905,
        -0.13857109526572012,
        9.984_369_578_019_572e-6,
        1.5056327351493116e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function `I_x(a, b)` (Lentz's continued fraction).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp() / a;
    let tiny = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    d = if d.abs() < tiny { tiny } else { d };
    d = 1.0 / d;
    let mut f = d;
    for m in 1..300 {
        let m = m as f64;
        for numerator in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + numerator * d;
            d = if d.abs() < tiny { tiny } else { d };
            c = 1.0 + numerator / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    front * f
}

/// The CDF of Student's t.
pub fn t_cdf(t: f64, dof: f64) -> f64 {
    let x = dof / (dof + t * t);
    let tail = 0.5 * incomplete_beta(x, dof / 2.0, 0.5);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

fn t_quantile_bisection(p: f64, dof: f64) -> f64 {
    let (mut lo, mut hi) = (-1e3, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, dof) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table values (Abramowitz and Stegun, table 26.10; any statistics table).
    #[test]
    fn quantiles_match_the_tables() {
        assert!((normal_quantile(0.975) - 1.959964).abs() < 1e-6);
        assert!((normal_quantile(0.5)).abs() < 1e-12);
        assert!((normal_quantile(0.001) + 3.090232).abs() < 1e-6);
        for (dof, q) in [
            (1.0, 12.7062),
            (2.0, 4.3027),
            (5.0, 2.5706),
            (10.0, 2.2281),
            (30.0, 2.0423),
            (120.0, 1.9799),
        ] {
            let t = t_quantile(0.975, dof);
            assert!((t - q).abs() < 2e-4, "ν = {dof}: {t} vs {q}");
        }
        // The CDF inverts the quantile across the switch between the two methods.
        for dof in [3.0, 9.0, 11.0, 50.0] {
            assert!((t_cdf(t_quantile(0.9, dof), dof) - 0.9).abs() < 1e-4);
        }
    }

    /// Simple regression `y = a + b x` with noise of σ = 3 (s² near 9, far from 1): the
    /// fit's covariance against the closed form, `var b = s² / Sxx` and
    /// `var a = s² (1/n + x̄² / Sxx)`, and the t quantile of n − 2 degrees of freedom.
    #[test]
    fn a_linear_fit_has_the_closed_form_covariance_with_its_residual_variance() {
        let n = 40;
        let xs: Vec<f64> = (0..n).map(|i| i as f64 * 0.5).collect();
        // A fixed, zero-mean pattern of ±3 and ±1.5: residuals of a known size.
        let noise = |i: usize| [3.0, -3.0, 1.5, -1.5][i % 4] * if i % 8 < 4 { 1.0 } else { -1.0 };
        let y = DVector::from_iterator(n, (0..n).map(|i| 2.0 + 0.7 * xs[i] + noise(i)));
        let x = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { xs[i] });
        let fit = linear_fit(&x, &y, &[1.0, 1.0]).unwrap();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let sxx: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        let rss: f64 = (0..n)
            .map(|i| (y[i] - fit.coefficients[0] - fit.coefficients[1] * xs[i]).powi(2))
            .sum();
        let s2 = rss / (n - 2) as f64;
        assert!(s2 > 4.0, "s² = {s2}: the test wants it far from 1");
        assert!((fit.s2 - s2).abs() < 1e-9 * s2);
        let var_b = s2 / sxx;
        let var_a = s2 * (1.0 / n as f64 + mean * mean / sxx);
        assert!((fit.covariance[(1, 1)] / var_b - 1.0).abs() < 1e-9);
        assert!((fit.covariance[(0, 0)] / var_a - 1.0).abs() < 1e-9);
        let half = t_quantile(0.975, (n - 2) as f64) * var_b.sqrt();
        assert!((fit.half_interval(1) / half - 1.0).abs() < 1e-9);
    }

    /// The keys' covariance is s² times their block of `(JᵀJ)⁺`, plus any extra share; with
    /// an orthogonal `J` the block is diagonal, `1 / |column|²`.
    #[test]
    fn the_keys_covariance_scales_with_the_residual_variance() {
        let j = DMatrix::from_row_slice(
            4,
            3,
            &[
                2.0, 0.0, 0.0, //
                0.0, 1.0, 0.0, //
                0.0, 0.0, 4.0, //
                0.0, 0.0, 0.0,
            ],
        );
        let inverse = normal_inverse(&j).unwrap();
        let extra = DMatrix::from_diagonal_element(2, 2, 0.5);
        let keys = inverse.view((0, 0), (2, 2)).into_owned();
        let s = key_statistics(&keys, 9.0, Some(&extra), &[1.0, 10.0]).unwrap();
        assert!((s.covariance[(0, 0)] - (9.0 / 4.0 + 0.5)).abs() < 1e-12);
        assert!((s.covariance[(1, 1)] - (9.0 + 0.5)).abs() < 1e-12);
        assert!(s.correlation[0][1].abs() < 1e-12);
        // Information scaled by the ranges: 2 × 1 and 1 × 10.
        assert!((s.information[0] - 2.0).abs() < 1e-9 && (s.information[1] - 10.0).abs() < 1e-9);
        assert!((s.singular[0] - 10.0).abs() < 1e-9 && (s.singular[1] - 2.0).abs() < 1e-9);
    }

    /// One share alone keeps its own degrees of freedom; two equal shares of 10 and 1000
    /// degrees give about twice the smaller (Welch–Satterthwaite: (2v)² / (v²/10 + v²/1000)).
    #[test]
    fn the_effective_degrees_of_freedom_follow_the_larger_share() {
        assert_eq!(effective_dof(&[(2.0, 30.0), (0.0, 12.0)]), 30.0);
        let two = effective_dof(&[(1.0, 10.0), (1.0, 1000.0)]);
        assert!((two - 4.0 / 0.101).abs() < 1e-9, "{two}");
        assert!(effective_dof(&[(1e-9, 12.0), (1.0, 5000.0)]) > 4999.0);
    }
}
