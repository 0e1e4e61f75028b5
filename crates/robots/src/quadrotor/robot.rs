//! The quadrotor as a [`Robot`].

use super::controller::hover;
use super::experiment::QuadrotorExperiment;
use super::linear::{HOVER_STATES, ROTOR_INPUTS};
use super::params::{composite_body, QuadrotorConfig};
use super::plants::BASE;
use super::rates::RATE_LEVEL;
use super::scenario::{MissionKind, QuadrotorScenario, RESET_RANGES};
use super::state::STATES;
use super::trajectory::Mission;
use super::validation::report;
use super::{linear, rates};
use nalgebra::Vector3;
use std::sync::Arc;
use twinlab_lab::identify::formats::LogFit;
use twinlab_lab::prelude::*;
use twinlab_lab::recording::log_reference_path;
use twinlab_models::quadrotor::QuadrotorBody;
use twinlab_record::{RecordError, Recorder, Rgba};
use twinlab_sim::UrdfModel;

const PLOTS: &[PlotSpec] = &[
    PlotSpec::state("x (m)", "plots/x", 0).with_reference("ref_x"),
    PlotSpec::state("y (m)", "plots/y", 1).with_reference("ref_y"),
    PlotSpec::state("z (m)", "plots/z", 2).with_reference("ref_z"),
    PlotSpec::input("rotor 1 thrust (N)", "plots/thrust_1", 0),
    PlotSpec::input("rotor 2 thrust (N)", "plots/thrust_2", 1),
    PlotSpec::input("rotor 3 thrust (N)", "plots/thrust_3", 2),
    PlotSpec::input("rotor 4 thrust (N)", "plots/thrust_4", 3),
];

const VIEWS: &[View] = &[
    View {
        title: "attitude: flown and desired (rad)",
        path: "attitude",
        signals: &["roll", "pitch", "yaw", "roll_des", "pitch_des", "yaw_des"],
    },
    View {
        title: "position error (m)",
        path: "error",
        signals: &["position_error"],
    },
    View {
        title: "saturation flags",
        path: "saturation",
        signals: &["yaw_saturated", "thrust_saturated", "clipped"],
    },
];

/// What `identify` fits against the physics: thrust, rotor drag and its thrust term, motor
/// lag, mass and inertia scales, and the command latency.
const FIT_KEYS: [FitKey; 9] = [
    FitKey::scale("physics.thrust_scale", 0.5, 1.5, &["vz", "pz"], false),
    FitKey::scale("physics.drag_scale[0]", 0.0, 5.0, &["vx", "vy"], false),
    FitKey::scale("physics.drag_scale[1]", 0.0, 5.0, &["vx", "vy"], false),
    FitKey::scale("physics.drag_scale[2]", 0.0, 5.0, &["vz"], false),
    FitKey::scale("physics.kh_scale", 0.0, 10.0, &["vz", "pz"], false),
    FitKey::scale(
        "physics.time_constant_scale",
        0.2,
        5.0,
        &["wx", "wy", "vz"],
        false,
    ),
    FitKey::scale("physics.mass_scale", 0.5, 2.0, &["vz", "vx", "vy"], false),
    FitKey::scale(
        "physics.inertia_scale",
        0.25,
        4.0,
        &["wx", "wy", "wz"],
        false,
    ),
    FitKey {
        key: "latency",
        lower: 0.0,
        upper: 0.1,
        unit: "s",
        explains: &["wx", "wy", "vz"],
        in_models: false,
    },
];

impl Robot for QuadrotorExperiment {
    type Scenario = QuadrotorScenario;
    const NAME: &'static str = "quadrotor";
    const DESCRIPTION: &'static str =
        "quadrotor (Faessler and Fontana, «Theory and Math Behind RPG Quadrotor Control»): the \
        RPG cascade on a Rapier rigid body with motor dynamics, κ(f) and rotor drag";
    const STATES: &'static [Signal] = &STATES;
    const INPUTS: &'static [Signal] = &[
        Signal::new("thrust_1", "N"),
        Signal::new("thrust_2", "N"),
        Signal::new("thrust_3", "N"),
        Signal::new("thrust_4", "N"),
    ];
    fn build(scenario: QuadrotorScenario) -> RobotResult<Self> {
        scenario.validate()?;
        let s = &scenario;
        let urdf = Arc::new(UrdfModel::load(&s.urdf)?);
        let config = QuadrotorConfig::load(&s.config).map_err(RobotError::Config)?;
        let (mass, com_body, inertia) = composite_body(&urdf, BASE)?;
        let physics_urdf = if (s.physics.mass_scale, s.physics.inertia_scale) == (1.0, 1.0) {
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
                    .map_err(RobotError::Config)?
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
    fn timing(&self) -> Timing {
        let s = &self.scenario;
        Timing::new(s.dt, 1, s.control_period, s.record_period, self.duration())
    }
    fn input_limits(&self) -> Vec<f64> {
        vec![self.config.rotor.thrust_limits[1]; 4]
    }
    /// The physics under its cascade and, with `models`, the model under its own.
    fn twin(&self, models: bool) -> RobotResult<Twin> {
        let model = || Ok(Box::new(self.model()) as BoxedPlant);
        let physics = Box::new(self.physics()?);
        Twin::physics_and_model(
            physics,
            model,
            || self.controller(),
            models,
            &super::state::STATE_NAMES,
            1e4,
        )
    }
    fn summary(&self, run: &Run) -> RobotResult<Summary> {
        let m = self.flight_metrics(run)?;
        let markdown = format!(
            include_str!("templates/robot_summary.md"),
            self.scenario.mission,
            self.scenario.drag_compensation,
            m.max_reference_speed,
            m.rms_position_error,
            m.max_position_error,
            m.rms_model_vs_physics,
            m.saturation_counts[0],
            m.saturation_counts[1],
            m.saturation_counts[2],
            m.feasibility.max_speed,
            m.feasibility.thrust_range[0],
            m.feasibility.thrust_range[1],
            m.feasibility.max_roll_pitch_rate,
            match m.feasibility.first_violation {
                None => "feasible".to_string(),
                Some((t, w)) => format!("infeasible from t = {t:.2} s ({w})"),
            },
            m.body_rate_gain
                .iter()
                .map(|r| r.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        );
        let json = serde_json::json!({
            "robot": Self::NAME,
            "scenario": serde_json::to_value(&self.scenario)?,
            "mass": self.body.mass, "inertia": self.body.inertia,
            "metrics": serde_json::to_value(&m)?,
        });
        Ok(Summary { markdown, json })
    }
    fn metrics(&self, run: &Run) -> Vec<(String, f64)> {
        match self.flight_metrics(run) {
            Ok(m) => twinlab_lab::named_fields!(m =>
                rms_position_error, max_position_error, rms_model_vs_physics),
            Err(_) => Vec::new(),
        }
    }
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default()
            .provenance(self)
            .drawing(self)
            .studies(self)
            .environment(self)
            .fitting(self)
            .export(self)
    }
}

impl Provenance for QuadrotorExperiment {
    fn assets(&self) -> Vec<std::path::PathBuf> {
        vec![self.scenario.urdf.clone(), self.scenario.config.clone()]
    }
    fn seeds(&self) -> Vec<(String, u64)> {
        let noisy = self.scenario.sensor_noise && !self.config.sensor.is_ideal();
        if noisy {
            vec![("sensor noise".into(), self.scenario.seed)]
        } else {
            Vec::new()
        }
    }
}

impl Drawing for QuadrotorExperiment {
    fn plots(&self) -> &'static [PlotSpec] {
        PLOTS
    }
    fn views(&self) -> &'static [View] {
        VIEWS
    }
    fn follow(&self) -> Option<&'static str> {
        Some("world/physics/base_link")
    }
    fn urdf(&self) -> Option<&Arc<UrdfModel>> {
        Some(&self.urdf)
    }
    /// The mission's path, and the physics' flown path as a trail beside it.
    fn draw(&self, rec: &Recorder, run: &Run) -> Result<(), RecordError> {
        log_reference_path(rec, self.mission.duration(), 0.02, |t| {
            let p = self.mission.sample(t).p;
            [p.x as f32, p.y as f32, p.z as f32]
        })?;
        let every = self.timing().control_ticks_per_record();
        let trail: Vec<[f32; 3]> = run
            .physics()
            .x
            .iter()
            .step_by(every)
            .map(|x| [x[0] as f32, x[1] as f32, x[2] as f32])
            .collect();
        rec.static_path("world/flown_path", &trail, Rgba([0.2, 0.45, 0.9, 1.0]))
    }
}

impl Studies for QuadrotorExperiment {
    fn linearization_sources(&self) -> &'static [LinearizationSource] {
        &LinearizationSource::ALL
    }
    fn linearize(&self, source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        let mixer = self.mixer();
        let lin = match source {
            LinearizationSource::Analytic => linear::analytic(&self.body, &mixer)?,
            LinearizationSource::Seed => linear::closed_form(&self.body, &mixer),
            LinearizationSource::Physics => linear::physics(self, self.scenario.dt, 1e-3, 1e-2)?,
        };
        Ok(Some(LinearizationOutput::new(
            source,
            &HOVER_STATES,
            &ROTOR_INPUTS,
            &lin,
            None,
        )))
    }
    fn validate(&self, seed: Option<u64>) -> RobotResult<Option<ReportSection>> {
        report(seed).map(Some)
    }
    /// The sensor noise's (the scenario key `seed`) and the random initial states'.
    fn report_seeds(&self, seed: Option<u64>) -> Vec<(String, u64)> {
        let sensor = seed.unwrap_or(QuadrotorScenario::default().seed);
        let states = seed.unwrap_or(super::validation::RECOVERY_SEED);
        vec![
            ("sensor noise (the scenario key `seed`)".into(), sensor),
            ("ten random initial states".into(), states),
        ]
    }
    fn bench_description(&self) -> Option<String> {
        let s = &self.scenario;
        Some(format!(
            "quadrotor, physics {} Hz + RPG cascade {} Hz, recording off",
            (1.0 / s.dt).round(),
            (1.0 / s.control_period).round()
        ))
    }
}

impl Environment for QuadrotorExperiment {
    fn reset_ranges(&self) -> &'static [ResetRange] {
        &RESET_RANGES
    }
    fn action_levels(&self) -> &'static [ActionLevel] {
        &[RATE_LEVEL]
    }
    fn inner_loop(&self, level: &str, of: LevelPlant) -> RobotResult<Option<InnerLoop>> {
        rates::inner_loop(self, level, of.plant)
    }
    /// An environment's rules: hold the start of the mission level and still, at the hover
    /// thrust `m g / 4` per rotor (weights 1 on position, 0.1 on velocity, 1 on the
    /// quaternion's vector part, 0.01 on body rates, 0.01 per N² of thrust); the episode
    /// ends 5 m away from that point along any axis.
    fn episode_rules(&self) -> Option<EpisodeRules> {
        let p = self.mission.sample(0.0).p;
        let mut x_ref = vec![0.0; STATES.len()];
        x_ref[..3].copy_from_slice(p.as_slice());
        x_ref[6] = 1.0;
        // x_ref[13], the battery voltage, carries no weight.
        let q = [
            1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.0, 1.0, 1.0, 1.0, 0.01, 0.01, 0.01, 0.0,
        ];
        let bound = |state, axis| Bound {
            state,
            limit: 5.0,
            reason: match axis {
                'x' => "flew 5 m away along x",
                'y' => "flew 5 m away along y",
                _ => "flew 5 m away along z",
            },
        };
        Some(EpisodeRules {
            q: q.to_vec(),
            r: vec![0.01; 4],
            x_ref,
            u_ref: vec![self.body.mass * self.scenario.gravity / 4.0; 4],
            bounds: vec![bound(0, 'x'), bound(1, 'y'), bound(2, 'z')],
        })
    }
}

impl Fitting for QuadrotorExperiment {
    /// A PX4 flight log, by the rotor model's equation error ([`super::flight_log`]).
    fn log_fits(&self) -> Vec<Box<dyn LogFit + '_>> {
        vec![Box::new(super::flight_log::Px4FlightFit {
            experiment: self,
        })]
    }
    fn fit_keys(&self) -> &'static [FitKey] {
        &FIT_KEYS
    }
    /// The Rapier plant from a logged state, its rotors' drive primed with the logged
    /// commands before it.
    fn replay_plant(&self, at: ReplayAt<'_>) -> RobotResult<Option<BoxedPlant>> {
        Ok(match at.role {
            Role::Physics => Some(Box::new(self.physics_from_state(at.x, at.history)?)),
            _ => None,
        })
    }
    /// The latency and ten motor time constants: the drive's state from before has
    /// decayed to e⁻¹⁰ of itself.
    fn replay_warm_up(&self) -> f64 {
        self.scenario.latency + 10.0 * self.physics_config().motor.time_constant
    }
    /// The thrust scale and the drag scales by equation error on the specific force
    /// ([`super::first_guess`]).
    fn first_guess(
        &self,
        log: &twinlab_lab::identify::log::Log,
        fitted: std::ops::Range<usize>,
        keys: &[&str],
    ) -> Vec<(String, f64)> {
        let steps = self.timing().physics_steps_per_control();
        super::first_guess::first_guess(self, &log.slice(fitted), steps, keys)
    }
}
