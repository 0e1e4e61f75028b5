//! The ballbot as a [`Robot`].

use super::controller::{design, kinematic_linearization, Design};
use super::experiment::{planar_from_urdf, BallbotExperiment};
use super::generator::{WheelKind, BODY};
use super::params::BallbotParams;
use super::path::PathReference;
use super::plants::STATES;
use super::scenario::{BallbotScenario, RESET_RANGES};
use super::summary::summary;
use super::voltages::VOLTAGE_LEVEL;
use super::{validation, voltages};
use nalgebra::DVector;
use std::sync::Arc;
use twinlab_lab::prelude::*;
use twinlab_lab::recording::log_reference_path;
use twinlab_models::ballbot::PlanarBallbot;
use twinlab_models::linearize::jacobians;
use twinlab_record::{RecordError, Recorder};
use twinlab_sim::UrdfModel;
const UNITS: [&str; 16] = [
    "rad", "rad/s", "m", "m/s", "rad", "rad/s", "m", "m/s", "rad", "rad/s", "rad/s", "rad/s",
    "rad/s", "rad/s", "rad/s", "rad/s",
];

/// Why the push metrics can be NaN.
const NO_PUSH: &str = "NaN: no push happened within the run (push.time < 0, after the run's end, or the run was stopped before it)";

const PLOTS: &[PlotSpec] = &[
    PlotSpec::state("lean towards +x (rad)", "plots/lean_x", 0),
    PlotSpec::state("lean towards +y (rad)", "plots/lean_y", 4),
    PlotSpec::state("ball x (m)", "plots/ball_x", 2).with_reference("ref_x"),
    PlotSpec::state("ball y (m)", "plots/ball_y", 6).with_reference("ref_y"),
    PlotSpec::state("heading (rad)", "plots/yaw", 8),
    PlotSpec::state("wheel 1 speed (rad/s)", "plots/wheel_1", 10).with_reference("wheel_1_ref"),
    PlotSpec::state("wheel 2 speed (rad/s)", "plots/wheel_2", 11).with_reference("wheel_2_ref"),
    PlotSpec::state("wheel 3 speed (rad/s)", "plots/wheel_3", 12).with_reference("wheel_3_ref"),
];

const VIEWS: &[View] = &[
    View {
        title: "motor voltages (V)",
        path: "motors/voltage",
        signals: &["voltage_1", "voltage_2", "voltage_3"],
    },
    View {
        title: "motor currents (A)",
        path: "motors/current",
        signals: &["current_1", "current_2", "current_3"],
    },
];

/// The body's mass and centre-of-mass height, and the motors' torque and back-EMF
/// constants, against the planar model (the model read on the physics' scaled body and
/// motors: the fitted values are the effective ones that make the simplification follow
/// the log). The motor constants need the model with drives (`model = "drives"`,
/// replayed on the logged voltages); the commanded model does not read them. The Rapier
/// ballbot has no replay from a logged state (ball, body, wheels and rollers in contact
/// mid-motion), so nothing is fitted against the physics.
const FIT_KEYS: [FitKey; 4] = [
    FitKey::scale(
        "physics.body_mass_scale",
        0.2,
        5.0,
        &["lean_x", "lean_y", "ball_x", "ball_y"],
        true,
    ),
    FitKey::scale(
        "physics.body_com_scale",
        0.2,
        5.0,
        &["lean_x", "lean_y", "lean_x_rate", "lean_y_rate"],
        true,
    ),
    FitKey::scale(
        "physics.torque_constant_scale",
        0.2,
        5.0,
        &["ball_vx", "ball_vy", "lean_x_rate", "lean_y_rate"],
        true,
    ),
    FitKey::scale(
        "physics.back_emf_scale",
        0.2,
        5.0,
        &["ball_vx", "ball_vy", "lean_x_rate", "lean_y_rate"],
        true,
    ),
];

impl Robot for BallbotExperiment {
    type Scenario = BallbotScenario;
    const NAME: &'static str = "ballbot";
    const DESCRIPTION: &'static str = "ballbot (A. Dach's thesis on a ball-balancing robot): body on a ball, three omniwheels with jointed rollers in Rapier; LQ balance over PID-driven DC motors";
    const STATES: &'static [Signal] = &signals(STATES, UNITS);
    const INPUTS: &'static [Signal] = &[
        Signal::new("wheel_1_ref", "rad/s"),
        Signal::new("wheel_2_ref", "rad/s"),
        Signal::new("wheel_3_ref", "rad/s"),
        Signal::new("a1_ref", "m/s²"),
        Signal::new("a2_ref", "m/s²"),
    ];
    /// Validates, loads and designs.
    fn build(scenario: BallbotScenario) -> RobotResult<Self> {
        scenario.validate()?;
        let s = &scenario;
        let params = BallbotParams::load(&s.params).map_err(RobotError::Config)?;
        let urdf = Arc::new(UrdfModel::load(match s.wheels {
            WheelKind::Rollers => &s.urdf,
            WheelKind::Ideal => &s.ideal_urdf,
        })?);
        let planar = planar_from_urdf(&urdf, s.gravity)?;
        let physics_urdf = if s.physics.body_is_nominal() {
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
        let physics_params =
            params.with_motor_scales(s.physics.torque_constant_scale, s.physics.back_emf_scale);
        Ok(Self {
            scenario,
            urdf,
            physics_urdf,
            physics_params,
            params,
            planar,
            design_model,
            lq,
            path,
        })
    }
    fn timing(&self) -> Timing {
        let s = &self.scenario;
        // The controller runs every physics step (the speed loop) and decimates its
        // balance loop itself.
        Timing::new(s.dt, s.substeps, s.dt, s.record_period, self.duration())
    }
    fn input_limits(&self) -> Vec<f64> {
        // The motors' supply limits the drive inside the plant.
        vec![f64::INFINITY; 5]
    }
    /// The physics under its controller and, with `models`, the model under its own.
    fn twin(&self, models: bool) -> RobotResult<Twin> {
        let model = || Ok(Box::new(self.model()?) as BoxedPlant);
        let controller = || Ok(self.chosen_controller());
        let physics = Box::new(self.physics()?);
        Twin::physics_and_model(physics, model, controller, models, &STATES, 1e3)
    }
    fn summary(&self, run: &Run) -> RobotResult<Summary> {
        summary(self, run)
    }
    fn metrics(&self, run: &Run) -> Vec<(String, f64)> {
        twinlab_lab::named_fields!(self.ballbot_metrics(run) =>
            max_tilt, final_tilt, path_rms_error, push_excursion)
    }
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default()
            .provenance(self)
            .drawing(self)
            .studies(self)
            .environment(self)
            .fitting(self)
            .export(self)
            .generator(self)
    }
}

/// The ideal-omniwheel variant of the generated URDF.
const IDEAL: &str = "ideal";

/// The URDF written from the parameter file ([`super::generator`]); the committed
/// `assets/ballbot.urdf` and `assets/ballbot_ideal.urdf` are its outputs (a test checks it).
impl UrdfGenerator for BallbotExperiment {
    fn default_params(&self) -> std::path::PathBuf {
        "assets/ballbot.toml".into()
    }
    fn default_out(&self, variant: Option<&str>) -> std::path::PathBuf {
        match variant {
            Some(IDEAL) => "assets/ballbot_ideal.urdf".into(),
            _ => "assets/ballbot.urdf".into(),
        }
    }
    fn variants(&self) -> &'static [(&'static str, &'static str)] {
        &[(
            IDEAL,
            "ideal omniwheels: no rollers, their mass in the hubs (for `--set wheels=\"ideal\"`)",
        )]
    }
    fn urdf(&self, params: &std::path::Path, variant: Option<&str>) -> RobotResult<String> {
        let p = BallbotParams::load(params).map_err(RobotError::Config)?;
        match variant {
            None => Ok(super::generator::urdf(&p)),
            Some(IDEAL) => Ok(super::generator::ideal_urdf(&p)),
            Some(other) => Err(RobotError::Config(format!(
                "variant `{other}`: the ballbot's URDF has the default and `{IDEAL}`"
            ))),
        }
    }
}

impl Provenance for BallbotExperiment {
    fn assets(&self) -> Vec<std::path::PathBuf> {
        let s = &self.scenario;
        vec![s.params.clone(), s.urdf.clone(), s.ideal_urdf.clone()]
    }
}

impl Drawing for BallbotExperiment {
    fn plots(&self) -> &'static [PlotSpec] {
        PLOTS
    }
    fn views(&self) -> &'static [View] {
        VIEWS
    }
    fn urdf(&self) -> Option<&Arc<UrdfModel>> {
        Some(&self.urdf)
    }
    /// The path the ball is to follow, on the floor.
    fn draw(&self, rec: &Recorder, _run: &Run) -> Result<(), RecordError> {
        log_reference_path(rec, self.path.duration(), 0.05, |t| {
            let p = self.path.sample(t).position;
            [p[0] as f32, p[1] as f32, 0.002]
        })
    }
}

impl Studies for BallbotExperiment {
    fn linearization_sources(&self) -> &'static [LinearizationSource] {
        &LinearizationSource::ALL
    }
    fn linearize(&self, source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        let (lin, input) = match source {
            LinearizationSource::Analytic => (
                jacobians::<_, 5>(&self.planar, &DVector::zeros(4), &DVector::zeros(1))?,
                "a_ref",
            ),
            LinearizationSource::Seed => (PlanarBallbot::thesis().upright_linearization(), "a_ref"),
            LinearizationSource::Physics => (
                validation::physics_linearization(self, 1e-3)?.physics,
                "torque",
            ),
        };
        let d = (source != LinearizationSource::Physics)
            .then(|| design(&lin, self.scenario.q, self.scenario.r))
            .transpose()?;
        let states = ["theta", "theta_dot", "x", "x_dot"];
        Ok(Some(LinearizationOutput::new(
            source,
            &states,
            &[input],
            &lin,
            d.as_ref(),
        )))
    }
    fn validate(&self, _seed: Option<u64>) -> RobotResult<Option<ReportSection>> {
        validation::report().map(Some)
    }
    fn metric_notes(&self) -> &'static [(&'static str, &'static str)] {
        &[("push_max_tilt", NO_PUSH), ("push_excursion", NO_PUSH)]
    }
    fn bench_description(&self) -> Option<String> {
        let (s, w) = (&self.scenario, &self.params.wheel);
        Some(format!(
            "ballbot, {} rollers per wheel ({} x {}), physics {} Hz, balance {} Hz, speed loop every step, recording off",
            w.rows * w.rollers_per_row, w.rows, w.rollers_per_row,
            (1.0 / s.dt).round(), (1.0 / s.balance_period).round()
        ))
    }
}

impl Environment for BallbotExperiment {
    fn reset_ranges(&self) -> &'static [ResetRange] {
        &RESET_RANGES
    }
    fn action_levels(&self) -> &'static [ActionLevel] {
        &[VOLTAGE_LEVEL]
    }
    /// What the hardware can follow: each wheel-speed reference up to the motor's no-load
    /// speed at the wheel, `V_supply / (k · N)` (32.1 rad/s with the default parameters),
    /// and each commanded ball acceleration up to g (beyond it the body would have to lean
    /// past 45°).
    fn action_limits(&self) -> Option<Vec<f64>> {
        let m = &self.params.motor;
        let wheel = m.supply_voltage / (m.motor_constant * m.gear_ratio);
        let g = self.scenario.gravity;
        Some(vec![wheel, wheel, wheel, g, g])
    }
    fn inner_loop(&self, level: &str, of: LevelPlant) -> RobotResult<Option<InnerLoop>> {
        voltages::inner_loop(self, level, of.role)
    }
    /// An environment's rules: upright and still at the origin, with the LQ's own weights
    /// `q` in each plane (actions are wheel-speed references, not the LQ's input, so they
    /// carry no weight); the episode ends when the body leans 0.5 rad in either plane.
    fn episode_rules(&self) -> Option<EpisodeRules> {
        let q = self.scenario.q;
        let mut weights = vec![0.0; 16];
        weights[..4].copy_from_slice(&q);
        weights[4..8].copy_from_slice(&q);
        let fell = |state| Bound {
            state,
            limit: 0.5,
            reason: "the body fell",
        };
        Some(EpisodeRules {
            q: weights,
            r: vec![0.0; 5],
            x_ref: vec![0.0; 16],
            u_ref: vec![0.0; 5],
            bounds: vec![fell(0), fell(4)],
        })
    }
}

impl Fitting for BallbotExperiment {
    fn fit_keys(&self) -> &'static [FitKey] {
        &FIT_KEYS
    }
    /// The planar model in the logged state on the physics' body and motors (their
    /// `physics.*` scales): the commanded model driven by the logged accelerations, or the
    /// model with drives by the logged motor voltages.
    fn replay_plant(&self, at: ReplayAt<'_>) -> RobotResult<Option<BoxedPlant>> {
        match at.role {
            Role::Model(_) => Ok(Some(Box::new(self.replay_model(at.x)?))),
            _ => Ok(None),
        }
    }
    /// The motor voltages, for the model with drives.
    fn replay_inputs(&self, role: Role) -> Option<twinlab_lab::identify::log::ReplayInputs> {
        match role {
            Role::Model(_) => voltages::replay_inputs(self),
            _ => None,
        }
    }
    /// The planar model predicts the leans, their rates and the ball in each plane; the
    /// heading, the wheel speeds and the body rates it derives or leaves at zero.
    fn replayed_states(&self, role: Role) -> Option<Vec<bool>> {
        let states = (0..STATES.len()).map(|i| role == Role::Physics || i < 8);
        Some(states.collect())
    }
}
