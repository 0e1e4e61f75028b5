//! One quadrotor experiment, prepared: the URDF and its sidecar loaded, the composite body,
//! the mission; its plants and cascade, and the figures of a run.

use super::controller::{Cascade, CascadeGains};
use super::model::{hovering, ModelQuadrotor, QuadrotorModel};
use super::params::QuadrotorConfig;
use super::plants::PhysicsQuadrotor;
use super::scenario::{QuadController, QuadrotorScenario};
use super::state::quat;
use super::trajectory::Mission;
use nalgebra::{DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;
use std::sync::Arc;
use twinlab_control::rpg::mixer::MixerConfig;
use twinlab_lab::metrics::largest;
use twinlab_lab::twin::Role;
use twinlab_lab::{RobotError, Run};
use twinlab_models::quadrotor::QuadrotorBody;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::UrdfModel;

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

impl QuadrotorExperiment {
    /// The export's yaw gear (N·m per N): the slope dτ/df of the rotors' yaw torque at the
    /// hover thrust `m g / 4` ([`QuadrotorExperiment::mjcf_options`]).
    pub fn yaw_gear(&self) -> f64 {
        self.config
            .rotor_model()
            .torque_slope(self.body.mass * self.scenario.gravity / 4.0)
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
    pub fn cascade(&self) -> Result<Cascade, RobotError> {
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
        .map_err(|e| RobotError::Config(format!("body-rate LQR: {e}")))?;
        c.battery = s.battery_compensation.then(|| self.config.battery.clone());
        if s.latency > 0.0 && s.latency_compensation {
            c.predictor = Some(super::controller::Predictor::new(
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
    pub fn physics(&self) -> Result<PhysicsQuadrotor, RobotError> {
        let (pose, _) = self.start();
        let i = &self.scenario.initial;
        self.physics_at(pose, i.velocity, i.body_rates)
    }

    /// The configuration the physics plant flies: the scenario's `physics.drag_scale`,
    /// `physics.kh_scale` and `physics.time_constant_scale` on the configuration's values (the cascade and the
    /// model keep the configuration's).
    pub fn physics_config(&self) -> QuadrotorConfig {
        let mut c = self.config.clone();
        let p = &self.scenario.physics;
        for (d, s) in c.drag.d.iter_mut().zip(p.drag_scale) {
            *d *= s;
        }
        c.motor.time_constant *= p.time_constant_scale;
        c.drag.kh *= p.kh_scale;
        c
    }

    /// The Rapier plant with the body at `pose` (link frame), moving at `linvel` (world)
    /// and turning at `body_rates`.
    pub fn physics_at(
        &self,
        pose: Isometry3<f64>,
        linvel: [f64; 3],
        body_rates: [f64; 3],
    ) -> Result<PhysicsQuadrotor, RobotError> {
        Ok(PhysicsQuadrotor::new(
            self.physics_urdf.clone(),
            &self.physics_config(),
            self.scenario.dt,
            self.scenario.gravity,
            pose,
            linvel,
            body_rates,
        )?
        .with_latency(self.scenario.latency)
        .with_thrust_scale(self.scenario.physics.thrust_scale))
    }

    /// The Rapier plant in state `x` ([`super::state::STATES`]), its rotors' drive primed
    /// with the thrust commands `history` (one per control period, oldest first): the last
    /// ones covering the latency and 30 motor time constants (what the drive held before
    /// them has decayed to e⁻³⁰ by then; a shorter history primes it from hover).
    pub fn physics_from_state(
        &self,
        x: &DVector<f64>,
        history: &[DVector<f64>],
    ) -> Result<PhysicsQuadrotor, RobotError> {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            x[6], x[7], x[8], x[9],
        ));
        let (_, com_body, _) =
            super::params::composite_body(&self.physics_urdf, super::plants::BASE)?;
        let base = Vector3::new(x[0], x[1], x[2]) - q * com_body;
        let pose = Isometry3::from_parts(Translation3::from(base), q);
        let mut plant = self.physics_at(pose, [x[3], x[4], x[5]], [x[10], x[11], x[12]])?;
        let s = &self.scenario;
        let tau = self.physics_config().motor.time_constant;
        let keep =
            (((s.latency + 30.0 * tau) / s.control_period).ceil() as usize + 1).min(history.len());
        let commands: Vec<[f64; 4]> = history[history.len() - keep..]
            .iter()
            .map(|u| [u[0], u[1], u[2], u[3]])
            .collect();
        let steps = (s.control_period / s.dt).round() as usize;
        plant.prime(&commands, steps, x[13]);
        Ok(plant)
    }

    /// The analytic model at the start.
    pub fn model(&self) -> ModelQuadrotor {
        let (_, x0) = self.start();
        let urdf = self.urdf.clone();
        let dy = self.scenario.ghost_offset;
        let com = self.com_body;
        hovering(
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
    pub fn controller(&self) -> Result<Box<dyn twinlab_control::Controller>, RobotError> {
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

    /// The figures of a run: tracking against the mission (sampled at the physics' ticks),
    /// model against physics, saturation counts from the physics' cascade, feasibility.
    pub fn flight_metrics(&self, run: &Run) -> Result<QuadMetrics, RobotError> {
        let (physics, model) = (run.physics(), run.model());
        let reference: Vec<Vector3<f64>> = physics
            .t
            .iter()
            .map(|&t| self.mission.sample(t).p)
            .collect();
        let mut sat = [0usize; 3];
        for (k, name) in ["yaw_saturated", "thrust_saturated", "clipped"]
            .iter()
            .enumerate()
        {
            sat[k] = run
                .signal(Role::Physics, name)
                .iter()
                .filter(|v| **v > 0.5)
                .count();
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
        // An empty series (a run without the model) has no RMS: NaN, not 0.
        let rms = |v: &[f64]| {
            if v.is_empty() {
                return f64::NAN;
            }
            (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
        };
        let k = self.cascade()?.body_rate().k;
        Ok(QuadMetrics {
            rms_position_error: rms(&err),
            max_position_error: largest(err.iter().copied()),
            rms_model_vs_physics: rms(&mvp),
            saturation_counts: sat,
            max_reference_speed: self.mission.max_speed(),
            body_rate_gain: k.row_iter().map(|r| r.iter().copied().collect()).collect(),
            feasibility: self.feasibility(),
        })
    }

    /// RMS altitude error of a run against the mission over its second half (m).
    pub fn late_altitude_rms(&self, run: &Run) -> f64 {
        let physics = run.physics();
        let n = physics.x.len();
        let e: Vec<f64> = physics.x[n / 2..n]
            .iter()
            .zip(&physics.t[n / 2..n])
            .map(|(x, &t)| x[2] - self.mission.sample(t).p.z)
            .collect();
        (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt()
    }

    /// Runs the scenario without recording: the run and its figures.
    pub fn run_metrics(&self) -> Result<(Run, QuadMetrics), RobotError> {
        let run = twinlab_lab::runner::run(self, None)?;
        let metrics = self.flight_metrics(&run)?;
        Ok((run, metrics))
    }
}
