//! An identification experiment's excitation: a pseudo-random binary force added to the
//! controller's, so that a closed-loop log keeps the plant moving.

use super::scenario::Excitation;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use twinlab_control::Controller;

/// `inner`'s input plus ±`amplitude`, the sign drawn from the seed every `hold` seconds.
pub struct Excited {
    inner: Box<dyn Controller>,
    amplitude: f64,
    hold: f64,
    rng: rand_chacha::ChaCha8Rng,
    drawn: Option<u64>,
    sign: f64,
}

impl Excited {
    /// `inner` under `excitation`.
    pub fn new(inner: Box<dyn Controller>, excitation: &Excitation) -> Self {
        Self {
            inner,
            amplitude: excitation.amplitude,
            hold: excitation.hold,
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(excitation.seed),
            drawn: None,
            sign: 1.0,
        }
    }
}

impl Controller for Excited {
    fn control(&mut self, t: f64, x: &DVector<f64>) -> DVector<f64> {
        // The hold interval of t (a tick at k·hold belongs to interval k).
        let k = (t / self.hold + 1e-9).floor().max(0.0) as u64;
        while self.drawn.is_none_or(|d| d < k) {
            self.sign = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
            self.drawn = Some(self.drawn.map_or(0, |d| d + 1));
        }
        self.inner
            .control(t, x)
            .add_scalar(self.amplitude * self.sign)
    }
    fn applied(&mut self, u: &DVector<f64>) {
        self.inner.applied(u);
    }
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        let mut t = self.inner.telemetry();
        t.push(("excitation", self.amplitude * self.sign));
        t
    }
}
