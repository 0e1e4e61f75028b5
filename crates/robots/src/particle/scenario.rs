//! The particle's scenario: the input law, its gains, the start, the force limit, timing
//! and the physics' body scale.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use twinlab_lab::env::ResetRange;
use twinlab_lab::scenario::{check, check_factor, check_finite, check_in, ScenarioError};

/// Constant force or PD move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleMode {
    /// `u = force` (eq. 5.3–5.4).
    ConstantForce,
    /// `u = −kP (p − target) − kD v` (eq. 5.5).
    Pd,
    /// No controller: zero force (the free particle keeps its initial velocity).
    None,
}

/// How the physics plant's body differs from the URDF's, which the controller and the
/// model keep (1: as the URDF says).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticlePhysics {
    /// The particle's mass, as a factor on the URDF's.
    pub mass_scale: f64,
    /// Viscous friction of the slider (N·s/m; 0: none, as the URDF and the course notes).
    pub damping: f64,
}

impl Default for ParticlePhysics {
    fn default() -> Self {
        Self {
            mass_scale: 1.0,
            damping: 0.0,
        }
    }
}

/// Everything that defines a particle run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticleScenario {
    /// The robot description (default: built-in `assets/particle.urdf`).
    pub urdf: PathBuf,
    /// Simulated duration (s).
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// Controller period (s), a whole multiple of `dt`.
    pub control_period: f64,
    /// Which input law.
    pub mode: ParticleMode,
    /// The constant force (N) in `constant_force` mode.
    pub force: f64,
    /// PD proportional gain kP (N/m).
    pub kp: f64,
    /// PD derivative gain kD (N·s/m).
    pub kd: f64,
    /// PD target position (m).
    pub target: f64,
    /// Initial position (m).
    pub p0: f64,
    /// Initial velocity (m/s).
    pub v0: f64,
    /// Force limit (N).
    pub force_limit: f64,
    /// Recorded sample period (s).
    pub record_period: f64,
    /// y offset of the model's ghost (m).
    pub ghost_offset: f64,
    /// The physics plant's body relative to the URDF's.
    pub physics: ParticlePhysics,
}

impl Default for ParticleScenario {
    fn default() -> Self {
        Self {
            urdf: twinlab_sim::assets::builtin("particle.urdf"),
            duration: 5.0,
            dt: 1e-3,
            substeps: 4,
            control_period: 1e-3,
            mode: ParticleMode::Pd,
            force: 1.0,
            kp: 10.0,
            kd: 5.0,
            target: 1.0,
            p0: 0.0,
            v0: 0.0,
            force_limit: 1000.0,
            record_period: 0.01,
            ghost_offset: 0.4,
            physics: ParticlePhysics::default(),
        }
    }
}

impl ParticleScenario {
    /// Range checks of every key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let fin = |v: f64| v.is_finite();
        twinlab_lab::scenario_timing!(self).check()?;
        let m = self.physics.mass_scale;
        check_factor("physics.mass_scale", m, 0.01, 100.0)?;
        let c = self.physics.damping;
        check_in("physics.damping", c, 0.0..=1e3, "0 to 1000 N·s/m")?;
        for (k, v) in [
            ("force", self.force),
            ("target", self.target),
            ("p0", self.p0),
            ("v0", self.v0),
        ] {
            check(
                fin(v) && v.abs() <= 15.0,
                k,
                v,
                "a finite number with |value| <= 15 (inside the 20 m joint limits)",
            )?;
        }
        check(
            fin(self.kp) && self.kp >= 0.0,
            "kp",
            self.kp,
            "a finite number >= 0",
        )?;
        check(
            fin(self.kd) && self.kd >= 0.0,
            "kd",
            self.kd,
            "a finite number >= 0",
        )?;
        check(
            fin(self.force_limit) && self.force_limit > 0.0,
            "force_limit",
            self.force_limit,
            "a finite number > 0",
        )?;
        check_finite("ghost_offset", self.ghost_offset)
    }
}

/// What a random reset of a particle environment draws: start within ±1 m, ±1 m/s.
pub const RESET_RANGES: [ResetRange; 2] = [
    ResetRange::new("p0", -1.0, 1.0, "m"),
    ResetRange::new("v0", -1.0, 1.0, "m/s"),
];
