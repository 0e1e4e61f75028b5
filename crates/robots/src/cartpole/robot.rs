//! The cart-pole as a [`Robot`]: what the lab needs to run, sweep, linearise, validate and
//! bench it.

use super::experiment::{design, CartPoleExperiment, MODEL, STATES};
use super::params::{params_from_urdf, CART_JOINT, CART_LINK, POLE_LINK};
use super::scenario::{CartPoleScenario, RESET_RANGES};
use super::summary::{summarise, summary_markdown};
use super::sweeps::{evaluate, SweepSettings};
use super::validation::{physics_linearization, report, seed_linearization};
use std::sync::Arc;
use twinlab_lab::prelude::*;
use twinlab_models::cartpole::CartPole;
use twinlab_models::Linearization;
use twinlab_sim::UrdfModel;

/// The keys `identify` fits: the physics' pole and cart (the models read the first three),
/// and the joints' damping, which only the physics has.
const FIT_KEYS: [FitKey; 5] = [
    FitKey::scale(
        "physics.pole_mass_scale",
        0.2,
        5.0,
        &["pole_angle", "cart_position"],
        true,
    ),
    FitKey::scale("physics.pole_length_scale", 0.3, 3.0, &["pole_angle"], true),
    FitKey::scale(
        "physics.cart_mass_scale",
        0.2,
        5.0,
        &["cart_position"],
        true,
    ),
    FitKey {
        key: "physics.cart_damping",
        lower: 0.0,
        upper: 20.0,
        unit: "N·s/m",
        explains: &["cart_velocity"],
        in_models: false,
    },
    FitKey {
        key: "physics.pole_damping",
        lower: 0.0,
        upper: 1.0,
        unit: "N·m·s/rad",
        explains: &["pole_rate"],
        in_models: false,
    },
];

/// Why a model's error is NaN at a point.
const DIVERGED_BEFORE_HORIZON: &str = "NaN: the model diverged (a state beyond 10^4) before the end of the comparison window, so its prediction error has no finite value";

impl Robot for CartPoleExperiment {
    type Scenario = CartPoleScenario;
    const NAME: &'static str = "cartpole";
    const DESCRIPTION: &'static str = "cart-pole (course notes «Dynamical systems in robotics», §5.2): LQR or cascaded PID on a Rapier multibody vs the nonlinear and linear models";
    const STATES: &'static [Signal] = &STATES;
    const INPUTS: &'static [Signal] = &[Signal::new("force", "N")];
    /// Validates the scenario, loads the URDF, reads the model's parameters from it and
    /// designs the LQR on the upright linearisation.
    fn build(scenario: CartPoleScenario) -> RobotResult<Self> {
        scenario.validate()?;
        let urdf = Arc::new(UrdfModel::load(&scenario.urdf)?);
        let params = params_from_urdf(&urdf, scenario.gravity)?;
        let scales = &scenario.physics;
        let physics_urdf = if scales.is_nominal() {
            urdf.clone()
        } else {
            let cart = urdf.with_link_scaled(CART_LINK, scales.cart_mass_scale, 1.0)?;
            Arc::new(cart.with_link_scaled(
                POLE_LINK,
                scales.pole_mass_scale,
                scales.pole_length_scale,
            )?)
        };
        let model = CartPole::new(params)?;
        let (x0, u0) = CartPole::upright();
        let lin = model.linearize(&x0, &u0)?;
        let lqr = design(&scenario, &lin)?;
        let linear = lin.into_model(&model, &x0, &u0)?;
        Ok(Self {
            scenario,
            urdf,
            physics_urdf,
            params,
            model,
            linear,
            lqr,
        })
    }
    fn timing(&self) -> Timing {
        CartPoleExperiment::timing(self)
    }
    fn input_limits(&self) -> Vec<f64> {
        vec![self.scenario.force_limit]
    }
    /// The physics alone, or physics, nonlinear model and linear model.
    fn twin(&self, models: bool) -> RobotResult<Twin> {
        match models {
            true => self.twin_of(&[Role::Physics, MODEL, Role::Linear]),
            false => self.twin_of(&[Role::Physics]),
        }
    }
    fn summary(&self, run: &Run) -> RobotResult<Summary> {
        let s = summarise(self, run.physics(), run.model());
        Ok(Summary {
            markdown: summary_markdown(&s),
            json: serde_json::to_value(&s)?,
        })
    }
    /// None of a single run: the sweep's metrics need each plant run on its own
    /// ([`Robot::evaluate`]).
    fn metrics(&self, _run: &Run) -> Vec<(String, f64)> {
        Vec::new()
    }
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default()
            .provenance(&self.urdf)
            .drawing(&self.urdf)
            .studies(self)
            .environment(self)
            .fitting(self)
            .export(self)
    }
}

impl Studies for CartPoleExperiment {
    fn linearization_sources(&self) -> &'static [LinearizationSource] {
        &LinearizationSource::ALL
    }
    fn linearize(&self, source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        let lin = match source {
            LinearizationSource::Analytic => Linearization {
                a: self.linear.a.clone(),
                b: self.linear.b.clone(),
            },
            LinearizationSource::Seed => seed_linearization(self),
            LinearizationSource::Physics => physics_linearization(self)?,
        };
        let d = self.design_on(&lin)?;
        Ok(Some(linearization::<Self>(source, &lin, Some(&d))))
    }
    fn validate(&self, _seed: Option<u64>) -> RobotResult<Option<ReportSection>> {
        report().map(Some)
    }
    /// The sweep's metrics: each plant run on its own (a model diverging does not stop
    /// the physics), the models' errors over the first 3 s and the recovery verdicts.
    fn evaluate(&self) -> RobotResult<Option<Vec<(String, f64)>>> {
        let sc = &self.scenario;
        let s = SweepSettings {
            recovery_time: sc.duration,
            horizon: sc.duration.min(3.0),
            ..Default::default()
        };
        Ok(Some(evaluate(sc, &s)?.metrics()))
    }
    fn metric_notes(&self) -> &'static [(&'static str, &'static str)] {
        &[
            ("linear_error", DIVERGED_BEFORE_HORIZON),
            ("model_error", DIVERGED_BEFORE_HORIZON),
        ]
    }
}

impl Environment for CartPoleExperiment {
    fn reset_ranges(&self) -> &'static [ResetRange] {
        &RESET_RANGES
    }
    /// An environment's rules: the LQR's own weights about upright, and the episode ends
    /// when the pole passes horizontal or the cart reaches the rail's end.
    fn episode_rules(&self) -> Option<EpisodeRules> {
        let lqr = &self.scenario.lqr;
        Some(EpisodeRules {
            q: lqr.q.to_vec(),
            r: vec![lqr.r],
            x_ref: vec![0.0; 4],
            u_ref: vec![0.0],
            bounds: vec![
                Bound {
                    state: 0,
                    limit: self.urdf.travel(CART_JOINT),
                    reason: "the cart reached the rail's end",
                },
                Bound {
                    state: 1,
                    limit: std::f64::consts::FRAC_PI_2,
                    reason: "the pole fell past horizontal",
                },
            ],
        })
    }
}

impl Fitting for CartPoleExperiment {
    fn fit_keys(&self) -> &'static [FitKey] {
        &FIT_KEYS
    }
    /// The Rapier plant, or the nonlinear model on the physics' own body (so that the
    /// `physics.*` scales are the model's effective parameters), started from `x`.
    fn replay_plant(&self, at: ReplayAt<'_>) -> RobotResult<Option<BoxedPlant>> {
        Ok(match at.role {
            Role::Physics => Some(Box::new(self.physics_plant_at(at.x)?)),
            Role::Model(_) => {
                let params = params_from_urdf(&self.physics_urdf, self.scenario.gravity)?;
                let plant = twinlab_lab::twin::ModelPlant::new(
                    CartPole::new(params)?,
                    at.x.clone(),
                    self.scenario.dt,
                    Box::new(|_| Vec::new()),
                );
                Some(Box::new(plant))
            }
            _ => None,
        })
    }
}
