//! The ballbot on a second engine: the physics plant's motor drivers without Rapier. Every
//! physics step each driver runs its speed PID at the speed loop's period (a whole number
//! of steps) on its wheel's speed, and its DC motor at that speed; the three motor torques
//! are the controls of the export's wheel motors. The scenario's push acts at the body's
//! centre of mass. The state is the physics plant's measured state, from the body's and the
//! ball's poses and velocities and the wheel speeds.

use super::experiment::BallbotExperiment;
use super::generator::{wheel_joint, BALL, BODY};
use super::plants::{measured_state, push_force, speed_loop_steps, Drive};
use nalgebra::DVector;
use twinlab_lab::engine::{EngineCommand, EngineReadings, EngineStage, Wrench, WrenchPoint};
use twinlab_lab::RobotError;

/// The ballbot's stage (module docs).
pub struct BallbotStage {
    drives: Vec<Drive>,
    loop_every: u64,
    steps: u64,
    dt: f64,
    push: Option<(f64, [f64; 2], f64)>,
}

impl BallbotStage {
    /// The stage of the experiment's physics plant, at rest. The physics' encoder (counts
    /// per turn) has no stage yet: the speed loops read the true wheel speeds.
    pub fn new(exp: &BallbotExperiment) -> Result<Self, RobotError> {
        let s = &exp.scenario;
        if exp.params.motor.encoder_cpr > 0.0 {
            return Err(RobotError::Config(format!(
                "motor.encoder_cpr = {}: a second engine runs the speed loops on the true wheel speeds; set it to 0",
                exp.params.motor.encoder_cpr
            )));
        }
        let loop_every = speed_loop_steps(&exp.params, s.dt);
        Ok(Self {
            drives: (0..3)
                .map(|_| Drive::new(&exp.physics_params, s.dt * loop_every as f64))
                .collect(),
            loop_every,
            steps: 0,
            dt: s.dt,
            push: (s.push.time >= 0.0).then_some((s.push.time, s.push.force, s.push.duration)),
        })
    }

    fn wheel_speeds(readings: &EngineReadings) -> [f64; 3] {
        std::array::from_fn(|i| readings.joints.get(i).map_or(f64::NAN, |j| j[1]))
    }
}

impl EngineStage for BallbotStage {
    fn links(&self) -> Vec<String> {
        vec![BODY.into(), BALL.into()]
    }
    fn joints(&self) -> Vec<String> {
        (0..3).map(wheel_joint).collect()
    }
    fn state(&mut self, readings: &EngineReadings) -> DVector<f64> {
        let [Some(body), Some(ball)] = [readings.links.first(), readings.links.get(1)] else {
            return DVector::from_element(super::plants::STATES.len(), f64::NAN);
        };
        measured_state(
            &body.pose,
            &body.angular_velocity,
            &ball.pose,
            &ball.linear_velocity,
            &Self::wheel_speeds(readings),
        )
    }
    fn set_input(&mut self, u: &DVector<f64>) {
        for (d, r) in self.drives.iter_mut().zip(u.iter()) {
            d.reference = if r.is_finite() { *r } else { 0.0 };
        }
    }
    fn step(&mut self, t: f64, readings: &EngineReadings) -> EngineCommand {
        let speeds = Self::wheel_speeds(readings);
        let update = self.steps.is_multiple_of(self.loop_every);
        self.steps += 1;
        let controls = self
            .drives
            .iter_mut()
            .zip(speeds)
            .map(|(d, w)| d.step(w, w, update, self.dt))
            .collect();
        let wrenches = self
            .push
            .map(|push| {
                let f = push_force(push, t);
                Wrench {
                    link: BODY.into(),
                    point: WrenchPoint::LinkCentreOfMass,
                    force: [f[0], f[1], 0.0],
                    torque: [0.0; 3],
                }
            })
            .into_iter()
            .collect();
        EngineCommand { controls, wrenches }
    }
}
