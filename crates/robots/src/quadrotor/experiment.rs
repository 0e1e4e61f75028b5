//! A quadrotor experiment: the Rapier quadrotor and the analytic model flown by the RPG
//! cascade along a mission, recorded and summarised.

use super::cascade::{hover, Cascade, CascadeGains};
use super::config::{composite_body, QuadrotorConfig};
use super::model::ModelQuadrotor;
use super::plant::{quat, PhysicsQuadrotor, BASE};
use super::trajectory::Mission;
use crate::metrics::largest;
use crate::recording::{log_reference_path, PlotSpec, TwinRecording};
use crate::robot::Robot as _;
use crate::robot::Timing;
use crate::scenario::check;
use crate::twin::{Trajectory, Twin, TwinTimings};
use nalgebra::{DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use twinlab_control::rpg::mixer::MixerConfig;
use twinlab_models::quadrotor::QuadrotorBody;
use twinlab_record::Recorder;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::mjcf::MjcfOptions;
use twinlab_sim::UrdfModel;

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

/// Everything that can stop a quadrotor experiment.
pub type QuadrotorError = crate::error::RobotError;

/// The quadrotor's plots.
pub const PLOTS: [PlotSpec; 7] = [
    PlotSpec::state("x (m)", "plots/x", 0),
    PlotSpec::state("y (m)", "plots/y", 1),
    PlotSpec::state("z (m)", "plots/z", 2),
    PlotSpec::input("rotor 1 thrust (N)", "plots/thrust_1", 0),
    PlotSpec::input("rotor 2 thrust (N)", "plots/thrust_2", 1),
    PlotSpec::input("rotor 3 thrust (N)", "plots/thrust_3", 2),
    PlotSpec::input("rotor 4 thrust (N)", "plots/thrust_4", 3),
];

/// Figures of a run.
#[derive(Clone, Debug, Serialize)]
pub struct QuadMetrics {
    /// RMS of |p − p_ref| over the run (m), physics.
    pub rms_position_error: f64,
    /// Largest |p − p_ref| (m), physics.
    pub max_position_error: f64,
    /// RMS of |p_model − p_physics| (m).
    pub rms_model_vs_physics: f64,
    /// Control ticks with the yaw torque given up / the collective shifted / thrusts clipped.
    pub saturation_counts: [usize; 3],
    /// Largest reference speed (m/s).
    pub max_reference_speed: f64,
    /// The body-rate LQR gain (rows).
    pub body_rate_gain: Vec<Vec<f64>>,
    /// What the reference asks of the vehicle (eqs. 67–84) against the limits.
    pub feasibility: twinlab_control::rpg::feasibility::Report,
}

/// What a run produced.
pub struct QuadRun {
    /// Physics.
    pub physics: Trajectory,
    /// Model.
    pub model: Trajectory,
    /// Reference positions at the ticks.
    pub reference: Vec<Vector3<f64>>,
    /// Figures.
    pub metrics: QuadMetrics,
    /// Timings.
    pub timings: TwinTimings,
}

impl crate::robot::RobotRun for QuadRun {
    fn plants(&self) -> crate::robot::PlantRuns<'_> {
        crate::robot::PlantRuns::physics_and_model(&self.physics, &self.model, self.timings)
    }
    /// The reference position, axis by axis.
    fn extra_series(&self) -> Vec<crate::lab::Column> {
        let axis = |i: usize, name: &str| crate::lab::Column {
            name: format!("reference.{name}"),
            values: self.reference.iter().map(|r| r[i]).collect(),
        };
        vec![axis(0, "x"), axis(1, "y"), axis(2, "z")]
    }
}

impl QuadRun {
    /// RMS altitude error against the reference over the second half of the run (m).
    pub fn late_altitude_rms(&self) -> f64 {
        let n = self.physics.x.len().min(self.reference.len());
        let e: Vec<f64> = self.physics.x[n / 2..n]
            .iter()
            .zip(&self.reference[n / 2..n])
            .map(|(x, p)| x[2] - p.z)
            .collect();
        (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt()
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
}

impl Default for QuadPhysics {
    fn default() -> Self {
        Self {
            mass_scale: 1.0,
            inertia_scale: 1.0,
        }
    }
}

/// A quadrotor experiment.
pub struct QuadrotorExperiment {
    /// The scenario.
    pub scenario: QuadrotorScenario,
    /// The URDF.
    pub urdf: Arc<UrdfModel>,
    /// The physics plant's body: the URDF's, the airframe scaled by `scenario.physics`.
    pub physics_urdf: Arc<UrdfModel>,
    /// The sidecar.
    pub config: QuadrotorConfig,
    /// Mass and inertia from the URDF.
    pub body: QuadrotorBody,
    /// The mission.
    pub mission: Mission,
    /// Centre of mass of the whole body in the base frame (m).
    pub com_body: Vector3<f64>,
}

/// The state names.
pub const STATES: [&str; 14] = [
    "px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz", "vbat",
];

impl QuadrotorExperiment {
    /// What the MJCF export adds to the URDF: a free root, and at each rotor a site with
    /// its thrust along the rotor axis and its drag torque `±κ f` (κ at the hover thrust
    /// `m g / 4`: MuJoCo's gear is constant, the project's κ(f) is not), within the rotor
    /// thrust limits.
    pub fn mjcf_options(&self) -> twinlab_sim::mjcf::MjcfOptions {
        use twinlab_sim::mjcf::{MjcfActuator, MjcfOptions, MjcfSite};
        let kappa = self
            .config
            .rotor_model()
            .kappa(self.body.mass * self.scenario.gravity / 4.0);
        let sites = (1..=4)
            .map(|i| MjcfSite {
                name: format!("thrust_{i}"),
                link: format!("rotor_{i}"),
                pos: [0.0; 3],
            })
            .collect();
        let actuators = super::plant::SPIN
            .iter()
            .enumerate()
            .map(|(i, spin)| MjcfActuator::SiteForce {
                site: format!("thrust_{}", i + 1),
                gear: [0.0, 0.0, 1.0, 0.0, 0.0, spin * kappa],
                range: self.config.rotor.thrust_limits,
            })
            .collect();
        MjcfOptions {
            timestep: self.scenario.dt,
            gravity: [0.0, 0.0, -self.scenario.gravity],
            floating_root: true,
            sites,
            actuators,
            ..Default::default()
        }
    }

    /// Validates and loads.
    pub fn new(scenario: QuadrotorScenario) -> Result<Self, QuadrotorError> {
        let s = &scenario;
        let duration = if s.duration == 0.0 { 1.0 } else { s.duration };
        Timing::new(s.dt, 1, s.control_period, s.record_period, duration).check()?;
        let fin = |v: f64| v.is_finite();
        check(
            fin(s.height) && s.height.abs() <= 100.0,
            "height",
            s.height,
            "|height| <= 100 m",
        )?;
        check(
            fin(s.gravity) && (0.0..=100.0).contains(&s.gravity),
            "gravity",
            s.gravity,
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
        check(
            fin(s.latency) && (0.0..=1.0).contains(&s.latency),
            "latency",
            s.latency,
            "0 <= latency <= 1 s",
        )?;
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
        for (key, v) in [
            ("physics.mass_scale", s.physics.mass_scale),
            ("physics.inertia_scale", s.physics.inertia_scale),
        ] {
            check(
                fin(v) && (0.1..=10.0).contains(&v),
                key,
                v,
                "a factor from 0.1 to 10",
            )?;
        }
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
        let urdf = Arc::new(UrdfModel::load(&s.urdf)?);
        let config = QuadrotorConfig::load(&s.config).map_err(QuadrotorError::Config)?;
        let (mass, com_body, inertia) = composite_body(&urdf, BASE)?;
        let physics_urdf = if s.physics == QuadPhysics::default() {
            urdf.clone()
        } else {
            // I → s_m l² I with l = √(s_I / s_m) gives the asked inertia factor; the base's
            // centre of mass is its origin, which a length factor leaves where it is.
            let (m, i) = (s.physics.mass_scale, s.physics.inertia_scale);
            Arc::new(urdf.with_link_scaled(BASE, m, (i / m).sqrt())?)
        };
        let body = QuadrotorBody {
            mass,
            inertia: [inertia[(0, 0)], inertia[(1, 1)], inertia[(2, 2)]],
            drag: config.drag.d,
            kh: config.drag.kh,
            drag_torque: config.drag.torque_a,
            rate_damping: config.drag.torque_b,
            gravity: s.gravity,
        };
        let start = Vector3::new(0.0, 0.0, 0.2);
        let mission = match s.mission {
            MissionKind::Hover => {
                let mut m = hover(start + Vector3::new(0.0, 0.0, s.height));
                if let Some(super::trajectory::Segment::Hover { duration, .. }) = m.0.first_mut() {
                    *duration = if s.duration > 0.0 { s.duration } else { 10.0 };
                }
                m
            }
            MissionKind::FigureEight => Mission::figure_eight_demo(
                start,
                s.height,
                s.eight_a,
                s.eight_b,
                s.eight_rate,
                s.eight_laps,
            ),
            MissionKind::Waypoints => {
                Mission::waypoints_demo(start, s.height, &s.waypoints, s.waypoint_speed)
                    .map_err(QuadrotorError::Config)?
            }
        };
        Ok(Self {
            scenario,
            urdf,
            physics_urdf,
            config,
            body,
            mission,
            com_body,
        })
    }

    /// The run length (s).
    pub fn duration(&self) -> f64 {
        if self.scenario.duration > 0.0 {
            self.scenario.duration
        } else {
            self.mission.duration()
        }
    }

    /// The vehicle's feasibility limits: the scenario's speed and rate, the collective
    /// thrust range of four rotors within their limits.
    pub fn feasibility_limits(&self) -> twinlab_control::rpg::feasibility::Limits {
        let [lo, hi] = self.config.rotor.thrust_limits;
        twinlab_control::rpg::feasibility::Limits {
            max_speed: self.scenario.max_speed,
            thrust: [4.0 * lo / self.body.mass, 4.0 * hi / self.body.mass],
            max_roll_pitch_rate: self.scenario.max_roll_pitch_rate,
        }
    }

    /// What the mission asks of the vehicle (eqs. 67–84).
    pub fn feasibility(&self) -> twinlab_control::rpg::feasibility::Report {
        self.mission
            .feasibility(self.scenario.gravity, &self.feasibility_limits())
    }

    /// The mixer configuration (mass, arm from the URDF, rotor model, limits).
    pub fn mixer(&self) -> MixerConfig {
        let arm = self
            .urdf
            .joint("rotor_1_mount", "arm length")
            .map(|j| {
                let [x, y, _] = j.origin.xyz.0;
                (x * x + y * y).sqrt()
            })
            .unwrap_or(0.17);
        MixerConfig {
            mass: self.body.mass,
            arm,
            rotor: self.config.rotor_model(),
            thrust_limits: self.config.rotor.thrust_limits,
            assured_yaw_torque: 0.0,
            iterations: 5,
        }
    }

    /// A fresh cascade.
    pub fn cascade(&self) -> Result<Cascade, QuadrotorError> {
        let s = &self.scenario;
        let j = Matrix3::from_diagonal(&Vector3::from(self.body.inertia));
        let drag = s.drag_compensation.then(|| self.config.drag());
        let mut c = Cascade::new(
            self.mission.clone(),
            CascadeGains::default(),
            j,
            self.config.motor.time_constant,
            self.mixer(),
            drag,
            s.gravity,
            s.control_period,
        )
        .map_err(|e| QuadrotorError::Config(format!("body-rate LQR: {e}")))?;
        c.battery = s.battery_compensation.then(|| self.config.battery.clone());
        if s.latency > 0.0 && s.latency_compensation {
            c.predictor = Some(super::cascade::Predictor::new(
                self.body,
                s.latency,
                s.control_period,
                s.dt,
            ));
        }
        Ok(c)
    }

    fn start(&self) -> (Isometry3<f64>, DVector<f64>) {
        let i = &self.scenario.initial;
        let p = self.mission.sample(0.0).p + Vector3::from(i.offset);
        let q = UnitQuaternion::from_euler_angles(i.rpy[0], i.rpy[1], i.rpy[2]);
        let pose = Isometry3::from_parts(Translation3::from(p), q);
        // The model's state is the whole body's centre of mass, the physics' too.
        let p = p + q * self.com_body;
        let c = q.quaternion();
        let x0 = DVector::from_vec(vec![
            p.x,
            p.y,
            p.z,
            i.velocity[0],
            i.velocity[1],
            i.velocity[2],
            c.w,
            c.i,
            c.j,
            c.k,
            i.body_rates[0],
            i.body_rates[1],
            i.body_rates[2],
        ]);
        (pose, x0)
    }

    /// The Rapier plant at the start.
    pub fn physics(&self) -> Result<PhysicsQuadrotor, QuadrotorError> {
        let (pose, _) = self.start();
        let i = &self.scenario.initial;
        Ok(PhysicsQuadrotor::new(
            self.physics_urdf.clone(),
            &self.config,
            self.scenario.dt,
            self.scenario.gravity,
            pose,
            i.velocity,
            i.body_rates,
        )?
        .with_latency(self.scenario.latency))
    }

    /// The analytic model at the start.
    pub fn model(&self) -> ModelQuadrotor {
        let (_, x0) = self.start();
        let urdf = self.urdf.clone();
        let dy = self.scenario.ghost_offset;
        let com = self.com_body;
        ModelQuadrotor::hovering(
            self.body,
            self.mixer(),
            self.config.motor.time_constant,
            x0,
            self.scenario.dt,
            Box::new(move |x| {
                let q = quat(x, 6);
                let origin = Vector3::new(x[0], x[1] + dy, x[2]) - q * com;
                let root = Isometry3::from_parts(Translation3::from(origin), q);
                forward_kinematics(&urdf, root, |_| None)
            }),
        )
        .with_battery(self.config.battery.clone())
        .with_latency(self.scenario.latency)
    }

    /// A fresh cascade reading the state through the sensor (when `sensor_noise` is on).
    pub fn controller(&self) -> Result<Box<dyn twinlab_control::Controller>, QuadrotorError> {
        if self.scenario.controller == QuadController::None {
            return Ok(Box::new(twinlab_control::ConstantInput(DVector::zeros(4))));
        }
        let cascade: Box<dyn twinlab_control::Controller> = Box::new(self.cascade()?);
        Ok(if self.scenario.sensor_noise {
            super::sensor::measured(
                cascade,
                &self.config.sensor,
                self.scenario.control_period,
                self.scenario.seed,
            )
        } else {
            cascade
        })
    }
}

/// What a random reset of a quadrotor environment draws: within ±0.5 m of the mission's
/// start on every axis, roll and pitch within ±0.3 rad, yaw within ±0.5 rad.
pub const RESET_RANGES: [crate::env::ResetRange; 6] = [
    crate::env::ResetRange::new("initial.offset[0]", -0.5, 0.5, "m"),
    crate::env::ResetRange::new("initial.offset[1]", -0.5, 0.5, "m"),
    crate::env::ResetRange::new("initial.offset[2]", -0.5, 0.5, "m"),
    crate::env::ResetRange::new("initial.rpy[0]", -0.3, 0.3, "rad"),
    crate::env::ResetRange::new("initial.rpy[1]", -0.3, 0.3, "rad"),
    crate::env::ResetRange::new("initial.rpy[2]", -0.5, 0.5, "rad"),
];

impl crate::robot::Experiment for QuadrotorExperiment {
    type Scenario = QuadrotorScenario;
    type Run = QuadRun;

    fn build(scenario: QuadrotorScenario) -> Result<Self, QuadrotorError> {
        Self::new(scenario)
    }
    /// An environment's rules: hold the start of the mission level and still, at the hover
    /// thrust `m g / 4` per rotor (weights 1 on position, 0.1 on velocity, 1 on the
    /// quaternion's vector part, 0.01 on body rates, 0.01 per N² of thrust); the episode
    /// ends 5 m away from that point along any axis.
    fn episode_rules(&self) -> Option<crate::env::EpisodeRules> {
        let p = self.mission.sample(0.0).p;
        let mut x_ref = vec![0.0; STATES.len()];
        x_ref[..3].copy_from_slice(p.as_slice());
        x_ref[6] = 1.0;
        // x_ref[13], the battery voltage, carries no weight.
        let q = [
            1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.0, 1.0, 1.0, 1.0, 0.01, 0.01, 0.01, 0.0,
        ];
        let bound = |state, axis| crate::env::Bound {
            state,
            limit: 5.0,
            reason: match axis {
                'x' => "flew 5 m away along x",
                'y' => "flew 5 m away along y",
                _ => "flew 5 m away along z",
            },
        };
        Some(crate::env::EpisodeRules {
            q: q.to_vec(),
            r: vec![0.01; 4],
            x_ref,
            u_ref: vec![self.body.mass * self.scenario.gravity / 4.0; 4],
            bounds: vec![bound(0, 'x'), bound(1, 'y'), bound(2, 'z')],
        })
    }
    /// The physics under its cascade and, with `with_model`, the model under its own.
    fn twin(&self, with_model: bool) -> Result<Twin, QuadrotorError> {
        let model = || Ok(Box::new(self.model()) as Box<dyn crate::twin::Plant>);
        let physics = Box::new(self.physics()?);
        Twin::physics_and_model(
            physics,
            model,
            || self.controller(),
            with_model,
            &STATES,
            1e4,
        )
    }
    /// Runs physics and model under their own cascades, recording if asked.
    fn run(&self, recorder: Option<&Recorder>) -> Result<QuadRun, QuadrotorError> {
        let mut twin = self.twin(true)?;
        let layout = TwinRecording {
            plots: &PLOTS,
            urdf: &self.urdf,
            labels: vec!["physics".into(), "model".into(), "reference".into()],
            extra_views: &[
                ("attitude (rad)", "attitude"),
                ("position error (m)", "error"),
                ("saturation flags", "saturation"),
            ],
            follow: Some("world/physics/base_link"),
        };
        if let Some(rec) = recorder {
            log_reference_path(rec, self.mission.duration(), 0.02, |t| {
                let p = self.mission.sample(t).p;
                [p.x as f32, p.y as f32, p.z as f32]
            })?;
        }
        let timing = super::lab::Quadrotor.timing(self);
        let every = timing.control_ticks_per_record();
        let mut sat = [0usize; 3];
        let mut reference = Vec::new();
        let limits = super::lab::Quadrotor.input_limits(self);
        let timings = layout.run(&mut twin, timing, limits, recorder, |tick, rec| {
            let r = self.mission.sample(tick.time).p;
            reference.push(r);
            let tel = tick.members[0].controller.telemetry();
            for (name, v) in &tel {
                let k = match *name {
                    "yaw_saturated" => 0,
                    "thrust_saturated" => 1,
                    "clipped" => 2,
                    _ => continue,
                };
                if *v > 0.5 {
                    sat[k] += 1;
                }
            }
            let Some(rec) = rec else {
                return Ok(());
            };
            for (axis, v) in ["x", "y", "z"].iter().zip([r.x, r.y, r.z]) {
                rec.scalar(&format!("plots/{axis}/reference"), v)?;
            }
            for m in tick.members {
                if let Some(x) = m.trajectory.x.last() {
                    let (roll, pitch, yaw) = quat(x, 6).euler_angles();
                    for (n, v) in [("roll", roll), ("pitch", pitch), ("yaw", yaw)] {
                        rec.scalar(&format!("attitude/{n}/{}", m.label), v)?;
                    }
                    let e = Vector3::new(x[0], x[1], x[2]) - r;
                    rec.scalar(&format!("error/position/{}", m.label), e.norm())?;
                }
            }
            for (name, v) in tel.iter() {
                let path = match *name {
                    "roll_des" | "pitch_des" | "yaw_des" => {
                        format!("attitude/{}/desired", name.trim_end_matches("_des"))
                    }
                    "yaw_saturated" | "thrust_saturated" | "clipped" => {
                        format!("saturation/{name}")
                    }
                    _ => continue,
                };
                rec.scalar(&path, *v)?;
            }
            Ok(())
        })?;
        let [physics, model] = twin.into_trajectories();
        if let Some(rec) = recorder {
            // The flown path as a trail beside the reference path.
            let trail: Vec<[f32; 3]> = physics
                .x
                .iter()
                .step_by(every)
                .map(|x| [x[0] as f32, x[1] as f32, x[2] as f32])
                .collect();
            rec.static_path(
                "world/flown_path",
                &trail,
                twinlab_record::Rgba([0.2, 0.45, 0.9, 1.0]),
            )?;
        }
        let err: Vec<f64> = physics
            .x
            .iter()
            .zip(&reference)
            .map(|(x, r)| (Vector3::new(x[0], x[1], x[2]) - r).norm())
            .collect();
        let mvp: Vec<f64> = physics
            .x
            .iter()
            .zip(&model.x)
            .map(|(a, b)| Vector3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2]).norm())
            .collect();
        let rms = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt();
        let k = self.cascade()?.body_rate().k;
        let metrics = QuadMetrics {
            rms_position_error: rms(&err),
            max_position_error: largest(err.iter().copied()),
            rms_model_vs_physics: rms(&mvp),
            saturation_counts: sat,
            max_reference_speed: self.mission.max_speed(),
            body_rate_gain: k.row_iter().map(|r| r.iter().copied().collect()).collect(),
            feasibility: self.feasibility(),
        };
        Ok(QuadRun {
            physics,
            model,
            reference,
            metrics,
            timings,
        })
    }
    fn drawing(&self) -> Option<Arc<UrdfModel>> {
        Some(self.urdf.clone())
    }
    fn mjcf_export(&self) -> Result<Option<(&UrdfModel, MjcfOptions)>, QuadrotorError> {
        Ok(Some((&self.physics_urdf, self.mjcf_options())))
    }
}
