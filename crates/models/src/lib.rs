//! Analytic models of the twinlab robots.
//!
//! Every model implements [`Dynamics`]: `ẋ = f(x, u)` written once, generically over the
//! scalar type, so that the same code gives the numerical right-hand side, the exact
//! Jacobians by forward-mode automatic differentiation ([`linearize`]) and the fixed-step
//! RK4 integration ([`integrate`]).

#![warn(missing_docs)]

pub mod ballbot;
pub mod cartpole;
pub mod drone2d;
pub mod dynamics;
pub mod integrate;
pub mod linear;
pub mod linearize;
pub mod particle;
pub mod quadrotor;
pub mod vehicle;

pub use dynamics::{Dynamics, ModelError, Scalar};
pub use linear::LinearModel;
pub use linearize::Linearization;
