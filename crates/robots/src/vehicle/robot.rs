//! The vehicle as a [`Robot`].

use super::experiment::{VehicleExperiment, STATES};
use super::plants::{geometry, PhysicsVehicle, CHASSIS};
use super::scenario::VehicleScenario;
use super::validation::report;
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion};
use std::sync::Arc;
use twinlab_lab::prelude::*;
use twinlab_lab::scenario::check;
use twinlab_lab::twin::ModelPlant;
use twinlab_models::linearize::finite_difference_jacobians;
use twinlab_models::vehicle::KinematicBicycle;
use twinlab_sim::kinematics::forward_kinematics;
use twinlab_sim::UrdfModel;

/// The recording's plots: the pose and the two commands.
const PLOTS: &[PlotSpec] = &[
    PlotSpec::state("x (m)", "plots/x", 0),
    PlotSpec::state("y (m)", "plots/y", 1),
    PlotSpec::state("heading (rad)", "plots/heading", 2),
    PlotSpec::input("speed command (m/s)", "plots/speed_command", 0),
    PlotSpec::input("steering command (rad)", "plots/steer_command", 1),
];

/// The tyres' friction and the chassis's mass: the physics' only (the kinematic model has
/// neither).
const FIT_KEYS: [FitKey; 2] = [
    FitKey::scale("friction", 0.1, 3.0, &["x", "y", "heading"], false),
    FitKey::scale(
        "physics.chassis_mass_scale",
        0.2,
        5.0,
        &["x", "y", "heading"],
        false,
    ),
];

impl Robot for VehicleExperiment {
    type Scenario = VehicleScenario;
    const NAME: &'static str = "vehicle";
    const DESCRIPTION: &'static str = "vehicle (course notes «Dynamical systems in robotics», §5.3): a Rapier car with tyre friction vs the kinematic bicycle model";
    const STATES: &'static [Signal] = &STATES;
    const INPUTS: &'static [Signal] = &[Signal::new("speed", "m/s"), Signal::new("steer", "rad")];
    /// Validates, loads the URDF and reads the geometry from it.
    fn build(scenario: VehicleScenario) -> RobotResult<Self> {
        scenario.validate()?;
        let m = scenario.physics.chassis_mass_scale;
        check(
            m.is_finite() && (0.1..=10.0).contains(&m),
            "physics.chassis_mass_scale",
            m,
            "a factor from 0.1 to 10",
        )?;
        let nominal = UrdfModel::load(&scenario.urdf)?;
        let urdf = Arc::new(if m == 1.0 {
            nominal
        } else {
            nominal.with_link_scaled(CHASSIS, m, 1.0)?
        });
        let geometry = geometry(&urdf)?;
        let model = KinematicBicycle::new(geometry.wheelbase, geometry.max_steer)?;
        check(
            scenario.steer.abs() <= geometry.max_steer,
            "steer",
            scenario.steer,
            "|steer| <= the URDF's steering limit",
        )?;
        Ok(Self {
            scenario,
            urdf,
            geometry,
            model,
        })
    }
    fn timing(&self) -> Timing {
        twinlab_lab::scenario_timing!(self.scenario)
    }
    fn input_limits(&self) -> Vec<f64> {
        vec![self.scenario.max_speed, self.geometry.max_steer]
    }
    /// The Rapier car and, with `models`, the kinematic model, same commands.
    fn twin(&self, models: bool) -> RobotResult<Twin> {
        let physics = PhysicsVehicle::new(self.urdf.clone(), &self.scenario, self.geometry)?;
        let urdf = self.urdf.clone();
        let z = self.geometry.wheel_radius;
        let model = ModelPlant::new(
            self.model,
            DVector::zeros(3),
            self.scenario.dt,
            Box::new(move |x| {
                let root = Isometry3::from_parts(
                    Translation3::new(x[0], x[1], z),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, x[2]),
                );
                forward_kinematics(&urdf, root, |_| None)
            }),
        );
        let model = || Ok(Box::new(model) as BoxedPlant);
        let controller = || Ok(self.command());
        let names = ["x", "y", "heading"];
        Twin::physics_and_model(Box::new(physics), model, controller, models, &names, 1e4)
    }
    fn summary(&self, run: &Run) -> RobotResult<Summary> {
        let m = self.steady_metrics(run);
        let s = &self.scenario;
        let markdown = format!(
            include_str!("templates/robot_summary.md"),
            s.speed,
            s.steer,
            s.friction,
            self.geometry.wheelbase,
            s.urdf.display(),
            m.physics_curvature,
            m.model_curvature,
            m.physics_speed,
            s.speed,
            m.lateral_acceleration,
            m.predicted_lateral_acceleration,
            100.0 * m.curvature_error,
            m.max_path_error,
            m.distance
        );
        let json = serde_json::json!({
            "robot": Self::NAME,
            "scenario": serde_json::to_value(s)?,
            "wheelbase": self.geometry.wheelbase,
            "max_steer": self.geometry.max_steer,
            "metrics": serde_json::to_value(&m)?,
        });
        Ok(Summary { markdown, json })
    }
    fn metrics(&self, run: &Run) -> Vec<(String, f64)> {
        twinlab_lab::named_fields!(self.steady_metrics(run) =>
            curvature_error, physics_curvature, model_curvature, physics_speed,
            predicted_lateral_acceleration, lateral_acceleration, max_path_error)
    }
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default()
            .provenance(self)
            .drawing(self)
            .studies(self)
            .fitting(self)
            .export(self)
    }
}

impl Provenance for VehicleExperiment {
    fn assets(&self) -> Vec<std::path::PathBuf> {
        vec![self.scenario.urdf.clone()]
    }
}

impl Drawing for VehicleExperiment {
    fn plots(&self) -> &'static [PlotSpec] {
        PLOTS
    }
    fn follow(&self) -> Option<&'static str> {
        Some("world/physics/chassis")
    }
    fn urdf(&self) -> Option<&Arc<UrdfModel>> {
        Some(&self.urdf)
    }
}

impl Studies for VehicleExperiment {
    fn linearization_sources(&self) -> &'static [LinearizationSource] {
        &[LinearizationSource::Analytic, LinearizationSource::Seed]
    }
    fn linearize(&self, source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        // The pose has no equilibrium under motion: there is no physics source.
        if source == LinearizationSource::Physics {
            return Ok(None);
        }
        // Along the straight-line motion x = 0, u = (v, 0).
        let x0 = DVector::zeros(3);
        let u0 = DVector::from_vec(vec![self.scenario.speed, 0.0]);
        let lin = finite_difference_jacobians(&self.model, &x0, &u0, 1e-6)?;
        Ok(Some(linearization::<Self>(source, &lin, None)))
    }
    fn validate(&self, _seed: Option<u64>) -> RobotResult<Option<ReportSection>> {
        report().map(Some)
    }
}

impl Fitting for VehicleExperiment {
    fn fit_keys(&self) -> &'static [FitKey] {
        &FIT_KEYS
    }
    /// The Rapier car at rest on pose `x` (its start, settling onto its tyres as a run's
    /// does; only from the log's start, [`Robot::replay_start`]).
    fn replay_plant(&self, at: ReplayAt<'_>) -> RobotResult<Option<BoxedPlant>> {
        match at.role {
            Role::Physics => {
                if !at.history.is_empty() {
                    return Err(RobotError::Config(format!(
                        "the vehicle's physics replays only from rest at the log's start, not after {} logged commands",
                        at.history.len()
                    )));
                }
                let mut car =
                    PhysicsVehicle::new(self.urdf.clone(), &self.scenario, self.geometry)?;
                car.place_at_rest(at.x[0], at.x[1], at.x[2]);
                Ok(Some(Box::new(car)))
            }
            _ => Ok(None),
        }
    }
    /// The car's physics from rest at the log's start only: its tyres' contact depths and
    /// its wheels' spin are engine state no log holds, and a car placed on a logged pose
    /// mid-run drifts from the logged one by a millimetre within a second.
    fn replay_start(&self, role: Role) -> ReplayStart {
        match role {
            Role::Physics => ReplayStart::Rest {
                still_input: 0,
                why: "the vehicle's physics replays from rest at the log's start (its tyres' \
                    contact depths and wheel spin are in no log), so a vehicle log must start \
                    with the car standing, speed command 0",
            },
            _ => ReplayStart::AnyLoggedState,
        }
    }
}
