//! The quadrotor's 12-state hover linearisation, three ways, in the same coordinates:
//! state `[p, v, roll, pitch, yaw, ω]` (world position and velocity of the centre of mass,
//! ZYX Euler angles, body rates), input the four rotor thrusts `f1…f4` (N).
//!
//! - [`closed_form`]: the textbook small-angle model at hover (the course notes §5.4's 3D drone
//!   with the rotor drag of the RPG document eqs. 8, 10): `v̇x = g θ − dx vx`, `v̇y = −g φ − dy vy`,
//!   `v̇z = Σδf/m − dz vz`, angle rates = ω, `ω̇ = J⁻¹ (η − A v − B ω)` with `η` the rotor
//!   moments and the slope of the drag torque κ(f)·f;
//! - [`analytic`]: exact Jacobians (automatic differentiation) of the quaternion model
//!   (188–194) composed with the allocation (1–2, κ(f)), reduced to Euler angles;
//! - [`physics`]: central finite differences of the Rapier plant over one step.

use super::experiment::QuadrotorExperiment;
use super::params::{composite_body, QuadrotorConfig};
use super::plants::{PhysicsQuadrotor, BASE};
use super::state::quat;
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use twinlab_control::rpg::mixer::MixerConfig;
use twinlab_control::rpg::rotor::RotorModel;
use twinlab_lab::twin::Plant;
use twinlab_lab::RobotError;
use twinlab_models::linearize::jacobians;
use twinlab_models::quadrotor::QuadrotorBody;
use twinlab_models::Linearization;

/// Names of the 12 hover states.
pub const HOVER_STATES: [&str; 12] = [
    "px", "py", "pz", "vx", "vy", "vz", "roll", "pitch", "yaw", "wx", "wy", "wz",
];
/// Names of the inputs.
pub const ROTOR_INPUTS: [&str; 4] = ["f1", "f2", "f3", "f4"];

/// The 12-state vector of a plant state `[p, v, q, ω, …]`.
pub fn hover_state(x: &DVector<f64>) -> DVector<f64> {
    let (roll, pitch, yaw) = quat(x, 6).euler_angles();
    DVector::from_vec(vec![
        x[0], x[1], x[2], x[3], x[4], x[5], roll, pitch, yaw, x[10], x[11], x[12],
    ])
}

/// Slope `d(κ(f) f)/df` of one rotor's drag torque at thrust `f`: `τ'(u) / f'(u)` at the
/// command `u(f)` (eqs. 3–5).
pub fn drag_torque_slope(rotor: &RotorModel, f: f64) -> f64 {
    let u = rotor.command_for(f);
    let [t2, t1, _] = rotor.torque;
    let [f2, f1, _] = rotor.thrust;
    (2.0 * t2 * u + t1) / (2.0 * f2 * u + f1)
}

/// The hover thrust of one rotor (N).
pub fn hover_thrust(body: &QuadrotorBody) -> f64 {
    body.mass * body.gravity / 4.0
}

/// The linearised allocation at hover: `[c, ηx, ηy, ηz] = M δf` (c mass-normalised).
fn allocation_at_hover(body: &QuadrotorBody, mixer: &MixerConfig) -> DMatrix<f64> {
    let slope = drag_torque_slope(&mixer.rotor, hover_thrust(body));
    // Rows of eqs. 1–2 (the mixer's allocation with κ replaced by the torque slope).
    let m = mixer.allocation(&[slope; 4]);
    let mut out = DMatrix::zeros(4, 4);
    for j in 0..4 {
        out[(0, j)] = m[(3, j)] / body.mass;
        for i in 0..3 {
            out[(1 + i, j)] = m[(i, j)];
        }
    }
    out
}

/// The textbook hover linearisation, entry by entry.
pub fn closed_form(body: &QuadrotorBody, mixer: &MixerConfig) -> Linearization {
    let g = body.gravity;
    let mut a = DMatrix::zeros(12, 12);
    let [jx, jy, jz] = body.inertia;
    let j = [jx, jy, jz];
    for i in 0..3 {
        a[(i, 3 + i)] = 1.0;
        a[(3 + i, 3 + i)] = -body.drag[i];
        a[(6 + i, 9 + i)] = 1.0;
        // −B ω (eq. 10).
        a[(9 + i, 9 + i)] = -body.rate_damping[i] / j[i];
    }
    a[(3, 7)] = g;
    a[(4, 6)] = -g;
    // −A Rᵀ v (eqs. 10, 12) at R = I; k_h v_h² is second order and drops out.
    a[(9, 4)] = -body.drag_torque[0] / jx;
    a[(10, 3)] = -body.drag_torque[1] / jy;
    let s = std::f64::consts::FRAC_1_SQRT_2 * mixer.arm;
    let k = drag_torque_slope(&mixer.rotor, hover_thrust(body));
    // Rotor i at (±s, ±s): η = Σ r_i × f_i e_z + spin_i (κf)' f_i e_z.
    let xs = [s, s, -s, -s];
    let ys = [s, -s, -s, s];
    let spin = super::plants::SPIN;
    let mut b = DMatrix::zeros(12, 4);
    for i in 0..4 {
        b[(5, i)] = 1.0 / body.mass;
        b[(9, i)] = ys[i] / jx;
        b[(10, i)] = -xs[i] / jy;
        b[(11, i)] = spin[i] * k / jz;
    }
    Linearization { a, b }
}

/// Exact Jacobians of the quaternion model (188–194) at hover, reduced to 12 states
/// (`δq_vec = δθ/2` in, angles `2 q_vec` out) and composed with the allocation.
pub fn analytic(
    body: &QuadrotorBody,
    mixer: &MixerConfig,
) -> Result<Linearization, twinlab_models::ModelError> {
    let mut x0 = DVector::zeros(13);
    x0[6] = 1.0;
    let u0 = DVector::from_vec(vec![body.gravity, 0.0, 0.0, 0.0]);
    let lin = jacobians::<_, 17>(body, &x0, &u0)?;
    // x13 = S x12 and x12 = T x13 at hover.
    let mut s = DMatrix::zeros(13, 12);
    let mut t = DMatrix::zeros(12, 13);
    for i in 0..6 {
        s[(i, i)] = 1.0;
        t[(i, i)] = 1.0;
    }
    for i in 0..3 {
        s[(7 + i, 6 + i)] = 0.5;
        t[(6 + i, 7 + i)] = 2.0;
        s[(10 + i, 9 + i)] = 1.0;
        t[(9 + i, 10 + i)] = 1.0;
    }
    Ok(Linearization {
        a: &t * lin.a * &s,
        b: &t * lin.b * allocation_at_hover(body, mixer),
    })
}

/// A physics plant at a 12-state `x` with the rotors producing `thrusts` (no lag), the
/// battery off (the linearisation is at full charge).
pub fn physics_at(
    exp: &QuadrotorExperiment,
    x: &DVector<f64>,
    thrusts: [f64; 4],
    dt: f64,
    config: &QuadrotorConfig,
) -> Result<PhysicsQuadrotor, RobotError> {
    let (_, com, _) = composite_body(&exp.physics_urdf, BASE)?;
    let q = UnitQuaternion::from_euler_angles(x[6], x[7], x[8]);
    let origin = Vector3::new(x[0], x[1], x[2]) - q * com;
    let pose = Isometry3::from_parts(Translation3::from(origin), q);
    let mut cfg = config.clone();
    cfg.battery.enabled = false;
    let mut p = PhysicsQuadrotor::new(
        exp.physics_urdf.clone(),
        &cfg,
        dt,
        exp.scenario.gravity,
        pose,
        [x[3], x[4], x[5]], // Rapier's linear velocity is the body's COM velocity.
        [x[9], x[10], x[11]],
    )?;
    p.set_motor_thrusts(thrusts);
    Ok(p)
}

/// One-step derivative of the physics at `(x, f)` and the state it actually started from.
fn physics_derivative(
    exp: &QuadrotorExperiment,
    x: &DVector<f64>,
    f: [f64; 4],
    dt: f64,
) -> Result<(DVector<f64>, DVector<f64>), RobotError> {
    let mut p = physics_at(exp, x, f, dt, &exp.config)?;
    let start = hover_state(&p.state());
    p.step();
    Ok(((hover_state(&p.state()) - &start) / dt, start))
}

/// `A`, `B` of the Rapier quadrotor at hover at the origin (where f32 positions are
/// finest; nothing collides) by central differences over one
/// physics step of `dt`, perturbing states by `eps_x` and thrusts by `eps_u` (N). Each
/// state column divides by the perturbation the engine actually stored (f32).
pub fn physics(
    exp: &QuadrotorExperiment,
    dt: f64,
    eps_x: f64,
    eps_u: f64,
) -> Result<Linearization, RobotError> {
    let x0 = DVector::zeros(12);
    let f0 = [hover_thrust(&exp.body); 4];
    let mut a = DMatrix::zeros(12, 12);
    for j in 0..12 {
        let mut e = DVector::zeros(12);
        e[j] = eps_x;
        let (fp, sp) = physics_derivative(exp, &(&x0 + &e), f0, dt)?;
        let (fm, sm) = physics_derivative(exp, &(&x0 - &e), f0, dt)?;
        a.set_column(j, &((fp - fm) / (sp[j] - sm[j])));
    }
    let mut b = DMatrix::zeros(12, 4);
    for j in 0..4 {
        let (mut up, mut down) = (f0, f0);
        up[j] += eps_u;
        down[j] -= eps_u;
        let (fp, _) = physics_derivative(exp, &x0, up, dt)?;
        let (fm, _) = physics_derivative(exp, &x0, down, dt)?;
        b.set_column(j, &((fp - fm) / (2.0 * eps_u)));
    }
    Ok(Linearization { a, b })
}
