//! Linearisation of the physics plant itself, by central finite differences on copies of
//! the Rapier world: the engine's own `A`, `B`, to set beside the analytic models'.

use crate::joint_plant::JointSpacePlant;
use crate::twin::Plant;
use nalgebra::{DMatrix, DVector};
use twinlab_models::Linearization;

/// State derivative of the plant at `x` under `u`, measured over one physics step of a
/// copy: `(x(dt) − x(0)) / dt`, with `x(0)` read back as the engine stores it (f32).
fn measured_derivative(
    base: &JointSpacePlant,
    x: &DVector<f64>,
    u: &DVector<f64>,
) -> (DVector<f64>, DVector<f64>) {
    let mut p = base.duplicate();
    p.set_state(x);
    let start = p.state();
    p.set_input(u);
    p.step();
    let dt = p.world.options().dt;
    ((p.state() - &start) / dt, start)
}

/// `A`, `B` of the physics plant at `(x0, u0)` by central differences with steps `eps_x`
/// (every state component) and `eps_u` (every input). Each column divides by the
/// perturbation the engine actually stored, so f32 rounding of the set state does not
/// bias it; the one-step derivative makes the result first order in `dt`.
pub fn physics_jacobians(
    base: &JointSpacePlant,
    x0: &DVector<f64>,
    u0: &DVector<f64>,
    eps_x: f64,
    eps_u: f64,
) -> Linearization {
    let (nx, nu) = (x0.len(), u0.len());
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, nu);
    for j in 0..nx {
        let mut e = DVector::zeros(nx);
        e[j] = eps_x;
        let (fp, sp) = measured_derivative(base, &(x0 + &e), u0);
        let (fm, sm) = measured_derivative(base, &(x0 - &e), u0);
        let h = sp[j] - sm[j];
        a.set_column(j, &((fp - fm) / h));
    }
    for j in 0..nu {
        let mut e = DVector::zeros(nu);
        e[j] = eps_u;
        let (fp, _) = measured_derivative(base, x0, &(u0 + &e));
        let (fm, _) = measured_derivative(base, x0, &(u0 - &e));
        b.set_column(j, &((fp - fm) / (2.0 * eps_u)));
    }
    Linearization { a, b }
}
