//! A linear model `ẋ = A (x − x0) + B (u − u0)`, the linearisation of a nonlinear one.

use crate::dynamics::Dynamics;
use crate::dynamics::Scalar;
use nalgebra::{DMatrix, DVector};

/// The linearisation of a model around an operating point, usable as a model itself.
#[derive(Clone, Debug)]
pub struct LinearModel {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Operating-point state.
    pub x0: DVector<f64>,
    /// Operating-point input.
    pub u0: DVector<f64>,
    /// `f(x0, u0)`, zero at an equilibrium.
    pub f0: DVector<f64>,
}

impl Dynamics for LinearModel {
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    fn input_dim(&self) -> usize {
        self.b.ncols()
    }
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        for (i, dxi) in dx.iter_mut().enumerate() {
            let mut acc = T::from(self.f0[i]);
            for (j, xj) in x.iter().enumerate() {
                acc += (*xj - T::from(self.x0[j])) * self.a[(i, j)];
            }
            for (j, uj) in u.iter().enumerate() {
                acc += (*uj - T::from(self.u0[j])) * self.b[(i, j)];
            }
            *dxi = acc;
        }
    }
}
