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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Scalar;

    /// A driven pendulum, `θ̈ = −(g/l) sin θ + u cos θ`, with its Jacobians written by hand.
    struct Pendulum;

    const G_OVER_L: f64 = 9.81 / 0.7;

    impl Dynamics for Pendulum {
        fn state_dim(&self) -> usize {
            2
        }
        fn input_dim(&self) -> usize {
            1
        }
        fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
            dx[0] = x[1];
            dx[1] = x[0].sin() * (-G_OVER_L) + u[0] * x[0].cos();
        }
    }

    fn operating_point() -> (DVector<f64>, DVector<f64>) {
        (
            DVector::from_row_slice(&[0.3, 0.2]),
            DVector::from_row_slice(&[0.5]),
        )
    }

    #[test]
    fn automatic_differentiation_gives_the_hand_derived_jacobians() {
        let (x, u) = operating_point();
        let lin = jacobians::<_, 3>(&Pendulum, &x, &u).unwrap();
        let (s, c) = x[0].sin_cos();
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -G_OVER_L * c - u[0] * s, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, c]);
        assert!((&lin.a - a).amax() < 1e-14, "{}", lin.a);
        assert!((&lin.b - b).amax() < 1e-14, "{}", lin.b);
        // Central differences agree to their O(h²) truncation (h = 1e-5: ~1e-10).
        let fd = finite_difference_jacobians(&Pendulum, &x, &u, 1e-5).unwrap();
        assert!((&fd.a - &lin.a).amax() < 1e-8 && (&fd.b - &lin.b).amax() < 1e-8);
    }

    #[test]
    fn a_wrong_count_of_differentiation_variables_is_refused() {
        let (x, u) = operating_point();
        assert!(matches!(
            jacobians::<_, 2>(&Pendulum, &x, &u),
            Err(ModelError::Dimension {
                got: 2,
                expected: 3,
                ..
            })
        ));
    }

    #[test]
    fn the_linear_model_is_the_first_order_expansion_about_its_operating_point() {
        let (x0, u0) = operating_point();
        let model = jacobians::<_, 3>(&Pendulum, &x0, &u0)
            .unwrap()
            .into_model(&Pendulum, &x0, &u0)
            .unwrap();
        assert_eq!((model.state_dim(), model.input_dim()), (2, 1));
        // f(x0, u0) + A (x − x0) + B (u − u0), written out.
        let (x, u) = (
            DVector::from_row_slice(&[0.35, -0.1]),
            DVector::from_row_slice(&[0.8]),
        );
        let f0 = Pendulum.derivative(&x0, &u0).unwrap();
        let expected = &f0 + &model.a * (&x - &x0) + &model.b * (&u - &u0);
        let got = model.derivative(&x, &u).unwrap();
        assert!((got - &expected).amax() < 1e-14, "{expected}");
        // At the operating point it is the nonlinear model's derivative.
        assert!((model.derivative(&x0, &u0).unwrap() - f0).amax() < 1e-15);
    }

    #[test]
    fn a_linear_model_with_two_inputs_uses_both() {
        let model = LinearModel {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -0.5]),
            b: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 3.0]),
            x0: DVector::zeros(2),
            u0: DVector::from_row_slice(&[0.1, -0.2]),
            f0: DVector::zeros(2),
        };
        assert_eq!((model.state_dim(), model.input_dim()), (2, 2));
        let dx = model
            .derivative(
                &DVector::from_row_slice(&[1.0, 2.0]),
                &DVector::from_row_slice(&[0.6, 0.3]),
            )
            .unwrap();
        // [2 + 1·0.5, −2 − 1 + 3·0.5]
        assert!((dx - DVector::from_row_slice(&[2.5, -1.5])).amax() < 1e-15);
    }
}
