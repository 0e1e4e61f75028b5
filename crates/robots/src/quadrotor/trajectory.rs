//! Reference trajectories with derivatives up to snap, for the flatness feed-forward:
//! hover, minimum-jerk point-to-point moves (a step), minimum-snap polynomials through
//! waypoints, and time-warped closed paths (circle, figure-eight) that start and end at rest.

use super::min_snap::MinimumSnap;
use nalgebra::Vector3;
use std::sync::Arc;
use twinlab_control::rpg::flatness::FlatState;

/// A reference point: position and the flat state (velocity … snap, heading).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatPoint {
    /// Position (m).
    pub p: Vector3<f64>,
    /// Derivatives and heading.
    pub flat: FlatState,
}

fn point(p: Vector3<f64>, d: [Vector3<f64>; 4], heading: f64) -> FlatPoint {
    FlatPoint {
        p,
        flat: FlatState {
            v: d[0],
            a: d[1],
            j: d[2],
            s: d[3],
            heading: [heading, 0.0, 0.0],
        },
    }
}

/// The minimum-jerk rest-to-rest profile `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` and its derivatives
/// with respect to τ, for τ ∈ [0, 1].
fn min_jerk(tau: f64) -> [f64; 5] {
    let t = tau.clamp(0.0, 1.0);
    if tau <= 0.0 || tau >= 1.0 {
        return [t, 0.0, 0.0, 0.0, 0.0];
    }
    [
        10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5),
        30.0 * t * t - 60.0 * t.powi(3) + 30.0 * t.powi(4),
        60.0 * t - 180.0 * t * t + 120.0 * t.powi(3),
        60.0 - 360.0 * t + 360.0 * t * t,
        -360.0 + 720.0 * t,
    ]
}

/// Cruise time of a loop so that the whole phase, ramps included (each ramp covers ω·ramp/2),
/// is `laps` full turns: the loop ends where it started, at rest.
fn loop_cruise(rate: f64, laps: f64, ramp: f64) -> f64 {
    ((laps * std::f64::consts::TAU - rate * ramp) / rate).max(0.0)
}

/// One piece of a mission.
#[derive(Clone, Debug)]
pub enum Segment {
    /// Hold a position.
    Hover {
        /// Position (m).
        at: Vector3<f64>,
        /// Duration (s).
        duration: f64,
    },
    /// Minimum-jerk move from rest to rest.
    Move {
        /// Start (m).
        from: Vector3<f64>,
        /// End (m).
        to: Vector3<f64>,
        /// Duration (s).
        duration: f64,
    },
    /// A figure-eight `c + [A sin φ, B sin 2φ, 0]` (a circle when `circle`): `laps` full
    /// turns of the phase, the phase rate ramped up and down by minimum-jerk profiles.
    Loop {
        /// Centre, where the loop starts and ends (m).
        center: Vector3<f64>,
        /// Half-width A (m) (the radius for a circle).
        a: f64,
        /// Half-height B (m).
        b: f64,
        /// Full phase rate ω (rad/s).
        rate: f64,
        /// Laps at full rate.
        laps: f64,
        /// Ramp time at each end (s).
        ramp: f64,
        /// Circle instead of figure-eight.
        circle: bool,
    },
    /// A minimum-snap polynomial through waypoints, at rest at both ends.
    Polynomial(Arc<MinimumSnap>),
}

impl Segment {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        match self {
            Segment::Hover { duration, .. } | Segment::Move { duration, .. } => *duration,
            Segment::Loop {
                rate, laps, ramp, ..
            } => 2.0 * ramp + loop_cruise(*rate, *laps, *ramp),
            Segment::Polynomial(m) => m.duration(),
        }
    }

    /// Reference at local time `t`.
    pub fn sample(&self, t: f64) -> FlatPoint {
        let z = Vector3::zeros();
        match self {
            Segment::Hover { at, .. } => point(*at, [z; 4], 0.0),
            Segment::Polynomial(m) => {
                let [p, v, a, j, s] = m.sample(t);
                point(p, [v, a, j, s], 0.0)
            }
            Segment::Move { from, to, duration } => {
                let s = min_jerk(t / duration);
                let d = to - from;
                let k = |i: usize| d * s[i] / duration.powi(i as i32);
                point(from + d * s[0], [k(1), k(2), k(3), k(4)], 0.0)
            }
            Segment::Loop {
                center,
                a,
                b,
                rate,
                laps,
                ramp,
                circle,
            } => {
                // Phase rate profile φ̇ = ω σ(t): σ rises 0 → 1 over the first ramp (minimum
                // jerk), stays 1, falls 1 → 0 over the last ramp. φ and its derivatives
                // follow in closed form (the ramp's integral is a polynomial).
                let total = self.duration();
                let cruise = loop_cruise(*rate, *laps, *ramp);
                let w = *rate;
                let ramp_phase = |u: f64| {
                    // ∫₀^u σ for the rising ramp, with σ(τ) the min-jerk profile of τ = u/ramp.
                    let tau = (u / ramp).clamp(0.0, 1.0);
                    ramp * (2.5 * tau.powi(4) - 3.0 * tau.powi(5) + tau.powi(6))
                };
                let (phi, d) = if t < *ramp {
                    let s = min_jerk(t / ramp);
                    (
                        w * ramp_phase(t),
                        [
                            w * s[0],
                            w * s[1] / ramp,
                            w * s[2] / ramp.powi(2),
                            w * s[3] / ramp.powi(3),
                        ],
                    )
                } else if t < ramp + cruise {
                    (w * (ramp_phase(*ramp) + (t - ramp)), [w, 0.0, 0.0, 0.0])
                } else {
                    let u = (total - t).max(0.0);
                    let s = min_jerk(u / ramp);
                    let full = w * (2.0 * ramp_phase(*ramp) + cruise);
                    (
                        full - w * ramp_phase(u),
                        [
                            w * s[0],
                            -w * s[1] / ramp,
                            w * s[2] / ramp.powi(2),
                            -w * s[3] / ramp.powi(3),
                        ],
                    )
                };
                // f(φ) and its derivatives with respect to φ.
                let (s1, c1) = phi.sin_cos();
                let (s2, c2) = (2.0 * phi).sin_cos();
                let f: [Vector3<f64>; 5] = if *circle {
                    [
                        Vector3::new(a * s1, a * (1.0 - c1), 0.0),
                        Vector3::new(a * c1, a * s1, 0.0),
                        Vector3::new(-a * s1, a * c1, 0.0),
                        Vector3::new(-a * c1, -a * s1, 0.0),
                        Vector3::new(a * s1, -a * c1, 0.0),
                    ]
                } else {
                    [
                        Vector3::new(a * s1, b * s2, 0.0),
                        Vector3::new(a * c1, 2.0 * b * c2, 0.0),
                        Vector3::new(-a * s1, -4.0 * b * s2, 0.0),
                        Vector3::new(-a * c1, -8.0 * b * c2, 0.0),
                        Vector3::new(a * s1, 16.0 * b * s2, 0.0),
                    ]
                };
                let [p1, p2, p3, p4] = d;
                // Faà di Bruno up to the fourth derivative.
                let v = f[1] * p1;
                let acc = f[2] * p1 * p1 + f[1] * p2;
                let jerk = f[3] * p1.powi(3) + f[2] * (3.0 * p1 * p2) + f[1] * p3;
                let snap = f[4] * p1.powi(4)
                    + f[3] * (6.0 * p1 * p1 * p2)
                    + f[2] * (3.0 * p2 * p2 + 4.0 * p1 * p3)
                    + f[1] * p4;
                point(center + f[0], [v, acc, jerk, snap], 0.0)
            }
        }
    }
}

/// A sequence of segments.
#[derive(Clone, Debug)]
pub struct Mission(pub Vec<Segment>);

impl Mission {
    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.0.iter().map(|s| s.duration()).sum()
    }

    /// Reference at time `t` (held at the last point after the end).
    pub fn sample(&self, t: f64) -> FlatPoint {
        let mut start = 0.0;
        for s in &self.0 {
            let d = s.duration();
            if t < start + d {
                return s.sample(t - start);
            }
            start += d;
        }
        self.0
            .last()
            .map(|s| s.sample(s.duration()))
            .unwrap_or_else(|| point(Vector3::zeros(), [Vector3::zeros(); 4], 0.0))
    }

    /// Take off from `ground` to `height`, hover, fly a figure-eight at `rate`, come back,
    /// land: the example's mission.
    pub fn figure_eight_demo(
        ground: Vector3<f64>,
        height: f64,
        a: f64,
        b: f64,
        rate: f64,
        laps: f64,
    ) -> Self {
        let top = ground + Vector3::new(0.0, 0.0, height);
        let eight = Segment::Loop {
            center: top,
            a,
            b,
            rate,
            laps,
            ramp: 2.5,
            circle: false,
        };
        Self::take_off_fly_land(ground, top, 1.5, eight)
    }

    /// Take off from `ground` to `top` in 3 s, hover for `settle` s, fly `flight`, hover
    /// 1.5 s, land in 3 s and stay 1 s on the ground.
    fn take_off_fly_land(
        ground: Vector3<f64>,
        top: Vector3<f64>,
        settle: f64,
        flight: Segment,
    ) -> Self {
        Mission(vec![
            Segment::Move {
                from: ground,
                to: top,
                duration: 3.0,
            },
            Segment::Hover {
                at: top,
                duration: settle,
            },
            flight,
            Segment::Hover {
                at: top,
                duration: 1.5,
            },
            Segment::Move {
                from: top,
                to: ground,
                duration: 3.0,
            },
            Segment::Hover {
                at: ground,
                duration: 1.0,
            },
        ])
    }

    /// Take off from `ground` to `height`, hover, fly a minimum-snap path through
    /// `waypoints` (relative to the hover point, returning to it) at a mean `speed`, land.
    pub fn waypoints_demo(
        ground: Vector3<f64>,
        height: f64,
        waypoints: &[[f64; 3]],
        speed: f64,
    ) -> Result<Self, String> {
        let top = ground + Vector3::new(0.0, 0.0, height);
        let mut points = vec![top];
        points.extend(waypoints.iter().map(|w| top + Vector3::from(*w)));
        points.push(top);
        let path = MinimumSnap::with_mean_speed(&points, speed, 0.5)?;
        let flight = Segment::Polynomial(Arc::new(path));
        Ok(Self::take_off_fly_land(ground, top, 1.0, flight))
    }

    /// What the mission asks of the vehicle (the RPG document eqs. 67–84), sampled every 10 ms.
    pub fn feasibility(
        &self,
        gravity: f64,
        limits: &twinlab_control::rpg::feasibility::Limits,
    ) -> twinlab_control::rpg::feasibility::Report {
        use twinlab_control::rpg::feasibility::{check, demand};
        let g = Vector3::new(0.0, 0.0, -gravity);
        let n = (self.duration() / 0.01) as usize;
        check(
            (0..=n).map(|k| {
                let t = k as f64 * 0.01;
                let f = self.sample(t).flat;
                (t, demand(&f.v, &f.a, &f.j, &g))
            }),
            limits,
        )
    }

    /// Largest reference speed over the mission, sampled every 10 ms.
    pub fn max_speed(&self) -> f64 {
        let n = (self.duration() / 0.01) as usize;
        (0..=n)
            .map(|k| self.sample(k as f64 * 0.01).flat.v.norm())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(m: &Mission) {
        let h = 1e-4;
        let n = (m.duration() / 0.037) as usize;
        for k in 1..n {
            let t = k as f64 * 0.037;
            let (a, b, c) = (m.sample(t - h), m.sample(t), m.sample(t + h));
            let fd = |x: Vector3<f64>, y: Vector3<f64>| (y - x) / (2.0 * h);
            // Central differences: O(h²·|next derivative|) ≈ 1e-8·|snap'|; 1e-4 relative bound.
            let close =
                |x: Vector3<f64>, y: Vector3<f64>| (x - y).norm() <= 1e-4 * (1.0 + y.norm());
            assert!(close(fd(a.p, c.p), b.flat.v), "t {t}: v");
            assert!(close(fd(a.flat.v, c.flat.v), b.flat.a), "t {t}: a");
            assert!(close(fd(a.flat.a, c.flat.a), b.flat.j), "t {t}: j");
            assert!(
                close(fd(a.flat.j, c.flat.j), b.flat.s),
                "t {t}: s {} vs {}",
                fd(a.flat.j, c.flat.j),
                b.flat.s
            );
        }
    }

    #[test]
    fn every_derivative_matches_finite_differences() {
        check_derivatives(&Mission::figure_eight_demo(
            Vector3::new(0.0, 0.0, 0.2),
            2.0,
            5.0,
            2.5,
            1.0,
            1.0,
        ));
        check_derivatives(&Mission(vec![Segment::Loop {
            center: Vector3::zeros(),
            a: 3.0,
            b: 0.0,
            rate: 1.5,
            laps: 1.0,
            ramp: 2.0,
            circle: true,
        }]));
    }

    #[test]
    fn the_waypoint_mission_is_smooth_and_returns() {
        let m = Mission::waypoints_demo(
            Vector3::new(0.0, 0.0, 0.2),
            2.0,
            &[[3.0, 0.0, 0.0], [3.0, 3.0, 1.0], [0.0, 3.0, 0.0]],
            2.0,
        )
        .unwrap();
        check_derivatives(&m);
        assert!(m.sample(m.duration()).flat.v.norm() < 1e-9);
    }

    #[test]
    fn the_demo_is_fast_and_starts_and_ends_at_rest() {
        let m = Mission::figure_eight_demo(Vector3::new(0.0, 0.0, 0.2), 2.0, 5.0, 2.5, 1.0, 1.0);
        assert!(m.max_speed() >= 5.0, "max speed {}", m.max_speed());
        assert!(
            m.sample(0.0).flat.v.norm() < 1e-12 && m.sample(m.duration()).flat.v.norm() < 1e-12
        );
        // The loop returns to its centre.
        let top = Vector3::new(0.0, 0.0, 2.2);
        let end_of_loop = 3.0 + 1.5 + m.0[2].duration() - 1e-9;
        let end = m.sample(end_of_loop);
        assert!(
            (end.p - top).norm() < 1e-6 && end.flat.v.norm() < 1e-6,
            "{} {}",
            end.p,
            end.flat.v
        );
    }
}
