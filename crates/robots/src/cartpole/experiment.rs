//! One cart-pole experiment: design, run physics and models in lockstep, record, summarise.

use super::controllers::CascadedPid;
use super::params::params_from_urdf;
use super::plants::{model_link_poses, physics_cartpole, PhysicsCartPole};
use super::scenario::{CartPoleScenario, ControllerKind};
use super::STATE_NAMES;
use crate::metrics::{max_abs_difference, peak_abs, rms_difference, settling_time};
use crate::recording::{PlotSpec, TwinRecording};
use crate::robot::Robot as _;
use crate::twin::{Member, ModelPlant, Role, Saturation, Trajectory, Twin, TwinError, TwinTimings};

/// The role of the analytic nonlinear model.
pub const MODEL: Role = Role::Model("model");
use nalgebra::{DMatrix, DVector, Isometry3, Translation3};
use serde::Serialize;
use std::sync::Arc;
use twinlab_control::{Controller, LqrDesign, LqrKind, StateFeedback};
use twinlab_models::cartpole::{CartPole, CartPoleParams};
use twinlab_models::LinearModel;
use twinlab_record::Recorder;
use twinlab_sim::mjcf::MjcfOptions;
use twinlab_sim::{UrdfModel, WorldOptions};

/// Everything that can stop a cart-pole experiment.
pub type CartPoleError = crate::error::RobotError;

/// A cart-pole experiment, designed and ready to run.
pub struct Experiment {
    /// The scenario.
    pub scenario: CartPoleScenario,
    /// The URDF both plants come from.
    pub urdf: Arc<UrdfModel>,
    /// The physics plant's body: the URDF's, scaled by `scenario.physics`.
    pub physics_urdf: Arc<UrdfModel>,
    /// Parameters the analytic model read from it.
    pub params: CartPoleParams,
    /// The nonlinear analytic model.
    pub model: CartPole,
    /// Its upright linearisation, as a model.
    pub linear: LinearModel,
    /// The LQR design (always computed; used when the controller is LQR).
    pub lqr: LqrDesign,
}

/// Figures of merit of one plant's run.
#[derive(Clone, Debug, Serialize)]
pub struct PlantMetrics {
    /// Largest |F| applied (N).
    pub peak_force: f64,
    /// Fraction of control ticks at the force limit.
    pub saturated_fraction: f64,
    /// Time after which |θ| ≤ 0.01 rad and |p| ≤ 0.01 m for the rest of the run (s);
    /// `null` if never.
    pub settling_time: Option<f64>,
    /// Final state `[p, θ, ṗ, θ̇]`.
    pub final_state: Vec<f64>,
    /// Largest |θ| (rad).
    pub peak_angle: f64,
}

/// The machine-readable summary written next to the recording.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Always `cartpole`.
    pub robot: &'static str,
    /// The scenario that made it.
    pub scenario: CartPoleScenario,
    /// Model parameters read from the URDF.
    pub parameters: ParamsJson,
    /// Upright linearisation `A` (rows).
    pub a: Vec<Vec<f64>>,
    /// Upright linearisation `B` (rows).
    pub b: Vec<Vec<f64>>,
    /// The controller that ran.
    pub controller: ControllerKind,
    /// LQR weights and gain (present when the controller is LQR).
    pub lqr: Option<LqrJson>,
    /// Metrics of the physics plant.
    pub physics: PlantMetrics,
    /// Metrics of the analytic nonlinear model under the same controller.
    pub model: PlantMetrics,
    /// RMS over the run of model − physics, per state component.
    pub rms_model_vs_physics: Vec<f64>,
    /// Largest |model − physics| over the run, per state component.
    pub max_model_vs_physics: Vec<f64>,
    /// Names of the state components.
    pub state_names: Vec<&'static str>,
}

/// Parameters as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct ParamsJson {
    /// Cart mass (kg).
    pub cart_mass: f64,
    /// Pole mass (kg).
    pub pole_mass: f64,
    /// Hinge to pole COM (m).
    pub pivot_to_com: f64,
    /// Pole inertia about its COM around the hinge axis (kg·m²).
    pub pole_inertia: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

/// An LQR design as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct LqrJson {
    /// Continuous or discrete (with period).
    pub kind: LqrKind,
    /// Q (rows).
    pub q: Vec<Vec<f64>>,
    /// R (rows).
    pub r: Vec<Vec<f64>>,
    /// K (rows), `u = −K x`.
    pub k: Vec<Vec<f64>>,
    /// Riccati solution P (rows).
    pub p: Vec<Vec<f64>>,
    /// Closed-loop eigenvalues `[re, im]` (z-plane for discrete designs).
    pub closed_loop_eigenvalues: Vec<[f64; 2]>,
    /// The closed-loop eigenvalues mapped to the s-plane, `ln(z) / T` for a discrete design
    /// (the poles of the sampled loop, as continuous-time rates); equal to the eigenvalues
    /// for a continuous one.
    pub equivalent_continuous_poles: Vec<[f64; 2]>,
    /// `eig(A − B K)` of the continuous model with this gain applied continuously (for a
    /// discrete design this differs from the sampled loop's poles by the hold's effect).
    pub continuous_feedback_poles: Vec<[f64; 2]>,
}

/// The result of a run.
pub struct RunResult {
    /// The Rapier plant.
    pub physics: Trajectory,
    /// The analytic nonlinear model.
    pub model: Trajectory,
    /// The linear model, when asked for.
    pub linear: Option<Trajectory>,
    /// The summary.
    pub summary: Summary,
    /// Wall-clock timings.
    pub timings: TwinTimings,
}

impl crate::robot::RobotRun for RunResult {
    fn plants(&self) -> crate::robot::PlantRuns<'_> {
        let mut plants =
            crate::robot::PlantRuns::physics_and_model(&self.physics, &self.model, self.timings);
        let linear = self.linear.iter().map(|l| (Role::Linear, l));
        plants.trajectories.extend(linear);
        plants
    }
}

/// Rows of a matrix, for JSON.
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn complex_pairs(v: &[nalgebra::Complex<f64>]) -> Vec<[f64; 2]> {
    v.iter().map(|c| [c.re, c.im]).collect()
}

/// The cart-pole's plots.
pub const PLOTS: [PlotSpec; 5] = [
    PlotSpec::state("cart position (m)", "plots/cart_position", 0),
    PlotSpec::state("pole angle (rad)", "plots/pole_angle", 1),
    PlotSpec::state("cart velocity (m/s)", "plots/cart_velocity", 2),
    PlotSpec::state("pole rate (rad/s)", "plots/pole_rate", 3),
    PlotSpec::input("force (N)", "plots/force", 0),
];

impl Experiment {
    /// Validates the scenario, loads the URDF, reads the model's parameters from it and
    /// designs the LQR on the upright linearisation.
    pub fn new(scenario: CartPoleScenario) -> Result<Self, CartPoleError> {
        scenario.validate()?;
        let urdf = Arc::new(UrdfModel::load(&scenario.urdf)?);
        let params = params_from_urdf(&urdf, scenario.gravity)?;
        let scales = &scenario.physics;
        let physics_urdf = if scales.is_nominal() {
            urdf.clone()
        } else {
            let cart =
                urdf.with_link_scaled(super::params::CART_LINK, scales.cart_mass_scale, 1.0)?;
            Arc::new(cart.with_link_scaled(
                super::params::POLE_LINK,
                scales.pole_mass_scale,
                scales.pole_length_scale,
            )?)
        };
        let model = CartPole::new(params)?;
        let (x0, u0) = CartPole::upright();
        let lin = model.linearize(&x0, &u0)?;
        let linear = lin.into_model(&model, &x0, &u0)?;
        let q = DMatrix::from_diagonal(&DVector::from_row_slice(&scenario.lqr.q));
        let r = DMatrix::from_element(1, 1, scenario.lqr.r);
        let lqr = if scenario.lqr.discrete {
            LqrDesign::discrete(&linear.a, &linear.b, &q, &r, scenario.control_period)?
        } else {
            LqrDesign::continuous(&linear.a, &linear.b, &q, &r)?
        };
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

    /// An LQR with the scenario's weights and period on any `(A, B)` (e.g. another
    /// source's linearisation).
    pub fn design_on(
        &self,
        lin: &twinlab_models::Linearization,
    ) -> Result<LqrDesign, CartPoleError> {
        let sc = &self.scenario;
        let q = DMatrix::from_diagonal(&DVector::from_row_slice(&sc.lqr.q));
        let r = DMatrix::from_element(1, 1, sc.lqr.r);
        Ok(if sc.lqr.discrete {
            LqrDesign::discrete(&lin.a, &lin.b, &q, &r, sc.control_period)?
        } else {
            LqrDesign::continuous(&lin.a, &lin.b, &q, &r)?
        })
    }

    /// The initial state of the scenario.
    pub fn initial_state(&self) -> DVector<f64> {
        let i = &self.scenario.initial;
        DVector::from_vec(vec![i.x, i.theta, i.x_dot, i.theta_dot])
    }

    /// A fresh instance of the scenario's controller.
    pub fn controller(&self) -> Box<dyn Controller> {
        match self.scenario.controller {
            ControllerKind::Lqr => Box::new(StateFeedback::regulator(self.lqr.k.clone(), "LQR")),
            ControllerKind::None => Box::new(twinlab_control::ConstantInput(DVector::zeros(1))),
            ControllerKind::Pid => {
                let (outer, inner) = self.scenario.pid.gains(self.scenario.force_limit);
                Box::new(CascadedPid::new(outer, inner, self.scenario.control_period))
            }
        }
    }

    /// The physics options of the scenario.
    pub fn world_options(&self) -> WorldOptions {
        WorldOptions {
            dt: self.scenario.dt,
            substeps: self.scenario.substeps,
            gravity: [0.0, 0.0, -self.scenario.gravity],
            fixed_root: true,
            ..Default::default()
        }
    }

    /// What the MJCF export adds to the URDF: the rail welded to the world, the force
    /// on the cart's slider within the force limit, the scenario's substep and gravity.
    pub fn mjcf_options(&self) -> twinlab_sim::mjcf::MjcfOptions {
        twinlab_sim::mjcf::MjcfOptions {
            timestep: self.scenario.dt / self.scenario.substeps as f64,
            gravity: [0.0, 0.0, -self.scenario.gravity],
            actuators: vec![twinlab_sim::mjcf::MjcfActuator::JointMotor {
                joint: super::params::CART_JOINT.into(),
                limit: self.scenario.force_limit,
            }],
            ..Default::default()
        }
    }

    /// The Rapier plant in the scenario's initial state.
    pub fn physics_plant(&self) -> Result<PhysicsCartPole, CartPoleError> {
        Ok(physics_cartpole(
            self.physics_urdf.clone(),
            self.world_options(),
            &self.initial_state(),
        )?)
    }

    fn model_member<M: twinlab_models::Dynamics + Send + 'static>(
        &self,
        role: Role,
        model: M,
    ) -> Member {
        let urdf = self.urdf.clone();
        let root = Isometry3::from_parts(
            Translation3::new(0.0, self.scenario.ghost_offset, 0.0),
            Default::default(),
        );
        let plant = ModelPlant::new(
            model,
            self.initial_state(),
            self.scenario.dt,
            Box::new(move |x| model_link_poses(&urdf, root, x)),
        );
        Member::new(role, Box::new(plant), self.controller())
    }

    /// One member of the twin: the physics, the nonlinear model or the linear model.
    pub fn member(&self, role: Role) -> Result<Member, CartPoleError> {
        Ok(match role {
            Role::Physics => Member::new(role, Box::new(self.physics_plant()?), self.controller()),
            Role::Model(_) => self.model_member(role, self.model),
            Role::Linear => self.model_member(role, self.linear.clone()),
        })
    }

    /// An environment's rules: the LQR's own weights about upright, and the episode ends
    /// when the pole passes horizontal or the cart reaches the rail's end.
    fn rules(&self) -> crate::env::EpisodeRules {
        use crate::env::Bound;
        let lqr = &self.scenario.lqr;
        crate::env::EpisodeRules {
            q: lqr.q.to_vec(),
            r: vec![lqr.r],
            x_ref: vec![0.0; 4],
            u_ref: vec![0.0],
            bounds: vec![
                Bound {
                    state: 0,
                    limit: self.urdf.travel(super::params::CART_JOINT),
                    reason: "the cart reached the rail's end",
                },
                Bound {
                    state: 1,
                    limit: std::f64::consts::FRAC_PI_2,
                    reason: "the pole fell past horizontal",
                },
            ],
        }
    }

    /// A twin of the given members, in order.
    pub fn twin_of(&self, roles: &[Role]) -> Result<Twin, CartPoleError> {
        let members = roles
            .iter()
            .map(|r| self.member(*r))
            .collect::<Result<_, _>>()?;
        // Far beyond anything a cart on a 10 m rail does: only a blow-up gets there.
        Ok(Twin::new(members, &STATE_NAMES, 1e4))
    }

    /// Runs a twin for the scenario's duration without recording.
    pub fn run_twin(&self, twin: &mut Twin) -> Result<TwinTimings, TwinError> {
        let saturation = Saturation(DVector::from_element(1, self.scenario.force_limit));
        twin.run(
            self.scenario.duration,
            self.scenario.dt,
            self.scenario.physics_steps_per_control(),
            &saturation,
            |_| Ok(()),
        )
    }

    /// Runs physics, nonlinear model and (with `with_linear`) the linear model for the
    /// scenario's duration, recording if a recorder is given.
    pub fn run_plants(
        &self,
        recorder: Option<&Recorder>,
        with_linear: bool,
    ) -> Result<RunResult, CartPoleError> {
        let mut twin = if with_linear {
            self.twin_of(&[Role::Physics, MODEL, Role::Linear])?
        } else {
            self.twin_of(&[Role::Physics, MODEL])?
        };
        let layout = TwinRecording {
            plots: &PLOTS,
            urdf: &self.urdf,
            labels: twin.members.iter().map(|m| m.label.clone()).collect(),
            extra_views: &[],
            follow: None,
        };
        let timing = super::lab::CartPole.timing(self);
        let limits = super::lab::CartPole.input_limits(self);
        let timings = layout.run(&mut twin, timing, limits, recorder, |_, _| Ok(()))?;
        let [physics, model, linear] = twin.into_trajectories();
        let linear = with_linear.then_some(linear);
        let summary = self.summarise(&physics, &model);
        Ok(RunResult {
            physics,
            model,
            linear,
            summary,
            timings,
        })
    }

    fn metrics(&self, t: &Trajectory) -> PlantMetrics {
        let force = t.input(0);
        let limit = self.scenario.force_limit;
        let saturated = force
            .iter()
            .filter(|f| f.abs() >= limit * (1.0 - 1e-12))
            .count();
        PlantMetrics {
            peak_force: peak_abs(&force),
            saturated_fraction: saturated as f64 / force.len().max(1) as f64,
            settling_time: settling_time(&t.t, &[(&t.component(1), 0.01), (&t.component(0), 0.01)]),
            final_state: t
                .x
                .last()
                .map(|x| x.iter().copied().collect())
                .unwrap_or_default(),
            peak_angle: peak_abs(&t.component(1)),
        }
    }

    /// The summary of a finished run.
    pub fn summarise(&self, physics: &Trajectory, model: &Trajectory) -> Summary {
        let lqr = (self.scenario.controller == ControllerKind::Lqr).then(|| LqrJson {
            kind: self.lqr.kind,
            q: rows(&DMatrix::from_diagonal(&DVector::from_row_slice(
                &self.scenario.lqr.q,
            ))),
            r: vec![vec![self.scenario.lqr.r]],
            k: rows(&self.lqr.k),
            p: rows(&self.lqr.p),
            closed_loop_eigenvalues: complex_pairs(&self.lqr.closed_loop_eigenvalues),
            equivalent_continuous_poles: complex_pairs(&self.lqr.continuous_poles()),
            continuous_feedback_poles: complex_pairs(
                &(&self.linear.a - &self.linear.b * &self.lqr.k)
                    .complex_eigenvalues()
                    .iter()
                    .copied()
                    .collect::<Vec<_>>(),
            ),
        });
        let p = &self.params;
        Summary {
            robot: "cartpole",
            scenario: self.scenario.clone(),
            parameters: ParamsJson {
                cart_mass: p.cart_mass,
                pole_mass: p.pole_mass,
                pivot_to_com: p.pivot_to_com,
                pole_inertia: p.pole_inertia,
                gravity: p.gravity,
            },
            a: rows(&self.linear.a),
            b: rows(&self.linear.b),
            controller: self.scenario.controller,
            lqr,
            physics: self.metrics(physics),
            model: self.metrics(model),
            rms_model_vs_physics: (0..4)
                .map(|i| rms_difference(&model.component(i), &physics.component(i)))
                .collect(),
            max_model_vs_physics: (0..4)
                .map(|i| max_abs_difference(&model.component(i), &physics.component(i)))
                .collect(),
            state_names: STATE_NAMES.to_vec(),
        }
    }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.3} s"))
        .unwrap_or_else(|| "not settled".into())
}

/// The summary as Markdown (printed by the example and stored in the recording).
pub fn summary_markdown(s: &Summary) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "# cart-pole: {} from θ0 = {:.3} rad\n\nParameters (from {}): m_cart = {} kg, m_pole = {} kg, l = {} m, I_c = {:.4e} kg·m², g = {} m/s².\n\n",
        match s.controller {
            ControllerKind::Lqr => "LQR",
            ControllerKind::Pid => "cascaded PID",
            ControllerKind::None => "no controller (passive)",
        },
        s.scenario.initial.theta,
        s.scenario.urdf.display(),
        s.parameters.cart_mass,
        s.parameters.pole_mass,
        s.parameters.pivot_to_com,
        s.parameters.pole_inertia,
        s.parameters.gravity
    ));
    if let Some(l) = &s.lqr {
        let k: Vec<String> = l.k[0].iter().map(|v| format!("{v:.3}")).collect();
        let kind = match l.kind {
            LqrKind::Continuous => "continuous, CARE".to_string(),
            LqrKind::Discrete { dt } => format!("discrete at {dt} s, DARE on the ZOH model"),
        };
        out.push_str(&format!(
            "LQR ({kind}): u = −K x, K = [{}]\n\nclosed-loop poles (s-plane, ln z / T of the sampled loop): ",
            k.join(", ")
        ));
        let poles: Vec<String> = l
            .equivalent_continuous_poles
            .iter()
            .map(|[re, im]| format!("{re:.3}{im:+.3}i"))
            .collect();
        out.push_str(&poles.join(", "));
        out.push_str("\n\n");
    }
    out.push_str("| | physics | model |\n|---|---|---|\n");
    out.push_str(&format!(
        "| peak force (N) | {:.3} | {:.3} |\n",
        s.physics.peak_force, s.model.peak_force
    ));
    out.push_str(&format!(
        "| time at force limit | {:.1}% | {:.1}% |\n",
        100.0 * s.physics.saturated_fraction,
        100.0 * s.model.saturated_fraction
    ));
    out.push_str(&format!(
        "| settling time (θ, p within ±0.01) | {} | {} |\n",
        fmt_opt(s.physics.settling_time),
        fmt_opt(s.model.settling_time)
    ));
    out.push_str(&format!(
        "| peak tilt (rad) | {:.4} | {:.4} |\n",
        s.physics.peak_angle, s.model.peak_angle
    ));
    out.push_str("\nmodel − physics over the run:\n\n| state | RMS | max |\n|---|---|---|\n");
    for (i, name) in s.state_names.iter().enumerate() {
        out.push_str(&format!(
            "| {name} | {:.3e} | {:.3e} |\n",
            s.rms_model_vs_physics[i], s.max_model_vs_physics[i]
        ));
    }
    out
}

impl crate::robot::Experiment for Experiment {
    type Scenario = CartPoleScenario;
    type Run = RunResult;

    fn build(scenario: CartPoleScenario) -> Result<Self, CartPoleError> {
        Self::new(scenario)
    }
    /// The physics alone, or physics, nonlinear model and linear model.
    fn twin(&self, models: bool) -> Result<Twin, CartPoleError> {
        match models {
            true => self.twin_of(&[Role::Physics, MODEL, Role::Linear]),
            false => self.twin_of(&[Role::Physics]),
        }
    }
    fn run(&self, recorder: Option<&Recorder>) -> Result<RunResult, CartPoleError> {
        self.run_plants(recorder, true)
    }
    fn episode_rules(&self) -> Option<crate::env::EpisodeRules> {
        Some(self.rules())
    }
    fn drawing(&self) -> Option<Arc<UrdfModel>> {
        Some(self.urdf.clone())
    }
    fn mjcf_export(&self) -> Result<Option<(&UrdfModel, MjcfOptions)>, CartPoleError> {
        Ok(Some((&self.physics_urdf, self.mjcf_options())))
    }
}
