//! A robot from outside twinlab, in this one file: the acrobot (Drake's parameters, after
//! Spong), written against the lab core's [`Robot`] trait alone and given every lab command
//! through a registry (`cargo run --release --example acrobot [-- validate | linearize |
//! sweep --over initial.shoulder=0.02..0.3 | bench]`): its URDF in Rapier beside the
//! manipulator equation `M q̈ + C q̇ + G = [0, τ]`, generic over the scalar so that automatic
//! differentiation gives its exact upright linearisation, under a discrete LQR designed on it.

use nalgebra::{DVector, Isometry3, Translation3};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;
use twinlab::control::{LqrDesign, StateFeedback};
use twinlab::lab::drawing::joint_poses;
use twinlab::lab::joint_plant::JointSpacePlant;
use twinlab::lab::linearize::physics_jacobians;
use twinlab::lab::metrics::{max_abs_difference, peak_abs};
use twinlab::lab::outputs::rows;
use twinlab::lab::prelude::*;
use twinlab::lab::scenario::{check, check_positive, check_within};
use twinlab::lab::twin::{Member, ModelPlant, Trajectory};
use twinlab::lab::{Column, Figure, Lab, LinearizationSource as Source, Registry};
use twinlab::models::linearize::jacobians;
use twinlab::models::{Dynamics, Linearization, Scalar};
use twinlab::sim::{UrdfModel, WorldOptions};

/// The example's own copy of its URDF, for the default `builtin:acrobot.urdf`.
const URDF: &str = include_str!("../assets/acrobot.urdf");
const JOINTS: [&str; 2] = ["shoulder", "elbow"];
/// The columns of the report's sweep of the initial shoulder angle.
const SWEEP: [&str; 5] =
    ["shoulder0_rad", "model_error", "linear_error", "largest_joint_angle", "physics_recovered"];
const STATES: [Signal; 4] =
    signals(["shoulder", "elbow", "shoulder_rate", "elbow_rate"], ["rad", "rad", "rad/s", "rad/s"]);

/// The acrobot's parameters, read from the URDF.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AcrobotModel {
    /// Link masses (kg).
    pub m: [f64; 2],
    /// Shoulder to elbow (m).
    pub l1: f64,
    /// Joint to each link's COM (m).
    pub lc: [f64; 2],
    /// Each link's inertia about its COM around the joint axis (kg·m²).
    pub ic: [f64; 2],
    /// Gravity (m/s²).
    pub g: f64,
}

impl AcrobotModel {
    /// Reads masses, COM offsets, inertias and the shoulder–elbow distance from `urdf`.
    pub fn from_urdf(urdf: &UrdfModel, g: f64) -> RobotResult<Self> {
        let link = |name| urdf.link(name, "the acrobot needs it");
        let (upper, lower) = (link("upper_link")?, link("lower_link")?);
        let elbow = urdf.joint("elbow", "the acrobot needs it")?;
        Ok(Self {
            m: [upper.inertial.mass.value, lower.inertial.mass.value],
            l1: elbow.origin.xyz[2],
            lc: [upper.inertial.origin.xyz[2], lower.inertial.origin.xyz[2]],
            ic: [upper.inertial.inertia.iyy, lower.inertial.inertia.iyy],
            g,
        })
    }
}

impl Dynamics for AcrobotModel {
    fn state_dim(&self) -> usize {
        4
    }
    fn input_dim(&self) -> usize {
        1
    }
    /// Angles from upright; `M q̈ = [0, τ] − C q̇ − G`, solved by Cramer's rule, with
    /// `I_i = Ic_i + m_i lc_i²` about the joints.
    fn eval<T: Scalar>(&self, x: &[T], u: &[T], dx: &mut [T]) {
        let ([m1, m2], l1, [lc1, lc2], g) = (self.m, self.l1, self.lc, self.g);
        let (i1, i2) = (self.ic[0] + m1 * lc1 * lc1, self.ic[1] + m2 * lc2 * lc2);
        let (q1, q2, w1, w2) = (x[0], x[1], x[2], x[3]);
        let (s1, s2, c2, s12) = (q1.sin(), q2.sin(), q2.cos(), (q1 + q2).sin());
        let h = m2 * l1 * lc2;
        let m11 = c2 * (2.0 * h) + (i1 + i2 + m2 * l1 * l1);
        let m12 = c2 * h + i2;
        let m22 = T::from(i2);
        let bias1 = s2 * w1 * w2 * (-2.0 * h) - s2 * w2 * w2 * h;
        let bias2 = s2 * w1 * w1 * h;
        let grav1 = s1 * (-g * (m1 * lc1 + m2 * l1)) - s12 * (g * m2 * lc2);
        let grav2 = s12 * (-g * m2 * lc2);
        let (r1, r2) = (-bias1 - grav1, u[0] - bias2 - grav2);
        let det = m11 * m22 - m12 * m12;
        dx[0] = w1;
        dx[1] = w2;
        dx[2] = (m22 * r1 - m12 * r2) / det;
        dx[3] = (m11 * r2 - m12 * r1) / det;
    }
}

twinlab::lab::scenario! {
    /// Initial angles (the rates start at zero).
    pub struct Initial {
        /// Shoulder angle from upright (rad).
        pub shoulder: f64 = 0.05,
        /// Elbow angle (rad).
        pub elbow: f64 = 0.0,
    }
}

twinlab::lab::scenario! {
    /// The acrobot's scenario.
    pub struct Scenario {
        /// The URDF (`builtin:acrobot.urdf`: the example's own copy).
        pub urdf: PathBuf = PathBuf::from("builtin:acrobot.urdf"),
        /// Initial state.
        pub initial: Initial = Initial::default(),
        /// Simulated time (s).
        pub duration: f64 = 5.0,
        /// Physics step (s).
        pub dt: f64 = 1e-3,
        /// Solver substeps.
        pub substeps: usize = 4,
        /// LQR period (s).
        pub control_period: f64 = 0.01,
        /// Recording period (s).
        pub record_period: f64 = 0.01,
        /// Elbow torque limit (N·m).
        pub torque_limit: f64 = 50.0,
        /// LQR state weights (diagonal).
        pub q: [f64; 4] = [10.0, 10.0, 1.0, 1.0],
        /// LQR input weight.
        pub r: f64 = 1.0,
        /// Gravity (m/s²).
        pub gravity: f64 = 9.81,
    }
}

/// A prepared acrobot experiment: the robot as the lab sees it.
pub struct Acrobot {
    scenario: Scenario,
    urdf: Arc<UrdfModel>,
    model: AcrobotModel,
    lin: Linearization,
    lqr: LqrDesign,
}

impl Acrobot {
    fn physics(&self, x0: &DVector<f64>) -> RobotResult<JointSpacePlant> {
        let (s, gravity) = (&self.scenario, [0.0, 0.0, -self.scenario.gravity]);
        let options =
            WorldOptions { dt: s.dt, substeps: s.substeps, gravity, ..Default::default() };
        Ok(JointSpacePlant::new(self.urdf.clone(), options, &JOINTS, &["elbow"], x0)?)
    }
    /// The scenario's discrete LQR on any linearisation.
    fn design(s: &Scenario, lin: &Linearization) -> RobotResult<LqrDesign> {
        Ok(LqrDesign::discrete_diagonal(&lin.a, &lin.b, &s.q, &[s.r], s.control_period)?)
    }
    /// A member of the twin: the plant of `role` under its own copy of the LQR.
    fn member(&self, role: Role) -> RobotResult<Member> {
        let s = &self.scenario;
        let x0 = DVector::from_vec(vec![s.initial.shoulder, s.initial.elbow, 0.0, 0.0]);
        let root = Isometry3::from_parts(Translation3::new(0.0, 0.6, 0.0), Default::default());
        let poses = joint_poses(self.urdf.clone(), root, &JOINTS);
        let plant: Box<dyn twinlab::lab::Plant> = match role {
            Role::Physics => Box::new(self.physics(&x0)?),
            Role::Linear => {
                let (x_op, u_op) = (DVector::zeros(4), DVector::zeros(1));
                let linear = self.lin.clone().into_model(&self.model, &x_op, &u_op)?;
                Box::new(ModelPlant::new(linear, x0, s.dt, poses))
            }
            _ => Box::new(ModelPlant::new(self.model, x0, s.dt, poses)),
        };
        Ok(Member::new(role, plant, Box::new(StateFeedback::regulator(self.lqr.k.clone(), "LQR"))))
    }
}

impl Robot for Acrobot {
    type Scenario = Scenario;
    const NAME: &'static str = "acrobot";
    const DESCRIPTION: &'static str = "acrobot (Spong; Drake's parameters): LQR at the upright on a Rapier multibody vs the manipulator equation";
    const STATES: &'static [Signal] = &STATES;
    const INPUTS: &'static [Signal] = &[Signal::new("elbow_torque", "N·m")];
    fn build(s: Scenario) -> RobotResult<Self> {
        twinlab::lab::scenario_timing!(s).check()?;
        check_positive("torque_limit", s.torque_limit, 1e4, "N·m")?;
        check_within("initial.shoulder", s.initial.shoulder, -1.5, 1.5, "rad")?;
        check_within("initial.elbow", s.initial.elbow, -3.0, 3.0, "rad")?;
        check_positive("r", s.r, 1e6, "")?;
        check(s.q.iter().all(|v| *v >= 0.0), "q", format!("{:?}", s.q), "every q >= 0")?;
        check_positive("gravity", s.gravity, 100.0, "m/s²")?;
        let urdf = Arc::new(UrdfModel::load_among(&s.urdf, &[("acrobot.urdf", URDF)])?);
        let model = AcrobotModel::from_urdf(&urdf, s.gravity)?;
        let parameters = [("m1", model.m[0]), ("m2", model.m[1]), ("l1", model.l1)];
        twinlab::models::dynamics::check_positive(&parameters)?;
        let lin = jacobians::<_, 5>(&model, &DVector::zeros(4), &DVector::zeros(1))?;
        let lqr = Self::design(&s, &lin)?;
        Ok(Self { scenario: s, urdf, model, lin, lqr })
    }
    fn timing(&self) -> Timing {
        twinlab::lab::scenario_timing!(self.scenario)
    }
    fn input_limits(&self) -> Vec<f64> {
        vec![self.scenario.torque_limit]
    }
    fn twin(&self, models: bool) -> RobotResult<Twin> {
        let roles = [Role::Physics, Role::Model("model"), Role::Linear];
        Twin::of_roles(&roles, models, |r| self.member(r), &STATES.map(|s| s.name), 1e4)
    }
    fn summary(&self, run: &Run) -> RobotResult<Summary> {
        let (s, k) = (&self.scenario, &self.lqr.k);
        let heading = format!("acrobot: LQR from shoulder {} rad", s.initial.shoulder);
        let gain = format!("K = {:.2} (discrete, {} s)", k.row(0), s.control_period);
        let json = serde_json::json!({ "parameters": self.model, "k": rows(k) });
        Ok(Summary::of_metrics(&heading, &gain, &self.metrics(run), json))
    }
    /// The models' largest joint-angle error against the physics, relative to the largest
    /// joint angle the physics reaches (the LQR swings the elbow far beyond the initial
    /// shoulder angle, and this scale is defined at a zero initial angle too), and the
    /// physics' final distance from upright.
    fn metrics(&self, run: &Run) -> Vec<(String, f64)> {
        let phys = run.physics();
        let joint = |t: &Trajectory, j: usize| t.x.iter().map(|x| x[j]).collect::<Vec<_>>();
        let scale = (0..2).map(|j| peak_abs(&joint(phys, j))).fold(1e-3, f64::max);
        let gap = |o: &Trajectory, j| max_abs_difference(&joint(phys, j), &joint(o, j));
        let error = |o: &Trajectory| (0..2).map(|j| gap(o, j)).fold(0.0, f64::max) / scale;
        let last = phys.x.last().map(|x| x.amax()).unwrap_or(f64::NAN);
        vec![
            ("model_error".into(), error(run.model())),
            ("linear_error".into(), error(run.trajectory(Role::Linear))),
            ("largest_joint_angle".into(), scale),
            ("physics_final_deviation".into(), last),
        ]
    }
    fn capabilities(&self) -> Capabilities<'_> {
        Capabilities::default().provenance(&self.urdf).drawing(&self.urdf).studies(self)
    }
}

impl Studies for Acrobot {
    fn linearization_sources(&self) -> &'static [Source] {
        &[Source::Analytic, Source::Physics]
    }
    fn linearize(&self, source: Source) -> RobotResult<Option<LinearizationOutput>> {
        let (x0, u0) = (DVector::zeros(4), DVector::zeros(1));
        let lin = match source {
            Source::Analytic => self.lin.clone(),
            Source::Physics => physics_jacobians(&self.physics(&x0)?, &x0, &u0, 1e-3, 0.1),
            Source::Seed => return Ok(None),
        };
        let d = Self::design(&self.scenario, &lin)?;
        Ok(Some(linearization::<Self>(source, &lin, Some(&d))))
    }
    /// Where the upright linearisation stops holding: the initial shoulder angle swept
    /// from 0.005 to 0.15 rad under the same LQR and torque limit.
    fn validate(&self, _seed: Option<u64>) -> RobotResult<Option<ReportSection>> {
        let mut points = Vec::new(); // SWEEP's columns
        for a in (1..=30).map(|k| 0.005 * k as f64) {
            let initial = Initial { shoulder: a, ..Initial::default() };
            let e = Acrobot::build(Scenario { initial, ..Scenario::default() })?;
            let m: Vec<f64> = e.metrics(&e.run(None)?).into_iter().map(|(_, v)| v).collect();
            points.push([a, m[0], m[1], m[2], f64::from(u8::from(m[3] < 1e-2))]);
        }
        let beyond = |t: f64| points.iter().find(|p| p[2] > t).map(|p| p[0]);
        let first = |t: f64| beyond(t).map_or("beyond 0.15".into(), |a| format!("{a:.3}"));
        // The unbroken run of recoveries from the smallest angle, and the model's worst error there.
        let recovered: Vec<&[f64; 5]> = points.iter().take_while(|p| p[4] > 0.5).collect();
        let largest = recovered.last().map_or(f64::NAN, |p| p[0]);
        let worst = recovered.iter().map(|p| p[1]).fold(0.0, f64::max);
        let (s, p0) = (Scenario::default(), points[0]);
        let markdown = format!(
            include_str!("templates/acrobot_report.md"),
            duration = s.duration,
            lqr = format!("Q = diag{:?}, R = {}, {} s", s.q, s.r, s.control_period),
            limit = s.torque_limit,
            five = first(0.05),
            ten = first(0.10),
            quarter = first(0.25),
            largest = largest,
            swing = p0[3] / p0[0],
            smallest = 100.0 * p0[1],
            worst = 100.0 * worst,
        );
        let column = |i: usize| Column::of(SWEEP[i], &points, |p| p[i]);
        let series = |i: usize, label: &str| (label.to_string(), column(i).values);
        let title = "acrobot: model error vs initial shoulder angle";
        let series = vec![series(2, "linear model"), series(1, "nonlinear model")];
        let x = ("initial shoulder angle (rad)", column(0).values);
        let figure = Figure::lines("acrobot_error", title, x, "max |Δθ1| / θ1(0)", series);
        let figure = figure.log_y().threshold("10%", 0.1);
        let tables = vec![("acrobot_sweep".into(), (0..5).map(column).collect())];
        Ok(Some(ReportSection { title: "Acrobot".into(), markdown, figures: vec![figure], tables }))
    }
}

/// A registry of the acrobot alone: every lab command, on this robot.
pub fn registry() -> Registry {
    Registry::new().with(Lab::<Acrobot>::boxed())
}

#[allow(dead_code)]
fn main() -> std::process::ExitCode {
    twinlab_cli::robot_main(&registry(), "acrobot")
}
