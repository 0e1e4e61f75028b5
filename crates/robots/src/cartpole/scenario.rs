//! What a cart-pole run is made of: a TOML-loadable scenario.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use twinlab_control::PidGains;
use twinlab_lab::env::ResetRange;
use twinlab_lab::scenario::{check, check_factor, check_finite, check_in, ScenarioError};

/// Which controller balances the pole.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// LQR designed on the analytic model's upright linearisation.
    Lqr,
    /// Cascaded PID (cart position → pole angle reference → force).
    Pid,
    /// No controller: zero force, the passive plant (to check the engine against a
    /// reference of the equations).
    None,
}

/// Initial state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialState {
    /// Cart position (m).
    pub x: f64,
    /// Pole tilt from upright (rad), positive towards +x.
    pub theta: f64,
    /// Cart velocity (m/s).
    pub x_dot: f64,
    /// Pole rate (rad/s).
    pub theta_dot: f64,
}

impl Default for InitialState {
    fn default() -> Self {
        Self {
            x: 0.0,
            theta: 0.2,
            x_dot: 0.0,
            theta_dot: 0.0,
        }
    }
}

/// LQR weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LqrSettings {
    /// Diagonal of Q for `[p, θ, ṗ, θ̇]`.
    pub q: [f64; 4],
    /// R (force weight).
    pub r: f64,
    /// Design at the controller period with the DARE on the zero-order-hold model (true),
    /// or in continuous time with the CARE (false).
    pub discrete: bool,
}

impl Default for LqrSettings {
    fn default() -> Self {
        Self {
            q: [10.0, 100.0, 1.0, 1.0],
            r: 1.0,
            discrete: true,
        }
    }
}

/// Cascaded PID gains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidSettings {
    /// Outer (position) loop: rad of lean per m of position error.
    pub outer_kp: f64,
    /// Outer integral gain (rad per m·s).
    pub outer_ki: f64,
    /// Outer derivative gain (rad per m/s).
    pub outer_kd: f64,
    /// Largest lean the outer loop may ask for (rad).
    pub max_lean: f64,
    /// Inner (angle) loop: N per rad.
    pub inner_kp: f64,
    /// Inner integral gain (N per rad·s).
    pub inner_ki: f64,
    /// Inner derivative gain (N per rad/s).
    pub inner_kd: f64,
    /// Derivative filter bandwidth N of both loops (rad/s).
    pub derivative_filter: f64,
}

impl Default for PidSettings {
    fn default() -> Self {
        Self {
            outer_kp: 0.1,
            outer_ki: 0.0,
            outer_kd: 0.1,
            max_lean: 0.25,
            inner_kp: 20.0,
            inner_ki: 0.0,
            inner_kd: 4.0,
            derivative_filter: 100.0,
        }
    }
}

impl PidSettings {
    /// Outer and inner gains with limits (the inner limit is the force limit).
    pub fn gains(&self, force_limit: f64) -> (PidGains, PidGains) {
        (
            PidGains {
                kp: self.outer_kp,
                ki: self.outer_ki,
                kd: self.outer_kd,
                n: self.derivative_filter,
                out_min: -self.max_lean,
                out_max: self.max_lean,
            },
            PidGains {
                kp: self.inner_kp,
                ki: self.inner_ki,
                kd: self.inner_kd,
                n: self.derivative_filter,
                out_min: -force_limit,
                out_max: force_limit,
            },
        )
    }
}

/// How the physics plant's body differs from the URDF's, which the controller and the
/// models keep: the question of how wrong the model may be before the controller fails
/// on the physics. Each is a factor on the URDF's value (1: as the URDF says).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsScales {
    /// The cart's mass.
    pub cart_mass_scale: f64,
    /// The pole's mass (and with it its inertia).
    pub pole_mass_scale: f64,
    /// The pole's length: its centre of mass's distance from the hinge, and its inertia
    /// with the square (a longer pole of the same shape; the drawing keeps the URDF's).
    pub pole_length_scale: f64,
    /// Viscous friction of the cart's slider (N·s/m; 0: none, as the URDF).
    pub cart_damping: f64,
    /// Viscous friction of the pole's hinge (N·m·s/rad; 0: none, as the URDF).
    pub pole_damping: f64,
}

impl Default for PhysicsScales {
    fn default() -> Self {
        Self {
            cart_mass_scale: 1.0,
            pole_mass_scale: 1.0,
            pole_length_scale: 1.0,
            cart_damping: 0.0,
            pole_damping: 0.0,
        }
    }
}

impl PhysicsScales {
    /// Whether the physics is the URDF's body.
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }
}

/// Everything that defines a cart-pole run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CartPoleScenario {
    /// The robot description (default: the built-in `assets/cartpole.urdf`).
    pub urdf: PathBuf,
    /// Simulated duration (s).
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Rapier solver substeps per physics step.
    pub substeps: usize,
    /// Controller period (s); a whole multiple of `dt`.
    pub control_period: f64,
    /// Force limit |F| ≤ force_limit (N), applied to every plant.
    pub force_limit: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// LQR or PID.
    pub controller: ControllerKind,
    /// Initial state.
    pub initial: InitialState,
    /// LQR weights.
    pub lqr: LqrSettings,
    /// PID gains.
    pub pid: PidSettings,
    /// Period of the recorded samples (s); a whole multiple of `control_period`.
    pub record_period: f64,
    /// Lateral (y) offset of the analytic model's ghost in the 3D view (m).
    pub ghost_offset: f64,
    /// The physics plant's body relative to the URDF's (the controller and models keep
    /// the URDF's).
    pub physics: PhysicsScales,
    /// A pseudo-random binary force added to the controller's (an identification
    /// experiment's excitation; amplitude 0: none).
    pub excitation: Excitation,
}

/// A pseudo-random binary excitation: ±`amplitude` (N), the sign drawn afresh every `hold`
/// seconds from `seed`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Excitation {
    /// Amplitude (N; 0: none).
    pub amplitude: f64,
    /// How long each sign is held (s).
    pub hold: f64,
    /// The seed of the signs.
    pub seed: u64,
}

impl Default for Excitation {
    fn default() -> Self {
        Self {
            amplitude: 0.0,
            hold: 0.2,
            seed: 1,
        }
    }
}

impl Default for CartPoleScenario {
    fn default() -> Self {
        Self {
            urdf: twinlab_sim::assets::builtin("cartpole.urdf"),
            duration: 10.0,
            dt: 1e-3,
            substeps: 1,
            control_period: 0.01,
            force_limit: 10.0,
            gravity: 9.81,
            controller: ControllerKind::Lqr,
            initial: InitialState::default(),
            lqr: LqrSettings::default(),
            pid: PidSettings::default(),
            record_period: 0.01,
            ghost_offset: 0.6,
            physics: PhysicsScales::default(),
            excitation: Excitation::default(),
        }
    }
}

impl CartPoleScenario {
    /// Physics steps per control tick.
    pub fn physics_steps_per_control(&self) -> usize {
        (self.control_period / self.dt).round() as usize
    }

    /// Control ticks per recorded sample.
    pub fn control_ticks_per_record(&self) -> usize {
        (self.record_period / self.control_period).round().max(1.0) as usize
    }

    /// Range checks of every key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let fin = |v: f64| v.is_finite();
        twinlab_lab::scenario_timing!(self).check()?;
        check(
            fin(self.force_limit) && self.force_limit > 0.0,
            "force_limit",
            self.force_limit,
            "a finite number > 0 N",
        )?;
        check(
            fin(self.gravity) && self.gravity > 0.0 && self.gravity < 100.0,
            "gravity",
            self.gravity,
            "0 < gravity < 100 m/s²",
        )?;
        let p = &self.physics;
        for (key, v) in [
            ("physics.cart_mass_scale", p.cart_mass_scale),
            ("physics.pole_mass_scale", p.pole_mass_scale),
            ("physics.pole_length_scale", p.pole_length_scale),
        ] {
            check_factor(key, v, 0.1, 10.0)?;
        }
        for (key, v) in [
            ("physics.cart_damping", p.cart_damping),
            ("physics.pole_damping", p.pole_damping),
        ] {
            check_in(key, v, 0.0..=100.0, "0 to 100 (viscous friction)")?;
        }
        let e = &self.excitation;
        check_in(
            "excitation.amplitude",
            e.amplitude,
            0.0..=1e3,
            "0 to 1000 N",
        )?;
        check(
            fin(e.hold) && e.hold > 0.0 && e.hold <= 1e3,
            "excitation.hold",
            e.hold,
            "0 < hold <= 1000 s",
        )?;
        let i = &self.initial;
        check(
            fin(i.x) && i.x.abs() < 4.0,
            "initial.x",
            i.x,
            "|x| < 4 m (inside the rail)",
        )?;
        check(
            fin(i.theta) && i.theta.abs() < std::f64::consts::PI,
            "initial.theta",
            i.theta,
            "|theta| < pi rad",
        )?;
        check(
            fin(i.x_dot) && i.x_dot.abs() < 100.0,
            "initial.x_dot",
            i.x_dot,
            "|x_dot| < 100 m/s",
        )?;
        check(
            fin(i.theta_dot) && i.theta_dot.abs() < 100.0,
            "initial.theta_dot",
            i.theta_dot,
            "|theta_dot| < 100 rad/s",
        )?;
        for (k, q) in self.lqr.q.iter().enumerate() {
            check(
                fin(*q) && *q >= 0.0,
                &format!("lqr.q[{k}]"),
                q,
                "a finite number >= 0",
            )?;
        }
        check(
            fin(self.lqr.r) && self.lqr.r > 0.0,
            "lqr.r",
            self.lqr.r,
            "a finite number > 0",
        )?;
        let (outer, inner) = self.pid.gains(self.force_limit);
        outer.validate().map_err(|e| ScenarioError::Range {
            key: "pid.outer_*".into(),
            value: format!("{outer:?}"),
            expected: e,
        })?;
        inner.validate().map_err(|e| ScenarioError::Range {
            key: "pid.inner_*".into(),
            value: format!("{inner:?}"),
            expected: e,
        })?;
        check(
            fin(self.pid.max_lean) && self.pid.max_lean > 0.0 && self.pid.max_lean < 1.5,
            "pid.max_lean",
            self.pid.max_lean,
            "0 < max_lean < 1.5 rad",
        )?;
        check_finite("ghost_offset", self.ghost_offset)?;
        Ok(())
    }
}

/// What a random reset of a cart-pole environment draws: the cart within ±0.5 m of the
/// rail's centre, the pole within ±0.2 rad of upright (where the default LQR recovers,
/// `twinlab validate cartpole`), both rates within ±0.2.
pub const RESET_RANGES: [ResetRange; 4] = [
    ResetRange::new("initial.x", -0.5, 0.5, "m"),
    ResetRange::new("initial.theta", -0.2, 0.2, "rad"),
    ResetRange::new("initial.x_dot", -0.2, 0.2, "m/s"),
    ResetRange::new("initial.theta_dot", -0.2, 0.2, "rad/s"),
];
