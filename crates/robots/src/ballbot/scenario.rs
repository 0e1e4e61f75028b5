//! The ballbot's scenario: the robot's files and engine settings, the controller's design,
//! the start, the path, the push, the model beside the physics, the physics' body scale,
//! and what an environment's random reset draws.

use super::controller::{Design, ReferenceMode, YawGains, THESIS_Q, THESIS_R};
use super::generator::{RollerShape, WheelKind};
use super::path::PathSegment;
use super::plants::{CONTACT_SOFTNESS, FLOOR_PATCH_RADIUS, PHYSICS_STEP};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use twinlab_lab::env::ResetRange;
use twinlab_lab::scenario::{check, ScenarioError};
use twinlab_lab::Timing;

/// The initial condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallbotInitial {
    /// Lean towards +x (rad).
    pub lean_x: f64,
    /// Lean towards +y (rad).
    pub lean_y: f64,
    /// Heading (rad).
    pub yaw: f64,
    /// Body yaw rate (rad/s).
    pub yaw_rate: f64,
}

impl Default for BallbotInitial {
    fn default() -> Self {
        // The thesis §5.2.2: 0.1 rad in both planes.
        Self {
            lean_x: 0.1,
            lean_y: 0.1,
            yaw: 0.0,
            yaw_rate: 0.0,
        }
    }
}

/// A horizontal push on the body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Push {
    /// Start (s); negative for none.
    pub time: f64,
    /// Force at the body's centre of mass (N).
    pub force: [f64; 2],
    /// Duration (s).
    pub duration: f64,
}

impl Default for Push {
    fn default() -> Self {
        Self {
            time: 31.0,
            force: [0.0, 8.0],
            duration: 0.2,
        }
    }
}

/// What balances the ballbot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BallbotControllerKind {
    /// The thesis's chain: LQ balance, wheel-speed references, speed loops.
    #[default]
    Lq,
    /// No controller: zero wheel-speed references (the speed loops hold the wheels still).
    None,
}

/// How the physics plant's body and motors differ from the URDF's and the parameter
/// file's, which the controller and the models keep (1: as they say).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsScales {
    /// The body's mass (its inertia with it).
    pub body_mass_scale: f64,
    /// The height of the body's centre of mass above the ball's centre (its inertia with
    /// the square: a taller body of the same shape).
    pub body_com_scale: f64,
    /// The motors' torque constant k_t (torque per ampere) relative to the parameter
    /// file's `motor_constant`.
    pub torque_constant_scale: f64,
    /// The motors' back-EMF constant k_e (volts per rad/s) relative to the parameter
    /// file's (`back_emf_constant`, else `motor_constant`).
    pub back_emf_scale: f64,
}

impl Default for PhysicsScales {
    fn default() -> Self {
        Self {
            body_mass_scale: 1.0,
            body_com_scale: 1.0,
            torque_constant_scale: 1.0,
            back_emf_scale: 1.0,
        }
    }
}

impl PhysicsScales {
    /// Whether the body is the URDF's.
    pub fn body_is_nominal(&self) -> bool {
        self.body_mass_scale == 1.0 && self.body_com_scale == 1.0
    }
}

/// Everything that defines a ballbot run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallbotScenario {
    /// What balances it: `lq` or `none` (zero wheel-speed references).
    pub controller: BallbotControllerKind,
    /// The generated URDF.
    pub urdf: PathBuf,
    /// The parameter file (motors, speed loop).
    pub params: PathBuf,
    /// Simulated duration (s); 0: the path's duration plus 6 s.
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// Armature on the roller joints (kg·m²).
    pub roller_armature: f64,
    /// Natural frequency (Hz) with which the engine pushes contact penetrations out
    /// (100 by default, `plant::CONTACT_SOFTNESS`; Rapier's 30; the floor's is twice this).
    pub contact_frequency: f64,
    /// Damping ratio of that push (Rapier's 10 by default).
    pub contact_damping: f64,
    /// Let the engine reuse contacts of pairs that barely moved (Rapier's default).
    pub contact_recycling: bool,
    /// The omniwheels: jointed rollers (`urdf`) or the ideal-omniwheel constraint
    /// (`ideal_urdf`, the same robot without rollers).
    pub wheels: WheelKind,
    /// The URDF used when `wheels = "ideal"`.
    pub ideal_urdf: PathBuf,
    /// The rollers' contact surface: `barrel` (on the rim throughout) or `sphere` (the
    /// URDF-only approximation, scalloped between the rollers' middles).
    pub roller_shape: RollerShape,
    /// Radius (m) of the ball's contact patch on the floor: torsional friction up to
    /// ⅔ μ N a about the floor normal (0: the engine's point contact, which has none).
    pub floor_patch_radius: f64,
    /// A clamp holding the ball up into the wheels (N): the body and the ball pulled
    /// together along the line of their centres, which loads the wheels' contacts
    /// without moving the robot (`twinlab_sim::preload`); 0, the thesis robot, has none.
    /// A wheel that can only push lifts off when a recovery asks it to pull
    /// (docs/robots/ballbot.md, "Why the rollers recover less").
    pub preload: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Balance (LQ) period (s); the speed loop runs every physics step.
    pub balance_period: f64,
    /// Recorded sample period (s).
    pub record_period: f64,
    /// Which planar model the LQ gain comes from.
    pub design: Design,
    /// How `a_ref` becomes the ball's acceleration command.
    pub mode: ReferenceMode,
    /// LQ state weights per plane `[θ, θ̇, x, ẋ]` (the thesis's by default).
    pub q: [f64; 4],
    /// LQ input weight.
    pub r: f64,
    /// Use the thesis's kinematics (3.35) without the body's rate.
    pub thesis_kinematics: bool,
    /// Heading loop.
    pub yaw: YawGains,
    /// Limit of the commanded ball speed (m/s).
    pub max_speed: f64,
    /// The initial condition.
    pub initial: BallbotInitial,
    /// The path after the initial balancing.
    pub path: Vec<PathSegment>,
    /// A push.
    pub push: Push,
    /// Where the model's ghost is drawn, relative to its own position (m).
    pub ghost_offset: [f64; 2],
    /// Which planar model runs beside the physics.
    pub model: ModelKind,
    /// The physics plant's body and motors relative to the URDF's and the parameter
    /// file's.
    pub physics: PhysicsScales,
}

/// The planar model beside the physics (see [`super::model`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The speed loops, DC motors and the planar models with the ball's, body's and
    /// wheels' inertia, driven by the wheel-speed references.
    Drives,
    /// The ball accelerates as commanded: the planar model of the design's mode driven
    /// by `a_ref` (the thesis's assumption of wheels that track their references).
    Commanded,
}

impl Default for BallbotScenario {
    fn default() -> Self {
        Self {
            urdf: twinlab_sim::assets::builtin("ballbot.urdf"),
            params: twinlab_sim::assets::builtin("ballbot.toml"),
            duration: 0.0,
            dt: PHYSICS_STEP,
            substeps: 1,
            roller_armature: 1e-5,
            contact_frequency: CONTACT_SOFTNESS[0],
            contact_damping: CONTACT_SOFTNESS[1],
            contact_recycling: true,
            wheels: WheelKind::Rollers,
            ideal_urdf: twinlab_sim::assets::builtin("ballbot_ideal.urdf"),
            roller_shape: RollerShape::Barrel,
            floor_patch_radius: FLOOR_PATCH_RADIUS,
            preload: 0.0,
            gravity: 9.81,
            balance_period: 0.01,
            record_period: 0.02,
            design: Design::Kinematic,
            mode: ReferenceMode::Direct,
            q: THESIS_Q,
            r: THESIS_R,
            thesis_kinematics: false,
            yaw: YawGains { kp: 20.0, kd: 2.0 },
            max_speed: 1.5,
            initial: BallbotInitial::default(),
            path: vec![
                PathSegment::Hold { duration: 5.0 },
                PathSegment::Move {
                    by: [1.0, 0.0],
                    duration: 4.0,
                },
                PathSegment::Hold { duration: 2.0 },
                PathSegment::Move {
                    by: [-1.0, 0.0],
                    duration: 4.0,
                },
                PathSegment::Hold { duration: 2.0 },
                PathSegment::Circle {
                    radius: 0.5,
                    duration: 12.0,
                },
                PathSegment::Hold { duration: 2.0 },
            ],
            push: Push::default(),
            ghost_offset: [0.0, 0.8],
            controller: BallbotControllerKind::Lq,
            model: ModelKind::Drives,
            physics: PhysicsScales::default(),
        }
    }
}

impl BallbotScenario {
    /// Range checks of every key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let s = self;
        let duration = if s.duration == 0.0 { 1.0 } else { s.duration };
        Timing::new(
            s.dt,
            s.substeps,
            s.balance_period,
            s.record_period,
            duration,
        )
        .check()?;
        check(
            s.floor_patch_radius.is_finite()
                && s.floor_patch_radius >= 0.0
                && s.floor_patch_radius < 0.1,
            "floor_patch_radius",
            s.floor_patch_radius,
            "a radius in metres, >= 0 and < 0.1",
        )?;
        check(
            s.preload.is_finite() && s.preload >= 0.0 && s.preload <= 1e4,
            "preload",
            s.preload,
            "a force in newtons, >= 0 and <= 10000",
        )?;
        check(
            s.roller_armature.is_finite() && s.roller_armature >= 0.0,
            "roller_armature",
            s.roller_armature,
            "a finite number >= 0",
        )?;
        check(
            s.contact_frequency.is_finite()
                && s.contact_frequency > 0.0
                && s.contact_frequency <= 1e4,
            "contact_frequency",
            s.contact_frequency,
            "0 < frequency <= 10000 Hz",
        )?;
        check(
            s.contact_damping.is_finite() && s.contact_damping > 0.0 && s.contact_damping <= 1e3,
            "contact_damping",
            s.contact_damping,
            "0 < damping ratio <= 1000",
        )?;
        check(
            s.max_speed.is_finite() && s.max_speed > 0.0,
            "max_speed",
            s.max_speed,
            "a positive speed (m/s)",
        )?;
        check(
            s.r.is_finite() && s.r > 0.0 && s.q.iter().all(|q| q.is_finite() && *q >= 0.0),
            "q / r",
            format!("{:?} / {}", s.q, s.r),
            "q >= 0 and r > 0",
        )?;
        for (key, v) in [
            ("physics.body_mass_scale", s.physics.body_mass_scale),
            ("physics.body_com_scale", s.physics.body_com_scale),
            (
                "physics.torque_constant_scale",
                s.physics.torque_constant_scale,
            ),
            ("physics.back_emf_scale", s.physics.back_emf_scale),
        ] {
            check(
                v.is_finite() && (0.1..=10.0).contains(&v),
                key,
                v,
                "a factor from 0.1 to 10",
            )?;
        }
        for v in [s.initial.lean_x, s.initial.lean_y] {
            check(
                v.is_finite() && v.abs() < 1.2,
                "initial.lean_x / lean_y",
                v,
                "|lean| < 1.2 rad",
            )?;
        }
        Ok(())
    }
}

/// What a random reset of a ballbot environment draws: a lean within ±0.1 rad in each
/// plane (the thesis's initial condition is 0.1 rad in both).
pub const RESET_RANGES: [ResetRange; 2] = [
    ResetRange::new("initial.lean_x", -0.1, 0.1, "rad"),
    ResetRange::new("initial.lean_y", -0.1, 0.1, "rad"),
];
