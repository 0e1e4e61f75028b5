//! Jacobians of a [`Dynamics`] model: exact by forward-mode automatic differentiation
//! (`num-dual`), and by central finite differences as an independent check.

use crate::dynamics::{check_dims, Dynamics, ModelError};
use crate::linear::LinearModel;
use nalgebra::{DMatrix, DVector, SVector};
use num_dual::{jacobian, DualSVec64};

/// `A = ∂f/∂x` and `B = ∂f/∂u` at an operating point.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
}

impl Linearization {
    /// The linear model around `(x0, u0)` of the nonlinear `model`.
    pub fn into_model<M: Dynamics + ?Sized>(
        self,
        model: &M,
        x0: &DVector<f64>,
        u0: &DVector<f64>,
    ) -> Result<LinearModel, ModelError> {
        let f0 = model.derivative(x0, u0)?;
        Ok(LinearModel {
            a: self.a,
            b: self.b,
            x0: x0.clone(),
            u0: u0.clone(),
            f0,
        })
    }
}

/// Exact Jacobians by automatic differentiation. `NZ` must equal
/// `state_dim + input_dim` (the number of independent variables differentiated).
pub fn jacobians<M: Dynamics + ?Sized, const NZ: usize>(
    model: &M,
    x: &DVector<f64>,
    u: &DVector<f64>,
) -> Result<Linearization, ModelError> {
    check_dims(model, x.len(), u.len())?;
    let (nx, nu) = (model.state_dim(), model.input_dim());
    if nx + nu != NZ {
        return Err(ModelError::Dimension {
            what: "differentiation variables (state + input)",
            got: NZ,
            expected: nx + nu,
        });
    }
    let z0 = SVector::<f64, NZ>::from_iterator(x.iter().chain(u.iter()).copied());
    let (_, jac) = jacobian(
        |z: SVector<DualSVec64<NZ>, NZ>| {
            let mut dx = vec![DualSVec64::<NZ>::from_re(0.0); nx];
            model.eval(&z.as_slice()[..nx], &z.as_slice()[nx..], &mut dx);
            DVector::from_vec(dx)
        },
        &z0,
    );
    Ok(Linearization {
        a: DMatrix::from_fn(nx, nx, |i, j| jac[(i, j)]),
        b: DMatrix::from_fn(nx, nu, |i, j| jac[(i, nx + j)]),
    })
}

/// Jacobians by central differences with step `h` (truncation error O(h²)).
pub fn finite_difference_jacobians<M: Dynamics + ?Sized>(
    model: &M,
    x: &DVector<f64>,
    u: &DVector<f64>,
    h: f64,
) -> Result<Linearization, ModelError> {
    check_dims(model, x.len(), u.len())?;
    let (nx, nu) = (model.state_dim(), model.input_dim());
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, nu);
    for j in 0..nx {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[j] += h;
        xm[j] -= h;
        let col = (model.derivative(&xp, u)? - model.derivative(&xm, u)?) / (2.0 * h);
        a.set_column(j, &col);
    }
    for j in 0..nu {
        let (mut up, mut um) = (u.clone(), u.clone());
        up[j] += h;
        um[j] -= h;
        let col = (model.derivative(x, &up)? - model.derivative(x, &um)?) / (2.0 * h);
        b.set_column(j, &col);
    }
    Ok(Linearization { a, b })
}
