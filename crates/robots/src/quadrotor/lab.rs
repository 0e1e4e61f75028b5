//! The quadrotor as a [`Robot`].

use super::experiment::{QuadRun, QuadrotorExperiment, STATES};
use super::linear::{HOVER_STATES, ROTOR_INPUTS};
use super::validation::report;
use crate::env::{ActionLevel, InnerLoop, ResetRange};
use crate::error::RobotError;
use crate::lab::{LinearizationOutput, LinearizationSource, ReportSection};
use crate::robot::{signals, Robot, Signal, Summary, Timing};
use crate::twin::Role;

pub use super::validation::random_initial_states;

/// The quadrotor robot.
pub struct Quadrotor;

const UNITS: [&str; 14] = [
    "m", "m", "m", "m/s", "m/s", "m/s", "1", "1", "1", "1", "rad/s", "rad/s", "rad/s", "V",
];

impl Robot for Quadrotor {
    type Experiment = QuadrotorExperiment;

    const NAME: &'static str = "quadrotor";
    const DESCRIPTION: &'static str = "quadrotor (Faessler and Fontana, «Theory and Math Behind RPG Quadrotor Control»): the RPG cascade on a Rapier rigid body with motor dynamics, κ(f) and rotor drag";
    const STATES: &'static [Signal] = &signals(STATES, UNITS);
    const INPUTS: &'static [Signal] = &[
        Signal::new("thrust_1", "N"),
        Signal::new("thrust_2", "N"),
        Signal::new("thrust_3", "N"),
        Signal::new("thrust_4", "N"),
    ];
    fn timing(&self, exp: &QuadrotorExperiment) -> Timing {
        let s = &exp.scenario;
        Timing::new(s.dt, 1, s.control_period, s.record_period, exp.duration())
    }
    fn input_limits(&self, exp: &QuadrotorExperiment) -> Vec<f64> {
        vec![exp.config.rotor.thrust_limits[1]; 4]
    }
    fn seeds(&self, exp: &QuadrotorExperiment) -> Vec<(String, u64)> {
        let noisy = exp.scenario.sensor_noise && !exp.config.sensor.is_ideal();
        if noisy {
            vec![("sensor noise".into(), exp.scenario.seed)]
        } else {
            Vec::new()
        }
    }
    fn assets(&self, exp: &QuadrotorExperiment) -> Vec<std::path::PathBuf> {
        vec![exp.scenario.urdf.clone(), exp.scenario.config.clone()]
    }
    const RESET_RANGES: &'static [ResetRange] = &super::experiment::RESET_RANGES;
    const ACTION_LEVELS: &'static [ActionLevel] = &[super::rates::RATE_LEVEL];
    fn inner_loop(
        &self,
        exp: &QuadrotorExperiment,
        level: &str,
        _role: Role,
        plant: Box<dyn crate::twin::Plant>,
    ) -> Result<Option<InnerLoop>, RobotError> {
        super::rates::inner_loop(exp, level, plant)
    }
    fn summary(&self, exp: &QuadrotorExperiment, run: &QuadRun) -> Result<Summary, RobotError> {
        let m = &run.metrics;
        let markdown = format!(
            "# quadrotor: {:?}, drag compensation {}\n\n| quantity | value |\n|---|---|\n| largest reference speed | {:.2} m/s |\n| RMS position error (physics) | {:.4} m |\n| largest position error | {:.4} m |\n| RMS model − physics position | {:.4} m |\n| ticks with yaw given up / thrust shifted / clipped | {} / {} / {} |\n\nreference feasibility (eqs. 67–84): speed ≤ {:.2} m/s, collective thrust {:.2}–{:.2} m/s², roll/pitch rate ≤ {:.2} rad/s: {}\n\nbody-rate LQR gain (from the CARE on eq. 60): {:?}\n",
            exp.scenario.mission, exp.scenario.drag_compensation, m.max_reference_speed, m.rms_position_error, m.max_position_error, m.rms_model_vs_physics,
            m.saturation_counts[0], m.saturation_counts[1], m.saturation_counts[2],
            m.feasibility.max_speed, m.feasibility.thrust_range[0], m.feasibility.thrust_range[1], m.feasibility.max_roll_pitch_rate,
            match m.feasibility.first_violation { None => "feasible".to_string(), Some((t, w)) => format!("infeasible from t = {t:.2} s ({w})") },
            m.body_rate_gain.iter().map(|r| r.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>()).collect::<Vec<_>>()
        );
        let json = serde_json::json!({
            "robot": self.name(),
            "scenario": serde_json::to_value(&exp.scenario)?,
            "mass": exp.body.mass, "inertia": exp.body.inertia,
            "metrics": serde_json::to_value(m)?,
        });
        Ok(Summary { markdown, json })
    }
    fn metrics(&self, _exp: &QuadrotorExperiment, run: &QuadRun) -> Vec<(String, f64)> {
        crate::metrics::named_fields!(run.metrics =>
            rms_position_error, max_position_error, rms_model_vs_physics)
    }
    fn linearize(
        &self,
        exp: &QuadrotorExperiment,
        source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, RobotError> {
        let mixer = exp.mixer();
        let lin = match source {
            LinearizationSource::Analytic => super::linear::analytic(&exp.body, &mixer)?,
            LinearizationSource::Seed => super::linear::closed_form(&exp.body, &mixer),
            LinearizationSource::Physics => {
                super::linear::physics(exp, exp.scenario.dt, 1e-3, 1e-2)?
            }
        };
        Ok(Some(LinearizationOutput::new(
            source,
            &HOVER_STATES,
            &ROTOR_INPUTS,
            &lin,
            None,
        )))
    }
    fn validate(&self) -> Result<ReportSection, RobotError> {
        report(None)
    }
    fn validate_seeded(&self, seed: u64) -> Result<ReportSection, RobotError> {
        report(Some(seed))
    }
    fn bench_description(&self, exp: &QuadrotorExperiment) -> String {
        let s = &exp.scenario;
        format!(
            "quadrotor, physics {} Hz + RPG cascade {} Hz, recording off",
            (1.0 / s.dt).round(),
            (1.0 / s.control_period).round()
        )
    }
}
