//! The ballbot as a [`Robot`].

use super::controller::{design, kinematic_linearization};
use super::experiment::{BallbotError, BallbotExperiment, BallbotRun, BallbotScenario};
use super::plant::STATES;
use super::validation;
use crate::lab::{rows, Column, LinearizationOutput, LinearizationSource, ReportSection};
use crate::robot::{signals, Robot, Signal, Summary, Timing};
use crate::twin::{Role, Trajectory, Twin, TwinTimings};
use nalgebra::DVector;
use twinlab_models::ballbot::PlanarBallbot;
use twinlab_models::linearize::jacobians;

/// The ballbot robot.
pub struct Ballbot;

fn json_err(e: serde_json::Error) -> BallbotError {
    BallbotError::Config(e.to_string())
}

/// The designs a summary lists: name, model, linearisation, gain.
fn designs(exp: &BallbotExperiment) -> Result<serde_json::Value, BallbotError> {
    let s = &exp.scenario;
    let mut out = serde_json::Map::new();
    for (name, lin) in [
        ("thesis", PlanarBallbot::thesis().upright_linearization()),
        ("urdf", exp.planar.upright_linearization()),
        (
            "kinematic",
            kinematic_linearization(exp.planar.length, s.gravity),
        ),
    ] {
        let d = design(&lin, s.q, s.r)?;
        let poles: Vec<[f64; 2]> = d
            .closed_loop_eigenvalues
            .iter()
            .map(|c| [c.re, c.im])
            .collect();
        out.insert(
            name.into(),
            serde_json::json!({ "a": rows(&lin.a), "b": rows(&lin.b), "k": rows(&d.k), "closed_loop_poles": poles }),
        );
    }
    Ok(serde_json::Value::Object(out))
}

impl Robot for Ballbot {
    type Scenario = BallbotScenario;
    type Experiment = BallbotExperiment;
    type Run = BallbotRun;
    type Error = BallbotError;

    fn name(&self) -> &'static str {
        "ballbot"
    }
    fn describe(&self) -> &'static str {
        "ballbot (A. Dach's thesis on a ball-balancing robot): body on a ball, three omniwheels with jointed rollers in Rapier; LQ balance over PID-driven DC motors"
    }
    fn states(&self) -> &'static [Signal] {
        const UNITS: [&str; 16] = [
            "rad", "rad/s", "m", "m/s", "rad", "rad/s", "m", "m/s", "rad", "rad/s", "rad/s",
            "rad/s", "rad/s", "rad/s", "rad/s", "rad/s",
        ];
        const SIGNALS: [Signal; 16] = signals(STATES, UNITS);
        &SIGNALS
    }
    fn inputs(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::new("wheel_1_ref", "rad/s"),
            Signal::new("wheel_2_ref", "rad/s"),
            Signal::new("wheel_3_ref", "rad/s"),
            Signal::new("a1_ref", "m/s²"),
            Signal::new("a2_ref", "m/s²"),
        ];
        SIGNALS
    }
    fn build(&self, scenario: BallbotScenario) -> Result<BallbotExperiment, BallbotError> {
        BallbotExperiment::new(scenario)
    }
    fn timing(&self, exp: &BallbotExperiment) -> Timing {
        let s = &exp.scenario;
        // The controller runs every physics step (the speed loop) and decimates its
        // balance loop itself.
        Timing {
            dt: s.dt,
            substeps: s.substeps,
            control_period: s.dt,
            record_period: s.record_period,
            duration: exp.duration(),
        }
    }
    fn input_limits(&self, _exp: &BallbotExperiment) -> Vec<f64> {
        // The motors' supply limits the drive inside the plant.
        vec![f64::INFINITY; 5]
    }
    fn assets(&self, exp: &BallbotExperiment) -> Vec<std::path::PathBuf> {
        let s = &exp.scenario;
        vec![s.params.clone(), s.urdf.clone(), s.ideal_urdf.clone()]
    }
    fn physics_twin(&self, exp: &BallbotExperiment) -> Result<Twin, BallbotError> {
        exp.twin(false)
    }
    fn run(
        &self,
        exp: &BallbotExperiment,
        recorder: Option<&twinlab_record::Recorder>,
    ) -> Result<BallbotRun, BallbotError> {
        exp.run(recorder)
    }
    fn trajectories<'a>(&self, run: &'a BallbotRun) -> Vec<(Role, &'a Trajectory)> {
        vec![
            (Role::Physics, &run.physics),
            (Role::Model("model"), &run.model),
        ]
    }
    fn extra_series(&self, run: &BallbotRun) -> Vec<Column> {
        let motors = [
            "voltage_1",
            "voltage_2",
            "voltage_3",
            "current_1",
            "current_2",
            "current_3",
        ];
        let mut out: Vec<Column> = motors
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
    fn timings(&self, run: &BallbotRun) -> TwinTimings {
        run.timings
    }
    fn summary(&self, exp: &BallbotExperiment, run: &BallbotRun) -> Result<Summary, BallbotError> {
        let json = serde_json::json!({
            "robot": self.name(),
            "scenario": serde_json::to_value(&exp.scenario).map_err(json_err)?,
            "planar_parameters": {"body_mass": exp.planar.body_mass, "ball_mass": exp.planar.ball_mass, "length": exp.planar.length},
            "design_in_use": {"a": rows(&exp.design_model.1.a), "b": rows(&exp.design_model.1.b), "k": rows(&exp.lq.k)},
            "designs": designs(exp)?,
            "metrics": serde_json::to_value(&run.metrics).map_err(json_err)?,
        });
        Ok(Summary {
            markdown: super::experiment::summary_markdown(exp, &run.metrics),
            json,
        })
    }
    fn metrics(&self, _exp: &BallbotExperiment, run: &BallbotRun) -> Vec<(String, f64)> {
        let m = &run.metrics;
        vec![
            ("max_tilt".into(), m.max_tilt),
            ("final_tilt".into(), m.final_tilt),
            ("path_rms_error".into(), m.path_rms_error),
            ("push_excursion".into(), m.push_excursion),
        ]
    }
    fn linearize(
        &self,
        exp: &BallbotExperiment,
        source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, BallbotError> {
        let (lin, input) = match source {
            LinearizationSource::Analytic => (
                jacobians::<_, 5>(&exp.planar, &DVector::zeros(4), &DVector::zeros(1))?,
                "a_ref",
            ),
            LinearizationSource::Seed => (PlanarBallbot::thesis().upright_linearization(), "a_ref"),
            LinearizationSource::Physics => (
                validation::physics_linearization(exp, 1e-3)?.physics,
                "torque",
            ),
        };
        let d = (source != LinearizationSource::Physics)
            .then(|| design(&lin, exp.scenario.q, exp.scenario.r))
            .transpose()?;
        Ok(Some(LinearizationOutput {
            source: source.name(),
            states: ["theta", "theta_dot", "x", "x_dot"]
                .map(String::from)
                .to_vec(),
            inputs: vec![input.into()],
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: d.as_ref().map(|d| rows(&d.k)),
            closed_loop_poles: d.map(|d| {
                d.closed_loop_eigenvalues
                    .iter()
                    .map(|c| [c.re, c.im])
                    .collect()
            }),
        }))
    }
    fn validate(&self) -> Result<ReportSection, BallbotError> {
        validation::report()
    }
    fn bench_description(&self, exp: &BallbotExperiment) -> String {
        let (s, w) = (&exp.scenario, &exp.params.wheel);
        format!(
            "ballbot, {} rollers per wheel ({} x {}), physics {} Hz, balance {} Hz, speed loop every step, recording off",
            w.rows * w.rollers_per_row, w.rows, w.rollers_per_row,
            (1.0 / s.dt).round(), (1.0 / s.balance_period).round()
        )
    }
}
