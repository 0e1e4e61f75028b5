//! A minimum-snap trajectory through waypoints: one 7th-degree polynomial per axis and
//! segment, starting and ending at rest, minimising `Σ ∫ ‖p⁽⁴⁾‖² dt` for fixed segment
//! durations.
//!
//! The optimum is found from its optimality conditions rather than as a quadratic
//! programme: the Euler–Lagrange equation of the snap cost is `p⁽⁸⁾ = 0` (so each piece is
//! a 7th-degree polynomial), and at a waypoint whose derivatives are free the natural
//! conditions make derivatives 1 to 6 continuous. With the positions at both ends of each
//! piece and rest (velocity, acceleration, jerk zero) at the two ends, that is exactly
//! `8 N` linear equations for the `8 N` coefficients of each axis. The tests solve the
//! quadratic programme itself (KKT system) and find the same polynomial.

use nalgebra::{DMatrix, DVector, Vector3};

/// Coefficients per piece: `[axis][k]` of `c_k τᵏ`, local time τ from the piece's start.
type Piece = [[f64; 8]; 3];

/// A minimum-snap trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct MinimumSnap {
    durations: Vec<f64>,
    pieces: Vec<Piece>,
}

/// `dᵈ/dτᵈ τᵏ` at τ: `k!/(k−d)! τ^(k−d)` (0 for d > k).
pub(crate) fn monomial_derivative(k: usize, d: usize, tau: f64) -> f64 {
    if d > k {
        return 0.0;
    }
    let falling: f64 = ((k - d + 1)..=k).map(|i| i as f64).product();
    falling * tau.powi((k - d) as i32)
}

impl MinimumSnap {
    /// The minimum-snap path through `waypoints` (at least two), `durations[i]` seconds from
    /// waypoint `i` to `i + 1`.
    pub fn new(waypoints: &[Vector3<f64>], durations: &[f64]) -> Result<Self, String> {
        let n = durations.len();
        if waypoints.len() < 2 || waypoints.len() != n + 1 {
            return Err(format!(
                "minimum snap: {} waypoints need {} durations, got {}",
                waypoints.len(),
                waypoints.len().saturating_sub(1),
                n
            ));
        }
        if let Some((i, d)) = durations
            .iter()
            .enumerate()
            .find(|(_, d)| !(d.is_finite() && **d > 0.0))
        {
            return Err(format!(
                "minimum snap: duration {i} = {d}: expected a positive number of seconds"
            ));
        }
        if let Some(i) = waypoints
            .iter()
            .position(|w| !w.iter().all(|c| c.is_finite()))
        {
            return Err(format!("minimum snap: waypoint {i} is not finite"));
        }
        let mut a = DMatrix::zeros(8 * n, 8 * n);
        let mut row = 0;
        let put = |a: &mut DMatrix<f64>, piece: usize, d: usize, tau: f64, sign: f64, r| {
            for k in 0..8 {
                a[(r, 8 * piece + k)] += sign * monomial_derivative(k, d, tau);
            }
        };
        // Rest at the start: p, v, a, j of piece 0 at τ = 0.
        for d in 0..4 {
            put(&mut a, 0, d, 0.0, 1.0, row);
            row += 1;
        }
        let mut rhs_rows = vec![(0usize, 0usize)];
        for (i, &t) in durations.iter().enumerate() {
            // Position at the end of piece i.
            put(&mut a, i, 0, t, 1.0, row);
            rhs_rows.push((row, i + 1));
            row += 1;
            if i + 1 < n {
                // Position at the start of piece i + 1.
                put(&mut a, i + 1, 0, 0.0, 1.0, row);
                rhs_rows.push((row, i + 1));
                row += 1;
                // Derivatives 1 … 6 continuous.
                for d in 1..7 {
                    put(&mut a, i, d, t, 1.0, row);
                    put(&mut a, i + 1, d, 0.0, -1.0, row);
                    row += 1;
                }
            }
        }
        // Rest at the end: v, a, j of the last piece.
        for d in 1..4 {
            put(&mut a, n - 1, d, durations[n - 1], 1.0, row);
            row += 1;
        }
        debug_assert_eq!(row, 8 * n);
        let lu = a.lu();
        let mut pieces = vec![[[0.0; 8]; 3]; n];
        for axis in 0..3 {
            let mut b = DVector::zeros(8 * n);
            for &(r, w) in &rhs_rows {
                b[r] = waypoints[w][axis];
            }
            let c = lu.solve(&b).ok_or_else(|| {
                "minimum snap: singular system (durations too uneven?)".to_string()
            })?;
            for (i, piece) in pieces.iter_mut().enumerate() {
                for k in 0..8 {
                    piece[axis][k] = c[8 * i + k];
                }
            }
        }
        Ok(Self {
            durations: durations.to_vec(),
            pieces,
        })
    }

    /// Durations proportional to the distances at a mean `speed` (m/s), each at least
    /// `min_duration` (s).
    pub fn with_mean_speed(
        waypoints: &[Vector3<f64>],
        speed: f64,
        min_duration: f64,
    ) -> Result<Self, String> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(format!(
                "minimum snap: speed = {speed}: expected a positive number of m/s"
            ));
        }
        let durations: Vec<f64> = waypoints
            .windows(2)
            .map(|w| ((w[1] - w[0]).norm() / speed).max(min_duration))
            .collect();
        Self::new(waypoints, &durations)
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.durations.iter().sum()
    }

    /// Segment durations (s).
    pub fn durations(&self) -> &[f64] {
        &self.durations
    }

    /// The coefficients `[axis][k]` of piece `i`.
    pub fn piece(&self, i: usize) -> &[[f64; 8]; 3] {
        &self.pieces[i]
    }

    /// Position and derivatives 1 … 4 at time `t` (clamped to the trajectory).
    pub fn sample(&self, t: f64) -> [Vector3<f64>; 5] {
        let mut start = 0.0;
        let last = self.durations.len() - 1;
        for (i, d) in self.durations.iter().enumerate() {
            if t < start + d || i == last {
                let tau = (t - start).clamp(0.0, *d);
                let piece = &self.pieces[i];
                return std::array::from_fn(|order| {
                    Vector3::from_fn(|axis, _| {
                        (0..8)
                            .map(|k| piece[axis][k] * monomial_derivative(k, order, tau))
                            .sum()
                    })
                });
            }
            start += d;
        }
        unreachable!("a trajectory has at least one piece")
    }

    /// The snap cost `Σ ∫ ‖p⁽⁴⁾‖² dt`, in closed form.
    pub fn snap_cost(&self) -> f64 {
        self.pieces
            .iter()
            .zip(&self.durations)
            .map(|(piece, t)| {
                let h = snap_hessian(*t);
                (0..3)
                    .map(|axis| {
                        let c = DVector::from_column_slice(&piece[axis]);
                        (c.transpose() * &h * &c)[0]
                    })
                    .sum::<f64>()
            })
            .sum()
    }
}

/// `H` with `cᵀ H c = ∫₀ᵀ (p⁽⁴⁾)² dτ` for `p = Σ c_k τᵏ`, k < 8.
pub(crate) fn snap_hessian(t: f64) -> DMatrix<f64> {
    DMatrix::from_fn(8, 8, |k, l| {
        if k < 4 || l < 4 {
            return 0.0;
        }
        let fk = monomial_derivative(k, 4, 1.0);
        let fl = monomial_derivative(l, 4, 1.0);
        let e = (k + l - 7) as i32;
        fk * fl * t.powi(e) / e as f64
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn waypoints() -> (Vec<Vector3<f64>>, Vec<f64>) {
        (
            vec![
                Vector3::new(0.0, 0.0, 1.0),
                Vector3::new(2.0, 1.0, 1.5),
                Vector3::new(3.0, -1.0, 2.0),
                Vector3::new(0.5, -2.0, 1.0),
                Vector3::new(0.0, 0.0, 1.0),
            ],
            vec![2.0, 1.5, 2.5, 2.0],
        )
    }

    /// The quadratic programme itself: minimise Σ cᵀHc subject to the waypoints, rest at
    /// both ends and continuity of velocity, acceleration and jerk only (the least a finite
    /// snap needs), solved through its KKT system — independent of the optimality
    /// conditions `MinimumSnap` solves.
    fn kkt_solution(w: &[Vector3<f64>], t: &[f64], axis: usize) -> DVector<f64> {
        let n = t.len();
        let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
        let row = |piece: usize, d: usize, tau: f64, sign: f64| {
            (0..8)
                .map(|k| (8 * piece + k, sign * monomial_derivative(k, d, tau)))
                .collect::<Vec<_>>()
        };
        for d in 0..4 {
            rows.push((row(0, d, 0.0, 1.0), if d == 0 { w[0][axis] } else { 0.0 }));
        }
        for d in 1..4 {
            rows.push((row(n - 1, d, t[n - 1], 1.0), 0.0));
        }
        for i in 0..n {
            if i > 0 {
                rows.push((row(i, 0, 0.0, 1.0), w[i][axis]));
            }
            rows.push((row(i, 0, t[i], 1.0), w[i + 1][axis]));
            if i + 1 < n {
                for d in 1..4 {
                    let mut r = row(i, d, t[i], 1.0);
                    r.extend(row(i + 1, d, 0.0, -1.0));
                    rows.push((r, 0.0));
                }
            }
        }
        let (nv, nc) = (8 * n, rows.len());
        let mut kkt = DMatrix::zeros(nv + nc, nv + nc);
        let mut rhs = DVector::zeros(nv + nc);
        for (i, ti) in t.iter().enumerate() {
            let h = snap_hessian(*ti);
            kkt.view_mut((8 * i, 8 * i), (8, 8)).copy_from(&(h * 2.0));
        }
        for (r, (entries, b)) in rows.iter().enumerate() {
            for &(c, v) in entries {
                kkt[(nv + r, c)] += v;
                kkt[(c, nv + r)] += v;
            }
            rhs[nv + r] = *b;
        }
        let x = kkt.lu().solve(&rhs).expect("KKT system solvable");
        x.rows(0, nv).into_owned()
    }

    #[test]
    fn optimality_conditions_give_the_quadratic_programmes_optimum() {
        let (w, t) = waypoints();
        let ms = MinimumSnap::new(&w, &t).unwrap();
        for axis in 0..3 {
            let qp = kkt_solution(&w, &t, axis);
            for i in 0..t.len() {
                for k in 0..8 {
                    let (a, b) = (ms.piece(i)[axis][k], qp[8 * i + k]);
                    // Two LU solves of systems with condition ~1e8 (τ⁷ up to 2.5⁷ ≈ 600
                    // beside ones): agreement to 1e-7 relative is what double precision gives.
                    assert!(
                        (a - b).abs() <= 1e-7 * (1.0 + b.abs()),
                        "axis {axis} piece {i} c{k}: {a} vs {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn passes_the_waypoints_at_rest_ends_and_is_smooth() {
        let (w, t) = waypoints();
        let ms = MinimumSnap::new(&w, &t).unwrap();
        let mut at = 0.0;
        for (i, wi) in w.iter().enumerate() {
            assert!((ms.sample(at)[0] - wi).norm() < 1e-9, "waypoint {i}");
            at += t.get(i).copied().unwrap_or(0.0);
        }
        for d in 1..4 {
            assert!(ms.sample(0.0)[d].norm() < 1e-9);
            assert!(ms.sample(ms.duration())[d].norm() < 1e-9);
        }
        // Continuity of snap across every interior waypoint (derivatives up to 6 are).
        let mut knot = 0.0;
        for ti in &t[..t.len() - 1] {
            knot += ti;
            let (l, r) = (ms.sample(knot - 1e-9), ms.sample(knot + 1e-9));
            for d in 0..5 {
                assert!((l[d] - r[d]).norm() < 1e-5 * (1.0 + r[d].norm()), "d{d}");
            }
        }
        // Derivatives against central differences of the level below.
        let h = 1e-5;
        for k in 1..90 {
            let tt = k as f64 * 0.0891;
            let (a, b, c) = (ms.sample(tt - h), ms.sample(tt), ms.sample(tt + h));
            for d in 1..5 {
                let fd = (c[d - 1] - a[d - 1]) / (2.0 * h);
                assert!(
                    (fd - b[d]).norm() < 1e-5 * (1.0 + b[d].norm()),
                    "t {tt} d{d}"
                );
            }
        }
    }

    #[test]
    fn one_piece_is_the_closed_form_rest_to_rest_profile() {
        // Rest to rest over T: p = p0 + Δ (35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷), τ = t/T.
        let (p0, p1, t) = (
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(-1.0, 0.5, 4.0),
            3.0,
        );
        let ms = MinimumSnap::new(&[p0, p1], &[t]).unwrap();
        for k in 0..=30 {
            let s = k as f64 / 30.0;
            let shape = 35.0 * s.powi(4) - 84.0 * s.powi(5) + 70.0 * s.powi(6) - 20.0 * s.powi(7);
            let closed = p0 + (p1 - p0) * shape;
            assert!((ms.sample(s * t)[0] - closed).norm() < 1e-10, "τ {s}");
        }
    }

    #[test]
    fn cost_scales_with_time_and_beats_stopping_at_every_waypoint() {
        let (w, t) = waypoints();
        let ms = MinimumSnap::new(&w, &t).unwrap();
        let best = ms.snap_cost();
        // Halving all durations multiplies the snap cost by 2⁷ for fixed waypoints.
        let half: Vec<f64> = t.iter().map(|d| d / 2.0).collect();
        let fast = MinimumSnap::new(&w, &half).unwrap();
        assert!((fast.snap_cost() / best - 128.0).abs() < 1e-6 * 128.0);
        // Another feasible trajectory: rest at every waypoint (one closed-form piece each).
        let stop_and_go: f64 = w
            .windows(2)
            .zip(&t)
            .map(|(p, d)| MinimumSnap::new(p, &[*d]).unwrap().snap_cost())
            .sum();
        assert!(best < stop_and_go, "{best} vs {stop_and_go}");
    }

    #[test]
    fn bad_input_is_named() {
        let w = [Vector3::zeros(), Vector3::x()];
        assert!(MinimumSnap::new(&w, &[])
            .unwrap_err()
            .contains("2 waypoints need 1"));
        assert!(MinimumSnap::new(&w, &[-1.0])
            .unwrap_err()
            .contains("duration 0 = -1"));
        assert!(MinimumSnap::with_mean_speed(&w, 0.0, 1.0)
            .unwrap_err()
            .contains("speed = 0"));
    }
}
