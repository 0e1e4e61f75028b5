//! The ballbot's validations (tests/ballbot.rs asserts them; `twinlab validate ballbot`
//! reports them): omniwheel kinematics against the physics, the speed loop against the
//! motor's exact response, the physics' own linearisation against the planar models, and
//! sweeps of where the decoupled planar model stops holding ([`super::sweeps`]).

use super::experiment::BallbotExperiment;
use super::generator::{WheelKind, BALL, BODY};
use super::inertia::{inertial_planars, wheel_inertia};
use super::loads::{lift_off_markdown, roller_wheel};
use super::motor::DcMotor;
use super::plants::{speed_pid, PhysicsBallbot};
use super::scenario::BallbotScenario;
use super::sweeps::{sweep_figure, sweep_markdown};
pub use super::sweeps::{tilt_sweeps, TiltCase, TiltPoint, TiltSweep};
use nalgebra::{DMatrix, DVector, Vector3};
use serde::Serialize;
use twinlab_lab::metrics::largest;
use twinlab_lab::outputs::ReportSection;
use twinlab_lab::twin::Plant;
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;
use twinlab_models::Linearization;
use twinlab_sim::rapier3d::prelude::{RigidBody, RigidBodyType};

/// One commanded ball rate and what the physics did.
#[derive(Clone, Debug, Serialize)]
pub struct KinematicsRow {
    /// Commanded ball rate relative to the body (rad/s).
    pub command: [f64; 3],
    /// Mean measured ball rate over the second half of the run (rad/s).
    pub measured: [f64; 3],
    /// Mean ball rate the measured wheel speeds give through (3.28) (rad/s).
    pub from_wheels: [f64; 3],
    /// |measured − from_wheels| / |from_wheels|: slip and geometry of the discrete rollers.
    pub kinematic_error: f64,
    /// |measured − command| / |command|: the above plus the speed loop's tracking error.
    pub tracking_error: f64,
    /// RMS over the samples of |measured − from wheels| over the mean rate: the ripple of
    /// the discrete rollers (the speed loop's own oscillation is in both and cancels).
    pub ripple: f64,
    /// The ball–roller contacts over the same half: how many touch per step, how deep
    /// (mean penetration, m), where (mean zenith angle of the contact normal, degrees;
    /// the design's is `contact_zenith_deg`) and how much they slip along the rollers'
    /// locked direction (Σ slip / Σ |roller drive speed| there, signed: < 0 the ball's
    /// surface lags the roller's).
    pub contacts: ContactStats,
}

/// What the ball–roller contacts did over a run (see [`KinematicsRow::contacts`]).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct ContactStats {
    /// Touching ball–roller contact points per step.
    pub per_step: f64,
    /// Mean penetration (m).
    pub depth: f64,
    /// Mean zenith angle of the contact normal (degrees).
    pub zenith_deg: f64,
    /// Slip along the rollers' locked direction over the drive speed there.
    pub drive_slip: f64,
}

/// Accumulates [`ContactStats`] step by step.
#[derive(Default)]
struct ContactTally {
    steps: f64,
    count: f64,
    depth: f64,
    zenith: f64,
    slip: f64,
    drive: f64,
}

impl ContactTally {
    /// Adds the ball's contacts with the rollers of this step.
    fn add(&mut self, p: &PhysicsBallbot) {
        self.steps += 1.0;
        let Some(c) = p.world.link_center_of_mass(BALL).map(Vector3::from) else {
            return;
        };
        let v = p.world.link_velocity(BALL).map(|v| v.0).unwrap_or([0.0; 3]);
        let (v, w) = (Vector3::from(v), p.ball_rate());
        let attitude = p.body_attitude();
        for s in p.world.contacts(BALL, 0.0) {
            let Some(wheel) = s.other.as_deref().and_then(roller_wheel) else {
                continue;
            };
            let axle = attitude * p.kinematics.axles[wheel];
            let locked = axle.cross(&s.normal).normalize();
            let ball_point = v + w.cross(&(s.point - c));
            let roller_point = ball_point - s.relative_velocity;
            self.count += 1.0;
            self.depth += s.depth;
            self.zenith += s.normal.z.clamp(-1.0, 1.0).acos().to_degrees();
            let drive = (roller_point - v).dot(&locked);
            self.slip += s.relative_velocity.dot(&locked) * drive.signum();
            self.drive += drive.abs();
        }
    }

    fn stats(&self) -> ContactStats {
        let n = self.count.max(1.0);
        ContactStats {
            per_step: self.count / self.steps.max(1.0),
            depth: self.depth / n,
            zenith_deg: self.zenith / n,
            drive_slip: self.slip / self.drive.max(1e-12),
        }
    }
}

/// Validation 1: with the body held upright (rotations locked; it may translate), the
/// drives command the wheel speeds (3.28) for each ball rate for `seconds`.
pub fn kinematics(
    exp: &BallbotExperiment,
    commands: &[[f64; 3]],
    seconds: f64,
) -> Result<Vec<KinematicsRow>, RobotError> {
    let mut rows = Vec::new();
    for c in commands {
        let mut p = PhysicsBallbot::new(
            exp.physics_urdf.clone(),
            exp.params.clone(),
            exp.physics_settings(),
        )?;
        body(&mut p)?.lock_rotations(true, true);
        let w = p.kinematics.wheel_speeds(&Vector3::from(*c));
        p.set_input(&DVector::from_row_slice(&w));
        let n = (seconds / exp.scenario.dt).round() as usize;
        let (mut sum, mut pred, mut mismatch) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        let mut tally = ContactTally::default();
        for k in 0..n {
            p.step();
            if k >= n / 2 {
                tally.add(&p);
                let r = p.ball_rate();
                let from = p.kinematics.ball_rate(&p.wheel_speeds());
                sum += r;
                pred += from;
                mismatch += (r - from).norm_squared();
            }
        }
        let m = (n - n / 2) as f64;
        let (measured, from_wheels) = (sum / m, pred / m);
        let cv = Vector3::from(*c);
        rows.push(KinematicsRow {
            command: *c,
            measured: measured.into(),
            from_wheels: from_wheels.into(),
            kinematic_error: (measured - from_wheels).norm() / from_wheels.norm().max(1e-9),
            tracking_error: (measured - cv).norm() / cv.norm().max(1e-9),
            ripple: (mismatch / m).sqrt() / measured.norm().max(1e-9),
            contacts: tally.stats(),
        });
    }
    Ok(rows)
}

/// Validation 4: a speed step on a free wheel (the ball moved away, the body fixed): the
/// physics' wheel speed against the same PID and motor driving the wheel's inertia,
/// integrated exactly (the motor's current in closed form per step, the wheel's speed with
/// the mean torque). The engine turns a torque on a multibody's root body into motion one
/// step late (measured: the wheel first moves at the second step), so the analytic wheel
/// gets each step's torque one step later too. Returns (time, physics, analytic).
pub fn speed_step(
    exp: &BallbotExperiment,
    step_to: f64,
    seconds: f64,
) -> Result<Vec<(f64, f64, f64)>, RobotError> {
    let mut p = PhysicsBallbot::new(
        exp.physics_urdf.clone(),
        exp.params.clone(),
        exp.physics_settings(),
    )?;
    p.world.move_links(
        |n| n == BALL,
        &nalgebra::Isometry3::translation(5.0, 0.0, 0.0),
    );
    body(&mut p)?.set_body_type(RigidBodyType::Fixed, true);
    p.set_input(&DVector::from_row_slice(&[step_to, 0.0, 0.0]));
    let dt = exp.scenario.dt;
    let inertia = wheel_inertia(&exp.params);
    let mut pid = speed_pid(&exp.params, dt);
    let mut motor = DcMotor::new(exp.params.motor.clone());
    let mut w = 0.0;
    let mut pending = 0.0;
    let mut out = Vec::new();
    let n = (seconds / dt).round() as usize;
    for k in 0..n {
        // The analytic wheel: the same discrete PID on its speed, the motor over the step,
        // its torque acting from the next step.
        let v = pid.update(step_to - w);
        motor.set_voltage(v);
        let m = motor.step(w, dt);
        w += dt * pending / inertia;
        pending = m.torque;
        p.step();
        out.push(((k + 1) as f64 * dt, p.wheel_speeds()[0], w));
    }
    Ok(out)
}

/// The physics' linearisation next to the models'.
#[derive(Clone, Debug)]
pub struct PhysicsLinearisation {
    /// Identified from the Rapier plant: state `[θ_t, θ̇_t, x, ẋ]` (thesis sign, XZ plane),
    /// input the torque τ on the ball about +y (N·m).
    pub physics: Linearization,
    /// The planar model with the ball's and body's inertia, same coordinates.
    pub inertial: Linearization,
    /// The thesis's model (URDF constants) with its force input expressed as the torque:
    /// `F = (m_p + m_c) a_ref = τ / r_b`.
    pub thesis: Linearization,
}

/// The body's rigid body in `p`'s world, to lock or fix it.
fn body(p: &mut PhysicsBallbot) -> Result<&mut RigidBody, RobotError> {
    let h = p
        .world
        .link_handle(BODY)
        .ok_or_else(|| RobotError::Config("no body link".into()))?;
    p.world
        .physics
        .bodies
        .get_mut(h)
        .ok_or_else(|| RobotError::Config("the body link has no rigid body".into()))
}

fn planar_xz(x: &DVector<f64>) -> [f64; 4] {
    [-x[0], -x[1], x[2], x[3]]
}

/// `A`, `B` of the Rapier plant at upright by finite differences from copies of one
/// settled world, the drives replaced by direct wheel torques: from rest, a tilt of ±`tilt`
/// (or a torque of ±τ on the ball) moves the state by `½ (A x₀ + B u) t²` over a short time
/// t; central differences of the ± runs give the tilt column of `A` and `B` (the growth
/// `cosh λt − 1` differs from `½ λ² t²` by `λ²t²/12` ≈ 0.7% at t = 50 ms). The columns of
/// the rates and the position are zero in every model at upright (no damping, no position
/// dependence) and the kinematic rows are identities, filled as such.
pub fn physics_linearization(
    exp: &BallbotExperiment,
    tilt: f64,
) -> Result<PhysicsLinearisation, RobotError> {
    let dt = exp.scenario.dt;
    let mut base = PhysicsBallbot::new(
        exp.physics_urdf.clone(),
        exp.params.clone(),
        exp.physics_settings(),
    )?;
    base.set_direct_torques(Some([0.0; 3]));
    // Let the contacts settle (the ball sinks into the floor's soft contact) holding the body.
    body(&mut base)?.lock_rotations(true, true);
    for _ in 0..200 {
        base.step();
    }
    body(&mut base)?.lock_rotations(false, true);
    let steps = (0.05 / dt).round() as usize;
    let t = steps as f64 * dt;
    let displacement = |lean: f64, tau: f64| -> [f64; 4] {
        let mut p = base.duplicate();
        p.tilt(-lean, 0.0, 0.0);
        let start = planar_xz(&p.state());
        let torques = p.wheel_torques_for(&Vector3::new(0.0, tau, 0.0));
        p.set_direct_torques(Some(torques));
        for _ in 0..steps {
            p.step();
        }
        let end = planar_xz(&p.state());
        std::array::from_fn(|i| end[i] - start[i])
    };
    let (up, down) = (displacement(tilt, 0.0), displacement(-tilt, 0.0));
    let torque = 0.1;
    let (push, pull) = (displacement(0.0, torque), displacement(0.0, -torque));
    let mut a = DMatrix::zeros(4, 4);
    a[(0, 1)] = 1.0;
    a[(2, 3)] = 1.0;
    let mut b = DMatrix::zeros(4, 1);
    for (row, i) in [(1, 0), (3, 2)] {
        a[(row, 0)] = (up[i] - down[i]) / (2.0 * tilt) * 2.0 / (t * t);
        b[(row, 0)] = (push[i] - pull[i]) / (2.0 * torque) * 2.0 / (t * t);
    }
    let p = &exp.planar;
    let ball = &exp.params.ball;
    let [inertial_xz, _] = inertial_planars(&exp.urdf, &exp.params, &exp.planar)?;
    let inertial = inertial_xz.upright_linearization();
    let mut thesis = p.upright_linearization();
    let per_torque = 1.0 / ((p.body_mass + p.ball_mass) * ball.radius);
    thesis.b *= per_torque;
    Ok(PhysicsLinearisation {
        physics: Linearization { a, b },
        inertial,
        thesis,
    })
}

/// The body-rate commands of the report's kinematics table (rad/s, body frame): about
/// x, y, a diagonal, the vertical, and all three.
pub const KINEMATICS_COMMANDS: [[f64; 3]; 5] = [
    [2.0, 0.0, 0.0],
    [0.0, 2.0, 0.0],
    [1.4, 1.4, 0.0],
    [0.0, 0.0, 2.0],
    [1.0, -1.0, 1.0],
];

/// The validation report section.
pub fn report() -> Result<ReportSection, RobotError> {
    let exp = BallbotExperiment::build(BallbotScenario::default())?;
    let kin = kinematics(&exp, &KINEMATICS_COMMANDS, 3.0)?;
    let mut md = String::from(include_str!("templates/validation_report.md"));
    let f3 = |v: [f64; 3]| format!("({:.3}, {:.3}, {:.3})", v[0], v[1], v[2]);
    for r in &kin {
        md.push_str(&format!(
            "| {} | {} | {} | {:.1}% | {:.1}% | {:.1}% | {:.2} | {:.2} | {:.1} | {:.1}% |\n",
            f3(r.command),
            f3(r.measured),
            f3(r.from_wheels),
            100.0 * r.kinematic_error,
            100.0 * r.tracking_error,
            100.0 * r.ripple,
            r.contacts.per_step,
            1e3 * r.contacts.depth,
            r.contacts.zenith_deg,
            100.0 * r.contacts.drive_slip
        ));
    }
    let step = speed_step(&exp, 5.0, 1.0)?;
    let worst = largest(step.iter().map(|(_, a, b)| (a - b).abs()));
    md.push_str(&format!(
        include_str!("templates/validation_report_2.md"),
        exp.params.speed_loop.p,
        exp.params.speed_loop.i,
        exp.params.speed_loop.d,
        exp.params.speed_loop.n,
        worst,
        step.last().map(|s| s.1).unwrap_or(f64::NAN),
        step.last().map(|s| s.2).unwrap_or(f64::NAN)
    ));
    let lin = physics_linearization(&exp, 0.02)?;
    let ideal = BallbotExperiment::build(BallbotScenario {
        wheels: WheelKind::Ideal,
        ..exp.scenario.clone()
    })?;
    let ideal_lin = physics_linearization(&ideal, 0.02)?;
    md.push_str(include_str!("templates/validation_report_3.md"));
    for (name, i, j, is_b) in [
        ("A[θ̈, θ]", 1, 0, false),
        ("A[ẍ, θ]", 3, 0, false),
        ("B[θ̈]", 1, 0, true),
        ("B[ẍ]", 3, 0, true),
    ] {
        let pick = |l: &Linearization| if is_b { l.b[(i, j)] } else { l.a[(i, j)] };
        md.push_str(&format!(
            "| {name} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            pick(&lin.physics),
            pick(&ideal_lin.physics),
            pick(&lin.inertial),
            pick(&lin.thesis)
        ));
    }
    let ideal_kin = kinematics(
        &ideal,
        &[[2.0, 0.0, 0.0], [0.0, 0.0, 2.0], [1.0, -1.0, 1.0]],
        3.0,
    )?;
    let worst = largest(ideal_kin.iter().map(|r| r.kinematic_error));
    md.push_str(&format!(
        "\nIdeal omniwheels, the same kinematics check (rolling about x, spin, both): largest kinematic error {:.2}%.\n",
        100.0 * worst
    ));
    md.push_str(&lift_off_markdown(&exp.scenario)?);
    let tilts = [0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4];
    let mut figures = Vec::new();
    let mut tables = Vec::new();
    for (plant, wheels, file) in [
        ("jointed rollers", WheelKind::Rollers, "ballbot_model_error"),
        (
            "ideal omniwheels",
            WheelKind::Ideal,
            "ballbot_model_error_ideal",
        ),
    ] {
        let base = BallbotScenario {
            wheels,
            ..exp.scenario.clone()
        };
        let sweeps = tilt_sweeps(&base, &tilts, &TiltCase::ALL)?;
        sweep_markdown(&mut md, plant, &sweeps, &tilts);
        let (figure, table) = sweep_figure(file, plant, &sweeps, &tilts);
        figures.push(figure);
        tables.push(table);
    }
    let (robust_md, robust_table) = super::robustness::robustness_section(&exp.scenario)?;
    md.push_str(&robust_md);
    tables.push(("ballbot_robustness".into(), robust_table));
    Ok(ReportSection {
        title: "Ballbot".into(),
        markdown: md,
        figures,
        tables,
    })
}
