//! The ball's commanded path: holds, minimum-jerk moves and a circle whose phase follows a
//! minimum-jerk profile (so position, velocity and acceleration are continuous), with the
//! heading to hold.

use serde::{Deserialize, Serialize};

/// A reference point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// Ball position (m).
    pub position: [f64; 2],
    /// Ball velocity (m/s).
    pub velocity: [f64; 2],
    /// Ball acceleration (m/s²).
    pub acceleration: [f64; 2],
    /// Heading to hold (rad).
    pub heading: f64,
}

/// One piece of a path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSegment {
    /// Stay where the previous piece ended.
    Hold {
        /// Duration (s).
        duration: f64,
    },
    /// Move by `by` (m) from rest to rest.
    Move {
        /// Displacement (m).
        by: [f64; 2],
        /// Duration (s).
        duration: f64,
    },
    /// A full circle of `radius` starting and ending where it is, its centre `radius` to
    /// the left of the start (+y).
    Circle {
        /// Radius (m).
        radius: f64,
        /// Duration (s).
        duration: f64,
    },
}

impl PathSegment {
    fn duration(&self) -> f64 {
        match self {
            Self::Hold { duration }
            | Self::Move { duration, .. }
            | Self::Circle { duration, .. } => *duration,
        }
    }
}

/// The minimum-jerk profile `s(τ)`, `ds/dτ`, `d²s/dτ²` for τ ∈ [0, 1].
fn min_jerk(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    (
        10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5),
        30.0 * t * t - 60.0 * t.powi(3) + 30.0 * t.powi(4),
        60.0 * t - 180.0 * t * t + 120.0 * t.powi(3),
    )
}

/// A path: pieces run one after the other from the origin; the heading is held constant.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PathReference {
    /// The pieces.
    pub segments: Vec<PathSegment>,
    /// The heading (rad).
    pub heading: f64,
}

impl PathReference {
    /// Stay at the origin.
    pub fn hold() -> Self {
        Self::default()
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(PathSegment::duration).sum()
    }

    /// The reference at `t` (held at the end after the last piece).
    pub fn sample(&self, t: f64) -> PathPoint {
        let mut at = [0.0, 0.0];
        let mut start = 0.0;
        for s in &self.segments {
            let d = s.duration();
            let local = t - start;
            if local < d {
                let (p, v, a) = match s {
                    PathSegment::Hold { .. } => (at, [0.0, 0.0], [0.0, 0.0]),
                    PathSegment::Move { by, duration } => {
                        let (s, ds, dds) = min_jerk(local / duration);
                        let d2 = duration * duration;
                        (
                            [at[0] + by[0] * s, at[1] + by[1] * s],
                            [by[0] * ds / duration, by[1] * ds / duration],
                            [by[0] * dds / d2, by[1] * dds / d2],
                        )
                    }
                    PathSegment::Circle { radius, duration } => {
                        let (s, ds, dds) = min_jerk(local / duration);
                        let tau = std::f64::consts::TAU;
                        let phi = tau * s;
                        let rate = tau * ds / duration;
                        let acc = tau * dds / (duration * duration);
                        let (sn, cs) = phi.sin_cos();
                        (
                            [at[0] + radius * sn, at[1] + radius * (1.0 - cs)],
                            [radius * cs * rate, radius * sn * rate],
                            [
                                radius * (cs * acc - sn * rate * rate),
                                radius * (sn * acc + cs * rate * rate),
                            ],
                        )
                    }
                };
                return PathPoint {
                    position: p,
                    velocity: v,
                    acceleration: a,
                    heading: self.heading,
                };
            }
            if let PathSegment::Move { by, .. } = s {
                at = [at[0] + by[0], at[1] + by[1]];
            }
            start += d;
        }
        PathPoint {
            position: at,
            velocity: [0.0, 0.0],
            acceleration: [0.0, 0.0],
            heading: self.heading,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocities_are_the_derivatives_and_pieces_join() {
        let p = PathReference {
            segments: vec![
                PathSegment::Hold { duration: 1.0 },
                PathSegment::Move {
                    by: [1.0, 0.0],
                    duration: 3.0,
                },
                PathSegment::Circle {
                    radius: 0.5,
                    duration: 6.0,
                },
            ],
            heading: 0.0,
        };
        let h = 1e-6;
        for k in 1..200 {
            let t = k as f64 * 0.05;
            let (a, b, c) = (p.sample(t - h), p.sample(t), p.sample(t + h));
            for i in 0..2 {
                let fd = (c.position[i] - a.position[i]) / (2.0 * h);
                assert!((fd - b.velocity[i]).abs() < 1e-6, "t {t}");
                let fa = (c.velocity[i] - a.velocity[i]) / (2.0 * h);
                assert!((fa - b.acceleration[i]).abs() < 1e-5, "t {t}");
            }
        }
        assert_eq!(p.sample(20.0).position, [1.0, 0.0]);
        assert!((p.sample(4.0).position[0] - 1.0).abs() < 1e-12);
    }
}
