//! An episode's rules: what a random reset draws, the reward, when the task has failed.

/// A scenario key that a seeded random reset draws uniformly from `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ResetRange {
    /// The dotted scenario key (`initial.theta`).
    pub key: &'static str,
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
    /// Its unit.
    pub unit: &'static str,
}

impl ResetRange {
    /// A range.
    pub const fn new(key: &'static str, low: f64, high: f64, unit: &'static str) -> Self {
        Self {
            key,
            low,
            high,
            unit,
        }
    }
}

/// A bound on one state component: beyond it the task has failed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Bound {
    /// Index into the state vector.
    pub state: usize,
    /// `|x[state] − x_ref[state]| > limit` ends the episode.
    pub limit: f64,
    /// The reason given (`tipped over`, `left the rail`).
    pub reason: &'static str,
}

/// The reward and the termination of an episode.
///
/// The reward of a step is minus the LQR stage cost,
/// `−[(x − x_ref)ᵀ diag(q) (x − x_ref) + (u − u_ref)ᵀ diag(r) (u − u_ref)]`, of the state
/// reached and the action
/// held; the episode is terminated when a [`Bound`] is crossed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EpisodeRules {
    /// State weights (the diagonal of Q).
    pub q: Vec<f64>,
    /// Input weights (the diagonal of R).
    pub r: Vec<f64>,
    /// The state the task holds.
    pub x_ref: Vec<f64>,
    /// The input that holds it (a hover's thrust; zero for most robots).
    pub u_ref: Vec<f64>,
    /// Bounds whose crossing ends the episode.
    pub bounds: Vec<Bound>,
}

/// `Σ wᵢ (vᵢ − refᵢ)²` over the shortest of the three slices.
fn weighted_square(v: &[f64], reference: &[f64], weights: &[f64]) -> f64 {
    v.iter()
        .zip(reference)
        .zip(weights)
        .map(|((v, r), w)| w * (v - r) * (v - r))
        .sum()
}

impl EpisodeRules {
    /// The reward of reaching `x` with input `u` held.
    pub fn reward(&self, x: &[f64], u: &[f64]) -> f64 {
        -(weighted_square(x, &self.x_ref, &self.q) + weighted_square(u, &self.u_ref, &self.r))
    }

    /// The first bound `x` crosses, as a reason naming the state and its value.
    pub fn violated(&self, x: &[f64], names: &[&str]) -> Option<String> {
        self.bounds.iter().find_map(|b| {
            let off = x.get(b.state)? - self.x_ref.get(b.state).copied().unwrap_or(0.0);
            (off.abs() > b.limit).then(|| {
                let name = names.get(b.state).copied().unwrap_or("state");
                format!(
                    "{}: {name} is {off:.4} from its reference (limit {:.4})",
                    b.reason, b.limit
                )
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_is_minus_the_weighted_squares() {
        let rules = EpisodeRules {
            q: vec![2.0, 0.5],
            r: vec![0.1],
            x_ref: vec![1.0, 0.0],
            u_ref: vec![1.0],
            bounds: vec![Bound {
                state: 1,
                limit: 0.5,
                reason: "tipped over",
            }],
        };
        // 2·(3−1)² + 0.5·0.2² + 0.1·(4−1)² = 8 + 0.02 + 0.9
        assert!((rules.reward(&[3.0, 0.2], &[4.0]) + 8.92).abs() < 1e-12);
        assert_eq!(rules.violated(&[3.0, 0.2], &["x", "theta"]), None);
        assert_eq!(
            rules.violated(&[0.0, -0.6], &["x", "theta"]).as_deref(),
            Some("tipped over: theta is -0.6000 from its reference (limit 0.5000)")
        );
    }
}
