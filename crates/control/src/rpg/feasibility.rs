//! Trajectory feasibility (the RPG document §5.1, eqs. 66–84): from a desired state — velocity,
//! acceleration and jerk — the speed (67), the mass-normalised collective thrust
//! `c = ‖a − g‖` (68) and the roll/pitch rate norm the jerk demands (84), checked against
//! the vehicle's limits.

use nalgebra::Vector3;
use serde::Serialize;

/// What a desired state asks of the vehicle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Demand {
    /// Speed `‖v‖` (m/s), eq. 67.
    pub speed: f64,
    /// Mass-normalised collective thrust `c = ‖a − g‖` (m/s²), eq. 68.
    pub thrust: f64,
    /// Roll/pitch rate norm `‖ω_xy‖ = √(‖j/c‖² − (e_zᵀ j/c)²)` (rad/s), eq. 84.
    pub roll_pitch_rate: f64,
}

/// The demand of `(v, a, j)` under gravity `g` (m/s², pointing down: `g = [0, 0, −9.81]`).
/// At zero thrust the rate is unbounded and reported as infinity.
pub fn demand(v: &Vector3<f64>, a: &Vector3<f64>, j: &Vector3<f64>, g: &Vector3<f64>) -> Demand {
    let f = a - g;
    let c = f.norm();
    let roll_pitch_rate = if c > 1e-9 {
        let jc = j / c;
        let ez = f / c;
        (jc.norm_squared() - ez.dot(&jc).powi(2)).max(0.0).sqrt()
    } else {
        f64::INFINITY
    };
    Demand {
        speed: v.norm(),
        thrust: c,
        roll_pitch_rate,
    }
}

/// The vehicle's limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Limits {
    /// Largest allowed speed (m/s).
    pub max_speed: f64,
    /// Smallest and largest mass-normalised collective thrust (m/s²): `4 f_min / m`,
    /// `4 f_max / m` for four rotors.
    pub thrust: [f64; 2],
    /// Largest roll/pitch rate norm (rad/s).
    pub max_roll_pitch_rate: f64,
}

/// The worst demand along a trajectory and whether it stays within the limits.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Largest speed (m/s).
    pub max_speed: f64,
    /// Smallest and largest collective thrust (m/s²).
    pub thrust_range: [f64; 2],
    /// Largest roll/pitch rate norm (rad/s).
    pub max_roll_pitch_rate: f64,
    /// The first sample time at which a limit is broken, and which one.
    pub first_violation: Option<(f64, &'static str)>,
}

impl Report {
    /// Whether every sample is within the limits.
    pub fn feasible(&self) -> bool {
        self.first_violation.is_none()
    }
}

/// Checks samples `(t, demand)` against `limits`.
pub fn check(samples: impl IntoIterator<Item = (f64, Demand)>, limits: &Limits) -> Report {
    let mut r = Report {
        max_speed: 0.0,
        thrust_range: [f64::INFINITY, 0.0],
        max_roll_pitch_rate: 0.0,
        first_violation: None,
    };
    for (t, d) in samples {
        r.max_speed = r.max_speed.max(d.speed);
        r.thrust_range = [
            r.thrust_range[0].min(d.thrust),
            r.thrust_range[1].max(d.thrust),
        ];
        r.max_roll_pitch_rate = r.max_roll_pitch_rate.max(d.roll_pitch_rate);
        let broken = if d.speed > limits.max_speed {
            Some("speed")
        } else if d.thrust < limits.thrust[0] {
            Some("collective thrust below the minimum")
        } else if d.thrust > limits.thrust[1] {
            Some("collective thrust above the maximum")
        } else if d.roll_pitch_rate > limits.max_roll_pitch_rate {
            Some("roll/pitch rate")
        } else {
            None
        };
        if r.first_violation.is_none() {
            r.first_violation = broken.map(|b| (t, b));
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth 3D path with non-trivial jerk: p(t) = [2 sin t, sin 2t, 0.5 cos 3t].
    fn path(t: f64) -> [Vector3<f64>; 4] {
        [
            Vector3::new(2.0 * t.sin(), (2.0 * t).sin(), 0.5 * (3.0 * t).cos()),
            Vector3::new(2.0 * t.cos(), 2.0 * (2.0 * t).cos(), -1.5 * (3.0 * t).sin()),
            Vector3::new(
                -2.0 * t.sin(),
                -4.0 * (2.0 * t).sin(),
                -4.5 * (3.0 * t).cos(),
            ),
            Vector3::new(
                -2.0 * t.cos(),
                -8.0 * (2.0 * t).cos(),
                13.5 * (3.0 * t).sin(),
            ),
        ]
    }

    #[test]
    fn roll_pitch_rate_matches_the_differentiated_thrust_direction() {
        // Independent computation: the thrust direction f̄ = (a − g)/‖a − g‖ turns at the
        // roll/pitch rate (eqs. 70–73: ‖Rᵀ ḟ̄‖ = ‖ḟ̄‖); differentiate f̄ numerically.
        let g = Vector3::new(0.0, 0.0, -9.81);
        let dir = |t: f64| {
            let f = path(t)[2] - g;
            f / f.norm()
        };
        let h = 1e-5;
        for k in 0..200 {
            let t = k as f64 * 0.05;
            let [_, v, a, j] = path(t);
            let d = demand(&v, &a, &j, &g);
            let fd = ((dir(t + h) - dir(t - h)) / (2.0 * h)).norm();
            // Central difference error ~h²·|f̄'''| ≈ 1e-10·O(10); rounding ~1e-16/h ≈ 1e-11.
            assert!(
                (d.roll_pitch_rate - fd).abs() < 1e-7 * (1.0 + fd),
                "t {t}: eq. 84 {} vs numerical {}",
                d.roll_pitch_rate,
                fd
            );
            assert!((d.speed - v.norm()).abs() < 1e-15);
            assert!((d.thrust - (a - g).norm()).abs() < 1e-15);
        }
    }

    #[test]
    fn hover_demands_nothing_but_gravity_and_violations_are_named() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let z = Vector3::zeros();
        let d = demand(&z, &z, &z, &g);
        assert_eq!((d.speed, d.thrust, d.roll_pitch_rate), (0.0, 9.81, 0.0));
        let limits = Limits {
            max_speed: 1.0,
            thrust: [1.0, 30.0],
            max_roll_pitch_rate: 5.0,
        };
        let fast = Demand { speed: 2.0, ..d };
        let r = check([(0.0, d), (0.5, fast)], &limits);
        assert_eq!(r.first_violation, Some((0.5, "speed")));
        assert!(!r.feasible());
        assert!(check([(0.0, d)], &limits).feasible());
        // Free fall: no thrust, so no attitude change is possible.
        let free = demand(&z, &g, &Vector3::x(), &g);
        assert!(free.roll_pitch_rate.is_infinite());
    }
}
