//! Which points a sweep runs: the full grid of its axes, or `n` points sampled over their
//! ranges by a seeded design — Latin hypercube, scrambled Sobol or independent uniform.

use super::axis::Axis;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How sampled points are placed in the unit cube.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Latin hypercube: each axis's range cut into `n` equal strata, one point in each,
    /// the strata paired at random across axes.
    Lhs,
    /// Owen-scrambled Sobol sequence (Burley's hash-based scrambling; the `sobol_burley`
    /// crate), low discrepancy in every projection.
    Sobol,
    /// Independent uniform draws.
    Uniform,
}

impl std::str::FromStr for Sampling {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lhs" => Ok(Self::Lhs),
            "sobol" => Ok(Self::Sobol),
            "uniform" => Ok(Self::Uniform),
            _ => Err(format!("--design {s}: expected lhs, sobol or uniform")),
        }
    }
}

/// The points of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Design {
    /// Every combination of the axes' grid values, the first axis varying fastest;
    /// `default_count` values for a range without its own count.
    Grid {
        /// Values of an axis given as `key=a..b` without `:n`.
        default_count: usize,
    },
    /// `points` points over the axes' ranges.
    Sampled {
        /// The placement.
        sampling: Sampling,
        /// How many points.
        points: usize,
        /// The seed of the placement (the same seed gives the same points).
        seed: u64,
    },
}

/// The most points one sweep may have.
pub const MAX_POINTS: usize = 1_000_000;
/// The most points a Sobol design may have (the sequence's own limit, 2^16).
pub const MAX_SOBOL_POINTS: usize = 1 << 16;

impl Design {
    /// The points, each one value per axis in the axes' order; errors name the argument.
    pub fn points(&self, axes: &[Axis]) -> Result<Vec<Vec<f64>>, String> {
        if axes.is_empty() {
            return Err("--over: give at least one axis".into());
        }
        match *self {
            Design::Grid { default_count } => {
                let values = axes
                    .iter()
                    .map(|a| a.grid_values(default_count))
                    .collect::<Result<Vec<_>, _>>()?;
                let total = values
                    .iter()
                    .try_fold(1usize, |n, v| n.checked_mul(v.len()))
                    .filter(|n| *n <= MAX_POINTS)
                    .ok_or_else(|| format!("--over: the grid has more than {MAX_POINTS} points"))?;
                Ok((0..total)
                    .map(|mut i| {
                        values
                            .iter()
                            .map(|v| {
                                let x = v[i % v.len()];
                                i /= v.len();
                                x
                            })
                            .collect()
                    })
                    .collect())
            }
            Design::Sampled {
                sampling,
                points,
                seed,
            } => {
                let ranges = axes
                    .iter()
                    .map(Axis::range)
                    .collect::<Result<Vec<_>, _>>()?;
                let limit = match sampling {
                    Sampling::Sobol => MAX_SOBOL_POINTS,
                    _ => MAX_POINTS,
                };
                if !(1..=limit).contains(&points) {
                    return Err(format!("--sample {points}: expected 1..={limit}"));
                }
                if sampling == Sampling::Sobol && axes.len() > sobol_burley::NUM_DIMENSIONS as usize
                {
                    return Err(format!(
                        "--design sobol: at most {} axes",
                        sobol_burley::NUM_DIMENSIONS
                    ));
                }
                let unit = unit_points(sampling, points, ranges.len(), seed);
                Ok(unit
                    .into_iter()
                    .map(|u| {
                        u.iter()
                            .zip(&ranges)
                            .map(|(u, (a, b))| a + (b - a) * u)
                            .collect()
                    })
                    .collect())
            }
        }
    }
}

/// `n` points in the unit cube of `dims` dimensions.
fn unit_points(sampling: Sampling, n: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    match sampling {
        Sampling::Uniform => (0..n)
            .map(|_| (0..dims).map(|_| rng.random::<f64>()).collect())
            .collect(),
        Sampling::Lhs => {
            let strata: Vec<Vec<usize>> = (0..dims)
                .map(|_| {
                    let mut s: Vec<usize> = (0..n).collect();
                    s.shuffle(&mut rng);
                    s
                })
                .collect();
            (0..n)
                .map(|i| {
                    strata
                        .iter()
                        .map(|s| (s[i] as f64 + rng.random::<f64>()) / n as f64)
                        .collect()
                })
                .collect()
        }
        Sampling::Sobol => {
            // The scrambling seed is 32 bits: fold the 64-bit seed.
            let seed32 = (seed ^ (seed >> 32)) as u32;
            (0..n)
                .map(|i| {
                    (0..dims)
                        .map(|d| sobol_burley::sample(i as u32, d as u32, seed32) as f64)
                        .collect()
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes(specs: &[&str]) -> Vec<Axis> {
        specs.iter().map(|s| Axis::parse(s).unwrap()).collect()
    }

    #[test]
    fn a_grid_has_every_combination_with_the_first_axis_fastest() {
        let p = Design::Grid { default_count: 3 }
            .points(&axes(&["a=0..1:2", "b=[5, 6, 7]", "c=0..2"]))
            .unwrap();
        assert_eq!(p.len(), 2 * 3 * 3);
        assert_eq!(p[0], vec![0.0, 5.0, 0.0]);
        assert_eq!(p[1], vec![1.0, 5.0, 0.0]);
        assert_eq!(p[2], vec![0.0, 6.0, 0.0]);
        assert_eq!(p[17], vec![1.0, 7.0, 2.0]);
        let mut unique = p.clone();
        unique.sort_by(|x, y| x.partial_cmp(y).unwrap());
        unique.dedup();
        assert_eq!(unique.len(), p.len());
    }

    #[test]
    fn a_latin_hypercube_puts_one_point_in_every_stratum_of_every_axis() {
        let n = 256;
        let design = Design::Sampled {
            sampling: Sampling::Lhs,
            points: n,
            seed: 7,
        };
        let a = axes(&["m=0.5..1.5", "l=-1..1", "x=[1]", "k=10..20"]);
        assert!(design.points(&a).is_err(), "a list axis has no range");
        let a = axes(&["m=0.5..1.5", "l=-1..1", "k=10..20", "z=0..1"]);
        let p = design.points(&a).unwrap();
        assert_eq!(p.len(), n);
        for (d, axis) in a.iter().enumerate() {
            let (lo, hi) = axis.range().unwrap();
            let mut strata: Vec<usize> = p
                .iter()
                .map(|x| (((x[d] - lo) / (hi - lo)) * n as f64).floor() as usize)
                .collect();
            strata.sort();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "axis {}", axis.key);
        }
        // Seeded: the same seed gives the same points, another seed others.
        assert_eq!(design.points(&a).unwrap(), p);
        let other = Design::Sampled {
            sampling: Sampling::Lhs,
            points: n,
            seed: 8,
        };
        assert_ne!(other.points(&a).unwrap(), p);
    }

    #[test]
    fn every_sampled_design_pairs_its_axes_independently() {
        // A design that fills each axis's margin but ties the axes together (a Latin
        // hypercube whose strata are paired i with i on every axis: a diagonal) passes the
        // margin tests above. Independent coordinates have a pairwise correlation of mean 0
        // and standard deviation 1/√n over n points; the bound is 4/√n = 0.25 at n = 256
        // (a diagonal gives 1). Three seeds, every pair of four axes, all three samplings.
        let n = 256;
        let a = axes(&["a=0..1", "b=-1..1", "c=10..20", "d=0..1"]);
        for sampling in [Sampling::Lhs, Sampling::Sobol, Sampling::Uniform] {
            for seed in [1, 2, 3] {
                let p = Design::Sampled {
                    sampling,
                    points: n,
                    seed,
                }
                .points(&a)
                .unwrap();
                let column = |d: usize| p.iter().map(|x| x[d]).collect::<Vec<f64>>();
                for i in 0..a.len() {
                    for j in i + 1..a.len() {
                        let r = correlation(&column(i), &column(j));
                        assert!(
                            r.abs() < 4.0 / (n as f64).sqrt(),
                            "{sampling:?}, seed {seed}: axes {i} and {j} correlate, r = {r}"
                        );
                    }
                }
            }
        }
    }

    /// Pearson's correlation of two samples.
    fn correlation(x: &[f64], y: &[f64]) -> f64 {
        let n = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
        for (a, b) in x.iter().zip(y) {
            sxy += (a - mx) * (b - my);
            sxx += (a - mx) * (a - mx);
            syy += (b - my) * (b - my);
        }
        sxy / (sxx * syy).sqrt()
    }

    #[test]
    fn sobol_and_uniform_points_fill_the_ranges_evenly() {
        // Mean of each coordinate over n points of the unit square: 1/2 within the
        // design's error — ~1/√(12 n) = 0.009 for uniform at n = 1024 (bound 4σ), far less
        // for Sobol (bound 1e-3; a power-of-two prefix is exactly stratified).
        let a = axes(&["u=0..1", "v=0..1"]);
        for (sampling, bound) in [(Sampling::Uniform, 0.036), (Sampling::Sobol, 1e-3)] {
            let p = Design::Sampled {
                sampling,
                points: 1024,
                seed: 1,
            }
            .points(&a)
            .unwrap();
            for d in 0..2 {
                let mean = p.iter().map(|x| x[d]).sum::<f64>() / p.len() as f64;
                assert!((mean - 0.5).abs() < bound, "{sampling:?} axis {d}: {mean}");
                assert!(p.iter().all(|x| (0.0..1.0).contains(&x[d])));
            }
        }
        let too_many = Design::Sampled {
            sampling: Sampling::Sobol,
            points: MAX_SOBOL_POINTS + 1,
            seed: 1,
        };
        assert!(too_many.points(&a).unwrap_err().contains("--sample"));
    }
}
