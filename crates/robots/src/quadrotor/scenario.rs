//! The quadrotor's scenario: the mission, the cascade's options, timing, the start, the
//! physics' airframe scale and what an environment's random reset draws.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use twinlab_lab::env::ResetRange;
use twinlab_lab::scenario::{check, check_factor, check_in, ScenarioError};
use twinlab_lab::Timing;

/// Which reference the cascade flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionKind {
    /// Hold the start position.
    Hover,
    /// Take off, hover, figure-eight, land.
    FigureEight,
    /// Take off, hover, a minimum-snap path through `waypoints` and back, land.
    Waypoints,
}

/// Initial deviation from the mission start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadInitial {
    /// Position offset from the mission start (m).
    pub offset: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
    /// Velocity (m/s).
    pub velocity: [f64; 3],
    /// Body rates (rad/s).
    pub body_rates: [f64; 3],
}

impl Default for QuadInitial {
    fn default() -> Self {
        Self {
            offset: [0.0; 3],
            rpy: [0.0; 3],
            velocity: [0.0; 3],
            body_rates: [0.0; 3],
        }
    }
}

/// What flies the quadrotor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QuadController {
    /// The RPG cascade.
    #[default]
    Cascade,
    /// No controller: zero rotor thrust commands, the passive body.
    None,
}

/// Everything that defines a quadrotor run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadrotorScenario {
    /// What flies it: `cascade` or `none` (zero thrust, the passive body).
    pub controller: QuadController,
    /// The robot description.
    pub urdf: PathBuf,
    /// The sidecar (rotors, motors, drag).
    pub config: PathBuf,
    /// Simulated duration (s); 0 means the mission's own duration.
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Cascade period (s).
    pub control_period: f64,
    /// Recorded sample period (s).
    pub record_period: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// The mission.
    pub mission: MissionKind,
    /// Hover / take-off height above the start (m).
    pub height: f64,
    /// Figure-eight half-width A (m).
    pub eight_a: f64,
    /// Figure-eight half-height B (m).
    pub eight_b: f64,
    /// Figure-eight phase rate (rad/s).
    pub eight_rate: f64,
    /// Figure-eight laps.
    pub eight_laps: f64,
    /// Waypoints relative to the hover point (m), for `mission = "waypoints"`.
    pub waypoints: Vec<[f64; 3]>,
    /// Mean speed between waypoints (m/s); sets the minimum-snap segment durations.
    pub waypoint_speed: f64,
    /// Feasibility limit on the reference speed (m/s), eq. 67.
    pub max_speed: f64,
    /// Feasibility limit on the roll/pitch rate the reference asks for (rad/s), eq. 84.
    pub max_roll_pitch_rate: f64,
    /// Compensate rotor drag in the cascade (eqs. 14–46, 49, 54).
    pub drag_compensation: bool,
    /// Compensate the battery voltage in the cascade (eq. 65).
    pub battery_compensation: bool,
    /// Command latency between the cascade and the motors (s).
    pub latency: f64,
    /// Compensate the latency with the state predictor.
    pub latency_compensation: bool,
    /// Read the state through the sidecar's noisy, delayed `[sensor]` (false: the true
    /// state).
    pub sensor_noise: bool,
    /// The seed of every random number of the run (the sensor noise): the same seed, the
    /// same run.
    pub seed: u64,
    /// The physics plant's airframe relative to the URDF's (the cascade and the model keep
    /// the URDF's).
    pub physics: QuadPhysics,
    /// Initial deviation.
    pub initial: QuadInitial,
    /// y offset of the model's ghost (m).
    pub ghost_offset: f64,
}

impl Default for QuadrotorScenario {
    fn default() -> Self {
        Self {
            urdf: twinlab_sim::assets::builtin("quadrotor.urdf"),
            config: twinlab_sim::assets::builtin("quadrotor.toml"),
            duration: 0.0,
            dt: 1e-3,
            control_period: 5e-3,
            record_period: 0.01,
            gravity: 9.81,
            mission: MissionKind::FigureEight,
            height: 2.0,
            eight_a: 5.0,
            eight_b: 2.5,
            eight_rate: 1.0,
            eight_laps: 2.0,
            waypoints: vec![
                [4.0, 0.0, 0.0],
                [4.0, 4.0, 1.0],
                [0.0, 4.0, 0.5],
                [-3.0, 1.0, 0.0],
            ],
            waypoint_speed: 3.0,
            max_speed: 15.0,
            max_roll_pitch_rate: 6.0,
            drag_compensation: true,
            battery_compensation: true,
            latency: 0.0,
            latency_compensation: true,
            sensor_noise: true,
            seed: 7,
            physics: QuadPhysics::default(),
            controller: QuadController::Cascade,
            initial: QuadInitial::default(),
            ghost_offset: 0.0,
        }
    }
}

/// How the physics plant's airframe (the base link; the rotors stay) differs from the
/// URDF's: factors on its mass and on its inertia (1: as the URDF says).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadPhysics {
    /// The airframe's mass.
    pub mass_scale: f64,
    /// The airframe's inertia tensor.
    pub inertia_scale: f64,
    /// The rotors' thrust relative to the configuration's thrust curve (the physics makes
    /// `thrust_scale · f` where the motors are at `f`).
    pub thrust_scale: f64,
    /// The rotor-drag coefficients `d_x, d_y, d_z` relative to the configuration's.
    pub drag_scale: [f64; 3],
    /// The motors' time constant relative to the configuration's.
    pub time_constant_scale: f64,
    /// The rotor drag's thrust term `k_h` (eq. 13: `k_h v_h²` along the body's z) relative
    /// to the configuration's.
    pub kh_scale: f64,
}

impl Default for QuadPhysics {
    fn default() -> Self {
        Self {
            mass_scale: 1.0,
            inertia_scale: 1.0,
            thrust_scale: 1.0,
            drag_scale: [1.0; 3],
            time_constant_scale: 1.0,
            kh_scale: 1.0,
        }
    }
}

/// What a random reset of a quadrotor environment draws: within ±0.5 m of the mission's
/// start on every axis, roll and pitch within ±0.3 rad, yaw within ±0.5 rad.
pub const RESET_RANGES: [ResetRange; 6] = [
    ResetRange::new("initial.offset[0]", -0.5, 0.5, "m"),
    ResetRange::new("initial.offset[1]", -0.5, 0.5, "m"),
    ResetRange::new("initial.offset[2]", -0.5, 0.5, "m"),
    ResetRange::new("initial.rpy[0]", -0.3, 0.3, "rad"),
    ResetRange::new("initial.rpy[1]", -0.3, 0.3, "rad"),
    ResetRange::new("initial.rpy[2]", -0.5, 0.5, "rad"),
];

impl QuadrotorScenario {
    /// Range checks of every key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let s = self;
        let duration = if s.duration == 0.0 { 1.0 } else { s.duration };
        Timing::new(s.dt, 1, s.control_period, s.record_period, duration).check()?;
        let fin = |v: f64| v.is_finite();
        check(
            fin(s.height) && s.height.abs() <= 100.0,
            "height",
            s.height,
            "|height| <= 100 m",
        )?;
        check_in(
            "gravity",
            s.gravity,
            0.0..=100.0,
            "0 <= gravity <= 100 m/s^2",
        )?;
        for (key, v) in [("eight_a", s.eight_a), ("eight_b", s.eight_b)] {
            check(
                fin(v) && v.abs() <= 100.0,
                key,
                v,
                "a half-axis |value| <= 100 m",
            )?;
        }
        check_in("latency", s.latency, 0.0..=1.0, "0 <= latency <= 1 s")?;
        check(
            fin(s.ghost_offset) && s.ghost_offset.abs() <= 100.0,
            "ghost_offset",
            s.ghost_offset,
            "|ghost_offset| <= 100 m",
        )?;
        check(
            fin(s.eight_rate) && s.eight_rate > 0.0 && s.eight_rate <= 10.0,
            "eight_rate",
            s.eight_rate,
            "0 < eight_rate <= 10 rad/s",
        )?;
        let ph = &s.physics;
        for (key, v) in [
            ("physics.mass_scale", ph.mass_scale),
            ("physics.inertia_scale", ph.inertia_scale),
            ("physics.thrust_scale", ph.thrust_scale),
            ("physics.time_constant_scale", ph.time_constant_scale),
        ] {
            check_factor(key, v, 0.1, 10.0)?;
        }
        for (i, v) in ph.drag_scale.iter().enumerate() {
            check(
                fin(*v) && (0.0..=10.0).contains(v),
                &format!("physics.drag_scale[{i}]"),
                *v,
                "a factor from 0 to 10",
            )?;
        }
        check_factor("physics.kh_scale", ph.kh_scale, 0.0, 10.0)?;
        check(
            fin(s.eight_laps) && s.eight_laps >= 1.0 && s.eight_laps <= 100.0,
            "eight_laps",
            s.eight_laps,
            "1 <= eight_laps <= 100",
        )?;
        check(
            fin(s.waypoint_speed) && s.waypoint_speed > 0.0 && s.waypoint_speed <= 30.0,
            "waypoint_speed",
            s.waypoint_speed,
            "0 < waypoint_speed <= 30 m/s",
        )?;
        check(
            fin(s.max_speed) && s.max_speed > 0.0,
            "max_speed",
            s.max_speed,
            "a positive speed (m/s)",
        )?;
        check(
            fin(s.max_roll_pitch_rate) && s.max_roll_pitch_rate > 0.0,
            "max_roll_pitch_rate",
            s.max_roll_pitch_rate,
            "a positive rate (rad/s)",
        )?;
        check(
            s.mission != MissionKind::Waypoints || !s.waypoints.is_empty(),
            "waypoints",
            "[]",
            "at least one waypoint for mission = \"waypoints\"",
        )?;
        for v in s
            .waypoints
            .iter()
            .flatten()
            .chain(&s.initial.offset)
            .chain(&s.initial.rpy)
            .chain(&s.initial.velocity)
            .chain(&s.initial.body_rates)
        {
            check(
                fin(*v) && v.abs() <= 50.0,
                "initial.* / waypoints",
                v,
                "finite numbers with |value| <= 50",
            )?;
        }
        Ok(())
    }
}
