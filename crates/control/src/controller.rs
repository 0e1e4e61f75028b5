//! The controller interface shared by every plant, and linear state feedback.

use nalgebra::{DMatrix, DVector};

/// A discrete-time controller: called once per control period with the measured state.
///
/// ```
/// use nalgebra::DVector;
/// use twinlab_control::Controller;
///
/// /// Bang-bang on the first state component.
/// struct BangBang(f64);
///
/// impl Controller for BangBang {
///     fn control(&mut self, _t: f64, x: &DVector<f64>) -> DVector<f64> {
///         DVector::from_element(1, -self.0 * x[0].signum())
///     }
///     fn name(&self) -> &str { "bang-bang" }
/// }
///
/// let mut c = BangBang(2.0);
/// assert_eq!(c.control(0.0, &DVector::from_vec(vec![0.3, 0.0]))[0], -2.0);
/// ```
pub trait Controller: Send {
    /// The input to apply from time `t` until the next call (before saturation).
    fn control(&mut self, t: f64, x: &DVector<f64>) -> DVector<f64>;
    /// Called with the input actually applied after saturation (for anti-windup).
    fn applied(&mut self, _u: &DVector<f64>) {}
    /// A short name for reports.
    fn name(&self) -> &str;
    /// Internal signals worth plotting (references, saturation flags), name and value.
    fn telemetry(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
}

/// `u = u_ref − K (x − x_ref)`, e.g. an LQR gain.
#[derive(Clone, Debug)]
pub struct StateFeedback {
    /// The gain (inputs × states).
    pub k: DMatrix<f64>,
    /// State set-point.
    pub x_ref: DVector<f64>,
    /// Feed-forward input at the set-point.
    pub u_ref: DVector<f64>,
    /// Name shown in reports.
    pub label: String,
}

impl StateFeedback {
    /// Regulation to the origin with gain `k`.
    pub fn regulator(k: DMatrix<f64>, label: impl Into<String>) -> Self {
        let (m, n) = k.shape();
        Self {
            k,
            x_ref: DVector::zeros(n),
            u_ref: DVector::zeros(m),
            label: label.into(),
        }
    }
}

impl Controller for StateFeedback {
    fn control(&mut self, _t: f64, x: &DVector<f64>) -> DVector<f64> {
        &self.u_ref - &self.k * (x - &self.x_ref)
    }
    fn name(&self) -> &str {
        &self.label
    }
}

/// A constant input, e.g. the constant force of the course notes eq. 5.3.
#[derive(Clone, Debug)]
pub struct ConstantInput(pub DVector<f64>);

impl Controller for ConstantInput {
    fn control(&mut self, _t: f64, _x: &DVector<f64>) -> DVector<f64> {
        self.0.clone()
    }
    fn name(&self) -> &str {
        "constant input"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_feedback_is_the_feed_forward_minus_the_gain_times_the_error() {
        // u = u_ref − K (x − x_ref), written out: K = [[2, −1]], x − x_ref = (0.5, −1.5),
        // K (x − x_ref) = 1 + 1.5 = 2.5, u = 0.3 − 2.5.
        let mut c = StateFeedback {
            k: DMatrix::from_row_slice(1, 2, &[2.0, -1.0]),
            x_ref: DVector::from_row_slice(&[1.0, 0.5]),
            u_ref: DVector::from_row_slice(&[0.3]),
            label: "test gain".into(),
        };
        let u = c.control(0.0, &DVector::from_row_slice(&[1.5, -1.0]));
        assert!((u[0] - (0.3 - 2.5)).abs() < 1e-15, "{u}");
        assert_eq!(c.name(), "test gain");
        assert!(
            c.telemetry().is_empty(),
            "no telemetry unless a controller adds some"
        );
    }

    #[test]
    fn a_regulator_drives_to_the_origin_with_zero_feed_forward() {
        let mut c =
            StateFeedback::regulator(DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]), "R");
        let u = c.control(0.0, &DVector::from_row_slice(&[1.0, -1.0]));
        assert_eq!(u, DVector::from_row_slice(&[1.0, 1.0]));
        let mut k = ConstantInput(DVector::from_row_slice(&[0.7]));
        assert_eq!(k.control(3.0, &DVector::zeros(2))[0], 0.7);
        assert_eq!(k.name(), "constant input");
    }
}
