//! The interface every analytic model implements.
use num_dual::DualNum;

use nalgebra::DVector;

/// Errors raised by the analytic models.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    /// A state or input vector has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Dimension {
        /// Which vector (state, input, …).
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length the model needs.
        expected: usize,
    },
    /// A physical parameter is out of its valid range.
    #[error("parameter `{name}` = {value} is invalid: {expected}")]
    Parameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        expected: &'static str,
    },
}

/// A continuous-time model `ẋ = f(x, u)`.
///
/// `eval` is generic over the scalar so that dual numbers flow through it: one
/// implementation gives values and exact derivatives.
///
/// ```
/// use nalgebra::DVector;
/// use twinlab_models::{linearize::jacobians, Dynamics, Scalar};
///
/// /// A torque-driven pendulum, angle from hanging down: θ̈ = −(g/l) sin θ + u/(m l²).
/// struct Pendulum { g: f64, l: f64, m: f64 }
///
/// impl Dynamics for Pendulum {
///     fn state_dim(&self) -> usize { 2 }
///     fn input_dim(&self) -> usize { 1 }
///     fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
///         dx[0] = x[1];
///         dx[1] = x[0].sin() * (-self.g / self.l) + u[0] / (self.m * self.l * self.l);
///     }
/// }
///
/// let p = Pendulum { g: 9.81, l: 0.5, m: 2.0 };
/// // Upright (θ = π): the exact Jacobian has ∂θ̈/∂θ = +g/l, the unstable equilibrium.
/// let lin = jacobians::<_, 3>(&p, &DVector::from_vec(vec![std::f64::consts::PI, 0.0]), &DVector::zeros(1)).unwrap();
/// assert!((lin.a[(1, 0)] - 9.81 / 0.5).abs() < 1e-12);
/// assert!((lin.b[(1, 0)] - 1.0 / (2.0 * 0.25)).abs() < 1e-12);
/// ```
pub trait Dynamics {
    /// Number of states.
    fn state_dim(&self) -> usize;
    /// Number of inputs.
    fn input_dim(&self) -> usize;
    /// Writes `f(x, u)` into `dx`. The slices have the lengths given by
    /// [`Dynamics::state_dim`] and [`Dynamics::input_dim`].
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]);

    /// `f(x, u)` as a vector, with the dimensions checked.
    fn derivative(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>, ModelError> {
        check_dims(self, x.len(), u.len())?;
        let mut dx = DVector::zeros(self.state_dim());
        self.eval(x.as_slice(), u.as_slice(), dx.as_mut_slice());
        Ok(dx)
    }
}

/// Checks that a state of length `nx` and an input of length `nu` fit `model`.
pub fn check_dims<M: Dynamics + ?Sized>(model: &M, nx: usize, nu: usize) -> Result<(), ModelError> {
    if nx != model.state_dim() {
        return Err(ModelError::Dimension {
            what: "state",
            got: nx,
            expected: model.state_dim(),
        });
    }
    if nu != model.input_dim() {
        return Err(ModelError::Dimension {
            what: "input",
            got: nu,
            expected: model.input_dim(),
        });
    }
    Ok(())
}

/// The scalar a model is written in: `f64`, or a dual number over `f64` for derivatives.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Checks that every named parameter is finite and positive; the error names the first
/// that is not.
pub fn check_positive(parameters: &[(&'static str, f64)]) -> Result<(), ModelError> {
    match parameters
        .iter()
        .find(|(_, v)| !(v.is_finite() && *v > 0.0))
    {
        Some((name, value)) => Err(ModelError::Parameter {
            name,
            value: *value,
            expected: "a finite number > 0",
        }),
        None => Ok(()),
    }
}
