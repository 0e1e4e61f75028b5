//! Fixed-step integration of a [`Dynamics`] model.

use crate::dynamics::{check_dims, Dynamics, ModelError};
use nalgebra::DVector;

/// One classical fourth-order Runge–Kutta step of length `dt` with the input held
/// constant over the step (zero-order hold, as a digital controller applies it).
pub fn rk4_step<M: Dynamics + ?Sized>(
    model: &M,
    x: &DVector<f64>,
    u: &DVector<f64>,
    dt: f64,
) -> Result<DVector<f64>, ModelError> {
    check_dims(model, x.len(), u.len())?;
    let f = |x: &DVector<f64>| {
        let mut dx = DVector::zeros(x.len());
        model.eval(x.as_slice(), u.as_slice(), dx.as_mut_slice());
        dx
    };
    let k1 = f(x);
    let k2 = f(&(x + &k1 * (0.5 * dt)));
    let k3 = f(&(x + &k2 * (0.5 * dt)));
    let k4 = f(&(x + &k3 * dt));
    Ok(x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0))
}

/// Integrates `model` from `x0` over `steps` RK4 steps of `dt` with a constant input,
/// returning every state including the first.
pub fn rk4_trajectory<M: Dynamics + ?Sized>(
    model: &M,
    x0: &DVector<f64>,
    u: &DVector<f64>,
    dt: f64,
    steps: usize,
) -> Result<Vec<DVector<f64>>, ModelError> {
    let mut out = Vec::with_capacity(steps + 1);
    out.push(x0.clone());
    let mut x = x0.clone();
    for _ in 0..steps {
        x = rk4_step(model, &x, u, dt)?;
        out.push(x.clone());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Scalar;

    /// ẋ = λ x has the closed form x(t) = e^{λt} x0.
    struct Exponential(f64);
    impl Dynamics for Exponential {
        fn state_dim(&self) -> usize {
            1
        }
        fn input_dim(&self) -> usize {
            0
        }
        fn eval<T: Scalar>(&self, x: &[T], _u: &[T], dx: &mut [T]) {
            dx[0] = x[0] * self.0;
        }
    }

    #[test]
    fn rk4_is_fourth_order_on_the_exponential() {
        let m = Exponential(-1.3);
        let x0 = DVector::from_vec(vec![1.0]);
        let u = DVector::zeros(0);
        let err = |n: usize| {
            let traj = rk4_trajectory(&m, &x0, &u, 1.0 / n as f64, n).unwrap();
            (traj[n][0] - (-1.3f64).exp()).abs()
        };
        // Halving the step divides the error by 2^4 = 16 for a fourth-order method;
        // allow 14..18 for the higher-order terms at these step sizes.
        let ratio = err(20) / err(40);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn wrong_dimensions_are_reported() {
        let m = Exponential(1.0);
        let e = rk4_step(&m, &DVector::zeros(2), &DVector::zeros(0), 0.1).unwrap_err();
        assert_eq!(
            e,
            ModelError::Dimension {
                what: "state",
                got: 2,
                expected: 1
            }
        );
    }
}
