//! A ballbot experiment: the Rapier ballbot and the thesis's planar model, each under its
//! own instance of the controller, from a tilt, along a path, with a push; recorded and
//! summarised.

use super::controller::{
    design, kinematic_linearization, BallbotController, Design, ReferenceMode, YawGains, THESIS_Q,
    THESIS_R,
};
use super::generator::{RollerShape, WheelKind};
use super::generator::{BALL, BODY};
use super::inertia::inertial_planars;
use super::kinematics::OmniKinematics;
use super::model::{BallDrive, ModelBallbot, PlanarMechanics};
use super::params::BallbotParams;
use super::path::{PathPoint, PathReference, PathSegment};
use super::plant::{
    speed_loop_steps, BallbotPhysics, Drive, PhysicsBallbot, CONTACT_SOFTNESS, FLOOR_PATCH_RADIUS,
    MOTOR_TELEMETRY, PHYSICS_STEP, STATES,
};
use crate::metrics::largest;
use crate::recording::{log_reference_path, PlotSpec, TwinRecording};
use crate::robot::Robot as _;
use crate::robot::Timing;
use crate::scenario::check;
use crate::twin::{Trajectory, Twin, TwinTimings};
use nalgebra::{DVector, Vector3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use twinlab_control::LqrDesign;
use twinlab_models::ballbot::{AccelerationDriven, Planar, PlanarBallbot};
use twinlab_models::Linearization;
use twinlab_record::Recorder;
use twinlab_sim::mjcf::MjcfOptions;
use twinlab_sim::UrdfModel;

/// Everything that can stop a ballbot experiment.
pub type BallbotError = crate::error::RobotError;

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

/// How the physics plant's body differs from the URDF's, which the controller and the
/// models keep (1: as the URDF says).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyScales {
    /// The body's mass (its inertia with it).
    pub body_mass_scale: f64,
    /// The height of the body's centre of mass above the ball's centre (its inertia with
    /// the square: a taller body of the same shape).
    pub body_com_scale: f64,
}

impl Default for BodyScales {
    fn default() -> Self {
        Self {
            body_mass_scale: 1.0,
            body_com_scale: 1.0,
        }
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
    /// The physics plant's body relative to the URDF's.
    pub physics: BodyScales,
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
            physics: BodyScales::default(),
        }
    }
}

/// The plots.
pub const PLOTS: [PlotSpec; 6] = [
    PlotSpec::state("lean towards +x (rad)", "plots/lean_x", 0),
    PlotSpec::state("lean towards +y (rad)", "plots/lean_y", 4),
    PlotSpec::state("ball x (m)", "plots/ball_x", 2),
    PlotSpec::state("ball y (m)", "plots/ball_y", 6),
    PlotSpec::state("heading (rad)", "plots/yaw", 8),
    PlotSpec::state("wheel 1 speed (rad/s)", "plots/wheel_1", 10),
];

/// Figures of one run.
#[derive(Clone, Debug, Serialize)]
pub struct BallbotMetrics {
    /// First time the total tilt falls below 0.01 rad and stays there until the path
    /// starts (s); `None` if never.
    pub settle_time: Option<f64>,
    /// Largest total tilt (rad).
    pub max_tilt: f64,
    /// Ball distance from its start when the path starts (m).
    pub drift_before_path: f64,
    /// RMS of |ball − reference| over the path (m).
    pub path_rms_error: f64,
    /// Largest |ball − reference| over the path (m).
    pub path_max_error: f64,
    /// Largest total tilt after the push (rad), and the ball's largest distance from the
    /// reference after it (m).
    pub push_max_tilt: f64,
    /// See `push_max_tilt`.
    pub push_excursion: f64,
    /// Final total tilt (rad) and distance from the reference (m).
    pub final_tilt: f64,
    /// See `final_tilt`.
    pub final_error: f64,
    /// Largest |heading| (rad).
    pub max_heading_error: f64,
    /// Largest wheel voltage magnitude (V) and fraction of steps at the supply limit.
    pub max_voltage: f64,
    /// See `max_voltage`.
    pub saturated_fraction: f64,
    /// Largest |lean_x physics − lean_x model| over the first 3 s (rad).
    pub model_vs_physics_tilt: f64,
}

/// What a run produced.
pub struct BallbotRun {
    /// Physics trajectory (state per control tick).
    pub physics: Trajectory,
    /// Model trajectory.
    pub model: Trajectory,
    /// Path reference per tick.
    pub reference: Vec<PathPoint>,
    /// Motor voltages and currents per tick `[V1, V2, V3, I1, I2, I3]`.
    pub motors: Vec<[f64; 6]>,
    /// Figures.
    pub metrics: BallbotMetrics,
    /// Timings.
    pub timings: TwinTimings,
}

/// The planar parameters of the URDF: everything but the ball is the pendulum (mass and
/// COM height above the ball centre at zero joint angles), the ball is the cart.
pub fn planar_from_urdf(urdf: &UrdfModel, gravity: f64) -> Result<PlanarBallbot, BallbotError> {
    let poses =
        twinlab_sim::kinematics::forward_kinematics(urdf, nalgebra::Isometry3::identity(), |_| {
            None
        });
    let (mut mass, mut moment, mut ball) = (0.0, 0.0, 0.0);
    for (name, pose) in &poses {
        let link = urdf.link(name, "the ballbot's planar parameters")?;
        let m = link.inertial.mass.value;
        if name == BALL {
            ball = m;
            continue;
        }
        let c = pose * nalgebra::Point3::from(Vector3::from(link.inertial.origin.xyz.0));
        mass += m;
        moment += m * c.z;
    }
    Ok(PlanarBallbot {
        body_mass: mass,
        ball_mass: ball,
        length: moment / mass,
        gravity,
    })
}

/// A ballbot experiment, loaded and designed.
pub struct BallbotExperiment {
    /// The scenario.
    pub scenario: BallbotScenario,
    /// The URDF.
    pub urdf: Arc<UrdfModel>,
    /// The physics plant's body: the URDF's, the body scaled by `scenario.physics`.
    pub physics_urdf: Arc<UrdfModel>,
    /// The parameter file.
    pub params: BallbotParams,
    /// The planar model with the URDF's constants (what the ghost runs).
    pub planar: PlanarBallbot,
    /// The planar model the gain was designed on and its linearisation.
    pub design_model: (PlanarBallbot, Linearization),
    /// The LQ design.
    pub lq: LqrDesign,
    /// The path.
    pub path: PathReference,
}

impl crate::robot::RobotRun for BallbotRun {
    fn plants(&self) -> crate::robot::PlantRuns<'_> {
        crate::robot::PlantRuns::physics_and_model(&self.physics, &self.model, self.timings)
    }
    /// The motor voltages and currents and the path reference.
    fn extra_series(&self) -> Vec<crate::lab::Column> {
        use crate::lab::Column;
        let run = self;
        let mut out: Vec<Column> = super::plant::MOTOR_TELEMETRY
            .iter()
            .enumerate()
            .map(|(i, name)| Column {
                name: format!("physics.{name}"),
                values: run.motors.iter().map(|m| m[i]).collect(),
            })
            .collect();
        out.extend(["x", "y"].iter().enumerate().map(|(i, axis)| Column {
            name: format!("reference.{axis}"),
            values: run.reference.iter().map(|r| r.position[i]).collect(),
        }));
        out
    }
}

impl BallbotExperiment {
    /// Validates, loads and designs.
    pub fn new(scenario: BallbotScenario) -> Result<Self, BallbotError> {
        let s = &scenario;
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
        let params = BallbotParams::load(&s.params).map_err(BallbotError::Config)?;
        let urdf = Arc::new(UrdfModel::load(match s.wheels {
            WheelKind::Rollers => &s.urdf,
            WheelKind::Ideal => &s.ideal_urdf,
        })?);
        let planar = planar_from_urdf(&urdf, s.gravity)?;
        let physics_urdf = if s.physics == BodyScales::default() {
            urdf.clone()
        } else {
            Arc::new(urdf.with_link_scaled(
                BODY,
                s.physics.body_mass_scale,
                s.physics.body_com_scale,
            )?)
        };
        let design_model = match s.design {
            Design::Thesis => {
                let m = PlanarBallbot::thesis();
                (m, m.upright_linearization())
            }
            Design::Urdf => (planar, planar.upright_linearization()),
            Design::Kinematic => (planar, kinematic_linearization(planar.length, s.gravity)),
        };
        let lq = design(&design_model.1, s.q, s.r)?;
        let path = PathReference {
            segments: s.path.clone(),
            heading: s.initial.yaw,
        };
        Ok(Self {
            scenario,
            urdf,
            physics_urdf,
            params,
            planar,
            design_model,
            lq,
            path,
        })
    }

    /// The run length (s).
    pub fn duration(&self) -> f64 {
        if self.scenario.duration > 0.0 {
            self.scenario.duration
        } else {
            self.path.duration() + 6.0
        }
    }

    /// The engine settings the scenario asks for.
    pub fn physics_settings(&self) -> BallbotPhysics {
        let s = &self.scenario;
        BallbotPhysics {
            dt: s.dt,
            substeps: s.substeps,
            roller_armature: s.roller_armature,
            gravity: s.gravity,
            contact_softness: [s.contact_frequency, s.contact_damping],
            contact_recycling: s.contact_recycling,
            wheels: s.wheels,
            roller_shape: s.roller_shape,
            floor_patch_radius: s.floor_patch_radius,
            preload: s.preload,
        }
    }

    /// The physics plant, tilted as the scenario says.
    pub fn physics(&self) -> Result<PhysicsBallbot, BallbotError> {
        let s = &self.scenario;
        let mut p = PhysicsBallbot::new(
            self.physics_urdf.clone(),
            self.params.clone(),
            self.physics_settings(),
        )?;
        p.tilt(s.initial.lean_x, s.initial.lean_y, s.initial.yaw);
        if s.push.time >= 0.0 {
            p.schedule_push(s.push.time, s.push.force, s.push.duration);
        }
        if s.initial.yaw_rate != 0.0 {
            p.world.set_link_velocity(
                super::generator::BODY,
                [0.0; 3],
                [0.0, 0.0, s.initial.yaw_rate],
            );
        }
        Ok(p)
    }

    /// A fresh controller.
    /// The scenario's controller: [`Self::controller`], or zero input for `none`.
    pub fn chosen_controller(&self) -> Box<dyn twinlab_control::Controller> {
        match self.scenario.controller {
            BallbotControllerKind::Lq => Box::new(self.controller()),
            BallbotControllerKind::None => {
                Box::new(twinlab_control::ConstantInput(DVector::zeros(5)))
            }
        }
    }

    /// The thesis's controller chain for this experiment.
    pub fn controller(&self) -> BallbotController {
        let s = &self.scenario;
        let k = &self.lq.k;
        let mut c = BallbotController::new(
            [k[(0, 0)], k[(0, 1)], k[(0, 2)], k[(0, 3)]],
            self.design_model.0,
            s.mode,
            OmniKinematics::new(&self.params),
            s.yaw,
            self.path.clone(),
            (s.balance_period / s.dt).round() as usize,
            s.dt,
            s.max_speed,
        );
        c.thesis_kinematics = s.thesis_kinematics;
        c
    }

    /// The model plant with the URDF's constants, of the scenario's kind: with drives, or
    /// with the commanded acceleration — then the thesis's force-driven model when `a_ref` goes through
    /// it (`mode = model`), else the acceleration-driven one.
    pub fn model(&self) -> Result<ModelBallbot, BallbotError> {
        let s = &self.scenario;
        let kinematics = OmniKinematics::new(&self.params);
        let (mechanics, drive) = match s.model {
            ModelKind::Drives => {
                let loop_every = speed_loop_steps(&self.params, s.dt);
                let drives = (0..3)
                    .map(|_| Drive::new(&self.params, s.dt * loop_every as f64))
                    .collect();
                (
                    PlanarMechanics::Inertial(inertial_planars(self)?),
                    BallDrive::drives(drives, loop_every, kinematics.clone(), s.dt),
                )
            }
            ModelKind::Commanded => (
                ModelBallbot::commanded(match s.mode {
                    ReferenceMode::Model => Planar::Thesis(self.planar),
                    ReferenceMode::Direct => Planar::Acceleration(AccelerationDriven {
                        length: self.planar.length,
                        gravity: s.gravity,
                    }),
                }),
                BallDrive::commanded(),
            ),
        };
        let mut m = ModelBallbot::new(
            mechanics,
            drive,
            kinematics,
            [s.initial.lean_x, s.initial.lean_y],
            s.dt,
            self.urdf.clone(),
        );
        m.offset = Vector3::new(s.ghost_offset[0], s.ghost_offset[1], 0.0);
        Ok(m)
    }

    fn metrics(
        &self,
        physics: &Trajectory,
        model: &Trajectory,
        reference: &[PathPoint],
        motors: &[[f64; 6]],
    ) -> BallbotMetrics {
        let s = &self.scenario;
        let tilt = |x: &DVector<f64>| twinlab_models::ballbot::TwoPlanes::total_tilt(x[0], x[4]);
        let err = |x: &DVector<f64>, r: &PathPoint| {
            ((x[2] - r.position[0]).powi(2) + (x[6] - r.position[1]).powi(2)).sqrt()
        };
        let path_start = self
            .path
            .segments
            .first()
            .map(|seg| match seg {
                PathSegment::Hold { duration } => *duration,
                _ => 0.0,
            })
            .unwrap_or(0.0);
        let path_end = self.path.duration();
        let n = physics.x.len().min(reference.len());
        let mut settle = None;
        for k in 0..n {
            let t = physics.t[k];
            if t > path_start {
                break;
            }
            if tilt(&physics.x[k]) < 0.01 {
                settle.get_or_insert(t);
            } else {
                settle = None;
            }
        }
        let in_path: Vec<f64> = (0..n)
            .filter(|&k| physics.t[k] >= path_start && physics.t[k] <= path_end)
            .map(|k| err(&physics.x[k], &reference[k]))
            .collect();
        let after_push: Vec<usize> = (0..n)
            .filter(|&k| s.push.time >= 0.0 && physics.t[k] >= s.push.time)
            .collect();
        let at_start = (0..n).find(|&k| physics.t[k] >= path_start).unwrap_or(0);
        let v: Vec<f64> = motors
            .iter()
            .map(|m| m[..3].iter().map(|v| v.abs()).fold(0.0, f64::max))
            .collect();
        let supply = self.params.motor.supply_voltage;
        let first3 = (0..n.min(model.x.len()))
            .filter(|&k| physics.t[k] <= 3.0)
            .map(|k| (physics.x[k][0] - model.x[k][0]).abs())
            .fold(0.0, f64::max);
        let last = n.saturating_sub(1);
        BallbotMetrics {
            settle_time: settle,
            max_tilt: physics.x.iter().map(tilt).fold(0.0, f64::max),
            drift_before_path: physics
                .x
                .get(at_start)
                .map(|x| (x[2].powi(2) + x[6].powi(2)).sqrt())
                .unwrap_or(f64::NAN),
            path_rms_error: (in_path.iter().map(|e| e * e).sum::<f64>()
                / in_path.len().max(1) as f64)
                .sqrt(),
            path_max_error: largest(in_path.iter().copied()),
            push_max_tilt: after_push
                .iter()
                .map(|&k| tilt(&physics.x[k]))
                .fold(0.0, f64::max),
            push_excursion: after_push
                .iter()
                .map(|&k| err(&physics.x[k], &reference[k]))
                .fold(0.0, f64::max),
            final_tilt: physics.x.get(last).map(tilt).unwrap_or(f64::NAN),
            final_error: if n > 0 {
                err(&physics.x[last], &reference[last])
            } else {
                f64::NAN
            },
            max_heading_error: physics.x.iter().map(|x| x[8].abs()).fold(0.0, f64::max),
            max_voltage: largest(v.iter().copied()),
            saturated_fraction: v.iter().filter(|m| **m >= supply - 1e-9).count() as f64
                / v.len().max(1) as f64,
            model_vs_physics_tilt: first3,
        }
    }
}

/// The run's summary as Markdown (printed by `run` and stored in the recording).
pub fn summary_markdown(exp: &BallbotExperiment, m: &BallbotMetrics) -> String {
    let k = &exp.lq.k;
    format!(
        "# ballbot: {:?} design, {:?} reference, from lean ({}, {}) rad\n\nplanar parameters from the URDF: body {:.3} kg, ball {:.3} kg, L = {:.3} m\n\nLQ gain per plane [θ, θ̇, x, ẋ] (thesis sign of θ): [{:.3}, {:.3}, {:.3}, {:.3}]\n\n| quantity | value |\n|---|---|\n| settled (total tilt < 0.01 rad) at | {} |\n| largest tilt | {:.4} rad |\n| ball drift before the path | {:.4} m |\n| path RMS / largest error | {:.4} / {:.4} m |\n| after the push: largest tilt, excursion | {:.4} rad, {:.4} m |\n| final tilt, distance from reference | {:.4} rad, {:.4} m |\n| largest heading error | {:.4} rad |\n| largest motor voltage, time at the supply limit | {:.2} V, {:.2}% |\n| lean model ({:?}) − physics, first 3 s | {:.4} rad |\n",
        exp.scenario.design, exp.scenario.mode, exp.scenario.initial.lean_x, exp.scenario.initial.lean_y,
        exp.planar.body_mass, exp.planar.ball_mass, exp.planar.length,
        k[(0, 0)], k[(0, 1)], k[(0, 2)], k[(0, 3)],
        m.settle_time.map(|t| format!("{t:.2} s")).unwrap_or_else(|| "never".into()),
        m.max_tilt, m.drift_before_path, m.path_rms_error, m.path_max_error,
        m.push_max_tilt, m.push_excursion, m.final_tilt, m.final_error, m.max_heading_error,
        m.max_voltage, 100.0 * m.saturated_fraction, exp.scenario.model, m.model_vs_physics_tilt,
    )
}

/// The run's summary: Markdown and JSON.
pub fn summary(
    exp: &BallbotExperiment,
    run: &BallbotRun,
) -> Result<crate::robot::Summary, BallbotError> {
    let json = serde_json::json!({
        "robot": "ballbot",
        "scenario": serde_json::to_value(&exp.scenario)?,
        "planar_parameters": {"body_mass": exp.planar.body_mass, "ball_mass": exp.planar.ball_mass, "length": exp.planar.length},
        "design_in_use": {"a": crate::lab::rows(&exp.design_model.1.a), "b": crate::lab::rows(&exp.design_model.1.b), "k": crate::lab::rows(&exp.lq.k)},
        "designs": super::controller::design_table(exp)?,
        "metrics": serde_json::to_value(&run.metrics)?,
    });
    Ok(crate::robot::Summary {
        markdown: super::experiment::summary_markdown(exp, &run.metrics),
        json,
    })
}

/// What a random reset of a ballbot environment draws: a lean within ±0.1 rad in each
/// plane (the thesis's initial condition is 0.1 rad in both).
pub const RESET_RANGES: [crate::env::ResetRange; 2] = [
    crate::env::ResetRange::new("initial.lean_x", -0.1, 0.1, "rad"),
    crate::env::ResetRange::new("initial.lean_y", -0.1, 0.1, "rad"),
];

impl crate::robot::Experiment for BallbotExperiment {
    type Scenario = BallbotScenario;
    type Run = BallbotRun;

    fn build(scenario: BallbotScenario) -> Result<Self, BallbotError> {
        Self::new(scenario)
    }
    /// An environment's rules: upright and still at the origin, with the LQ's own weights
    /// `q` in each plane (actions are wheel-speed references, not the LQ's input, so they
    /// carry no weight); the episode ends when the body leans 0.5 rad in either plane.
    fn episode_rules(&self) -> Option<crate::env::EpisodeRules> {
        let q = self.scenario.q;
        let mut weights = vec![0.0; 16];
        weights[..4].copy_from_slice(&q);
        weights[4..8].copy_from_slice(&q);
        let fell = |state| crate::env::Bound {
            state,
            limit: 0.5,
            reason: "the body fell",
        };
        Some(crate::env::EpisodeRules {
            q: weights,
            r: vec![0.0; 5],
            x_ref: vec![0.0; 16],
            u_ref: vec![0.0; 5],
            bounds: vec![fell(0), fell(4)],
        })
    }
    /// The physics under its controller and, with `with_model`, the model under its own.
    fn twin(&self, with_model: bool) -> Result<Twin, BallbotError> {
        let model = || Ok(Box::new(self.model()?) as Box<dyn crate::twin::Plant>);
        let controller = || Ok(self.chosen_controller());
        let physics = Box::new(self.physics()?);
        Twin::physics_and_model(physics, model, controller, with_model, &STATES, 1e3)
    }
    /// Runs physics and model, recording if asked.
    fn run(&self, recorder: Option<&Recorder>) -> Result<BallbotRun, BallbotError> {
        let mut twin = self.twin(true)?;
        let layout = TwinRecording {
            plots: &PLOTS,
            urdf: &self.urdf,
            labels: vec!["physics".into(), "model".into(), "reference".into()],
            extra_views: &[
                ("wheel speeds: reference vs measured (rad/s)", "wheels"),
                ("motor voltages (V)", "motors/voltage"),
                ("motor currents (A)", "motors/current"),
            ],
            follow: None,
        };
        if let Some(rec) = recorder {
            log_reference_path(rec, self.path.duration(), 0.05, |t| {
                let p = self.path.sample(t).position;
                [p[0] as f32, p[1] as f32, 0.002]
            })?;
        }
        let mut reference = Vec::new();
        let mut motors = Vec::new();
        let timing = super::lab::Ballbot.timing(self);
        let limits = super::lab::Ballbot.input_limits(self);
        let timings = layout.run(&mut twin, timing, limits, recorder, |tick, rec| {
            let r = self.path.sample(tick.time);
            reference.push(r);
            let tel = tick.members[0].plant.telemetry();
            let get = |n: &str| {
                tel.iter()
                    .find(|(k, _)| *k == n)
                    .map(|(_, v)| *v)
                    .unwrap_or(0.0)
            };
            motors.push(MOTOR_TELEMETRY.map(get));
            let Some(rec) = rec else {
                return Ok(());
            };
            rec.scalar("plots/ball_x/reference", r.position[0])?;
            rec.scalar("plots/ball_y/reference", r.position[1])?;
            let ctl = tick.members[0].controller.telemetry();
            for (name, v) in &ctl {
                if let Some(i) = name
                    .strip_prefix("wheel_")
                    .and_then(|n| n.strip_suffix("_ref"))
                {
                    rec.scalar(&format!("wheels/{i}/reference"), *v)?;
                }
            }
            if let Some(x) = tick.members[0].trajectory.x.last() {
                for i in 0..3 {
                    rec.scalar(&format!("wheels/{}/measured", i + 1), x[10 + i])?;
                }
            }
            // The physics' motors, and the model's where it has drives (`model/<i>`).
            let model_tel = tick.members[1].plant.telemetry();
            for (prefix, tel) in [("", &tel), ("model/", &model_tel)] {
                for (name, v) in tel {
                    if let Some(i) = name.strip_prefix("voltage_") {
                        rec.scalar(&format!("motors/voltage/{prefix}{i}"), *v)?;
                    } else if let Some(i) = name.strip_prefix("current_") {
                        rec.scalar(&format!("motors/current/{prefix}{i}"), *v)?;
                    }
                }
            }
            Ok(())
        })?;
        let [physics, model] = twin.into_trajectories();
        let metrics = self.metrics(&physics, &model, &reference, &motors);
        Ok(BallbotRun {
            physics,
            model,
            reference,
            motors,
            metrics,
            timings,
        })
    }
    fn drawing(&self) -> Option<Arc<UrdfModel>> {
        Some(self.urdf.clone())
    }
    fn mjcf_export(&self) -> Result<Option<(&UrdfModel, MjcfOptions)>, BallbotError> {
        Ok(Some((&self.physics_urdf, self.mjcf_options()?)))
    }
}
