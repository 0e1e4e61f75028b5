//! One ballbot experiment, prepared: the URDF and the parameter file loaded, the planar
//! parameters read from the URDF, the LQ designed, the path; its plants and controller, and
//! the figures of a run.

use super::controller::{BallbotController, ReferenceMode};
use super::generator::BALL;
use super::inertia::inertial_planars;
use super::kinematics::OmniKinematics;
use super::model::{BallDrive, ModelBallbot, PlanarMechanics};
use super::params::BallbotParams;
use super::path::{PathPoint, PathReference, PathSegment};
use super::plants::{speed_loop_steps, BallbotPhysics, Drive, PhysicsBallbot, MOTOR_TELEMETRY};
use super::scenario::{BallbotControllerKind, BallbotScenario, ModelKind};
use nalgebra::{DVector, Vector3};
use serde::Serialize;
use std::sync::Arc;
use twinlab_control::LqrDesign;
use twinlab_lab::metrics::largest;
use twinlab_lab::twin::Role;
use twinlab_lab::{RobotError, Run};
use twinlab_models::ballbot::{AccelerationDriven, Planar, PlanarBallbot};
use twinlab_models::Linearization;
use twinlab_sim::UrdfModel;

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
    /// reference after it (m); NaN when no push happened within the run.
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

/// The planar parameters of the URDF: everything but the ball is the pendulum (mass and
/// COM height above the ball centre at zero joint angles), the ball is the cart.
pub fn planar_from_urdf(urdf: &UrdfModel, gravity: f64) -> Result<PlanarBallbot, RobotError> {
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
    /// The parameter file (what the controller and the models read).
    pub params: BallbotParams,
    /// The physics plant's parameters: the file's, the motors' constants scaled by
    /// `scenario.physics`.
    pub physics_params: BallbotParams,
    /// The planar model with the URDF's constants (what the ghost runs).
    pub planar: PlanarBallbot,
    /// The planar model the gain was designed on and its linearisation.
    pub design_model: (PlanarBallbot, Linearization),
    /// The LQ design.
    pub lq: LqrDesign,
    /// The path.
    pub path: PathReference,
}

impl BallbotExperiment {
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
    pub fn physics(&self) -> Result<PhysicsBallbot, RobotError> {
        let s = &self.scenario;
        let mut p = PhysicsBallbot::new(
            self.physics_urdf.clone(),
            self.physics_params.clone(),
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
    pub fn model(&self) -> Result<ModelBallbot, RobotError> {
        let s = &self.scenario;
        let kinematics = OmniKinematics::new(&self.params);
        let (mechanics, drive) = match s.model {
            ModelKind::Drives => {
                let loop_every = speed_loop_steps(&self.params, s.dt);
                let drives = (0..3)
                    .map(|_| Drive::new(&self.params, s.dt * loop_every as f64))
                    .collect();
                (
                    PlanarMechanics::Inertial(inertial_planars(
                        &self.urdf,
                        &self.params,
                        &self.planar,
                    )?),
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
    /// The planar model of the scenario's kind on the physics' body and motors (the
    /// scenario's `physics.*` scales) in the measured state `x`, for replaying a log: the
    /// commanded model driven by the logged `a_ref`, or the model with drives driven by the
    /// logged motor voltages (its speed loops, whose integrators no log records, bypassed;
    /// [`super::voltages::replay_inputs`]).
    pub fn replay_model(&self, x: &DVector<f64>) -> Result<ModelBallbot, RobotError> {
        let s = &self.scenario;
        let planar = planar_from_urdf(&self.physics_urdf, s.gravity)?;
        let kinematics = OmniKinematics::new(&self.params);
        let (mechanics, drive) = match s.model {
            ModelKind::Commanded => (
                ModelBallbot::commanded(match s.mode {
                    ReferenceMode::Model => Planar::Thesis(planar),
                    ReferenceMode::Direct => Planar::Acceleration(AccelerationDriven {
                        length: planar.length,
                        gravity: s.gravity,
                    }),
                }),
                BallDrive::commanded(),
            ),
            ModelKind::Drives => {
                let drives = (0..3)
                    .map(|_| Drive::new(&self.physics_params, s.dt))
                    .collect();
                (
                    PlanarMechanics::Inertial(inertial_planars(
                        &self.physics_urdf,
                        &self.physics_params,
                        &planar,
                    )?),
                    BallDrive::voltages(drives, kinematics.clone(), s.dt),
                )
            }
        };
        Ok(ModelBallbot::at_state(
            mechanics,
            drive,
            kinematics,
            x,
            s.dt,
            self.urdf.clone(),
        ))
    }
    /// The figures of a run: against the path (sampled at the physics' ticks), after the
    /// push, the physics' motor voltages, and the model's lean against the physics'.
    pub fn ballbot_metrics(&self, run: &Run) -> BallbotMetrics {
        let (physics, model) = (run.physics(), run.model());
        let reference: Vec<PathPoint> = physics.t.iter().map(|&t| self.path.sample(t)).collect();
        // The physics' motor telemetry per tick (0 where a drive reported none).
        let voltage = |i: usize| run.signal(Role::Physics, MOTOR_TELEMETRY[i]);
        let motors: Vec<[f64; 3]> = (0..physics.t.len())
            .map(|k| std::array::from_fn(|i| voltage(i).get(k).copied().unwrap_or(0.0)))
            .collect();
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
            .map(|m| m.iter().map(|v| v.abs()).fold(0.0, f64::max))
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
            // NaN when no push happened within the run (the robot's METRIC_NOTES say why).
            push_max_tilt: after_push
                .iter()
                .map(|&k| tilt(&physics.x[k]))
                .reduce(f64::max)
                .unwrap_or(f64::NAN),
            push_excursion: after_push
                .iter()
                .map(|&k| err(&physics.x[k], &reference[k]))
                .reduce(f64::max)
                .unwrap_or(f64::NAN),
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

    /// Runs the scenario without recording: the run and its figures.
    pub fn run_metrics(&self) -> Result<(Run, BallbotMetrics), RobotError> {
        let run = twinlab_lab::runner::run(self, None)?;
        let metrics = self.ballbot_metrics(&run);
        Ok((run, metrics))
    }
}
