//! A robot from outside twinlab, in this one file: the acrobot (Drake's parameters, after
//! Spong) written against the lab core's [`Robot`] trait alone and given every lab command
//! through a registry. `cargo run --release --example acrobot [-- validate | linearize |
//! sweep --over initial.shoulder=0.02..0.3 | bench]`.
//!
//! `assets/acrobot.urdf` in Rapier (a passive shoulder, a driven elbow) beside the
//! manipulator equation `M q̈ + C q̇ + G = [0, τ]` with the URDF's parameters, generic over the
//! scalar so that automatic differentiation gives its exact upright linearisation; a
//! discrete LQR designed on it balances the physics, the model and the linear model.

use nalgebra::{DMatrix, DVector, Isometry3, Translation3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use twinlab::control::{LqrDesign, StateFeedback};
use twinlab::lab::joint_plant::JointSpacePlant;
use twinlab::lab::linearize::physics_jacobians;
use twinlab::lab::outputs::rows;
use twinlab::lab::prelude::*;
use twinlab::lab::scenario::{check, check_positive, check_within};
use twinlab::lab::twin::{Member, ModelPlant, Trajectory};
use twinlab::lab::{Column, Figure, Lab, Registry};
use twinlab::models::linearize::jacobians;
use twinlab::models::{Dynamics, Linearization, Scalar};
use twinlab::sim::kinematics::forward_kinematics;
use twinlab::sim::{UrdfModel, WorldOptions};

/// The example's own copy of its URDF, for the default `builtin:acrobot.urdf`.
const URDF: &str = include_str!("../assets/acrobot.urdf");
const JOINTS: [&str; 2] = ["shoulder", "elbow"];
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

/// Initial angles (the rates start at zero).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Initial {
    /// Shoulder angle from upright (rad).
    pub shoulder: f64,
    /// Elbow angle (rad).
    pub elbow: f64,
}

impl Default for Initial {
    fn default() -> Self {
        Self { shoulder: 0.05, elbow: 0.0 }
    }
}

/// The acrobot's scenario.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// The URDF (`builtin:acrobot.urdf`: the example's own copy).
    pub urdf: PathBuf,
    /// Initial state.
    pub initial: Initial,
    /// Simulated time (s).
    pub duration: f64,
    /// Physics step (s).
    pub dt: f64,
    /// Solver substeps.
    pub substeps: usize,
    /// LQR period (s).
    pub control_period: f64,
    /// Recording period (s).
    pub record_period: f64,
    /// Elbow torque limit (N·m).
    pub torque_limit: f64,
    /// LQR state weights (diagonal).
    pub q: [f64; 4],
    /// LQR input weight.
    pub r: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            urdf: PathBuf::from("builtin:acrobot.urdf"),
            initial: Initial::default(),
            duration: 5.0,
            dt: 1e-3,
            substeps: 4,
            control_period: 0.01,
            record_period: 0.01,
            torque_limit: 50.0,
            q: [10.0, 10.0, 1.0, 1.0],
            r: 1.0,
            gravity: 9.81,
        }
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
        let (s, fixed_root) = (&self.scenario, true);
        let (dt, substeps, gravity) = (s.dt, s.substeps, [0.0, 0.0, -s.gravity]);
        let options = WorldOptions { dt, substeps, gravity, fixed_root, ..Default::default() };
        Ok(JointSpacePlant::new(self.urdf.clone(), options, &JOINTS, &["elbow"], x0)?)
    }

    /// The scenario's discrete LQR on any linearisation.
    fn design(s: &Scenario, lin: &Linearization) -> RobotResult<LqrDesign> {
        let q = DMatrix::from_diagonal(&DVector::from_row_slice(&s.q));
        let r = DMatrix::from_element(1, 1, s.r);
        Ok(LqrDesign::discrete(&lin.a, &lin.b, &q, &r, s.control_period)?)
    }

    fn member(&self, role: Role) -> RobotResult<Member> {
        let (s, urdf) = (&self.scenario, self.urdf.clone());
        let x0 = DVector::from_vec(vec![s.initial.shoulder, s.initial.elbow, 0.0, 0.0]);
        let root = Isometry3::from_parts(Translation3::new(0.0, 0.6, 0.0), Default::default());
        let joint = |x: &DVector<f64>, j: &str| JOINTS.iter().position(|n| *n == j).map(|i| x[i]);
        let poses =
            Box::new(move |x: &DVector<f64>| forward_kinematics(&urdf, root, |j| joint(x, j)));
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
    const LINEARIZATION_SOURCES: &'static [LinearizationSource] =
        &[LinearizationSource::Analytic, LinearizationSource::Physics];

    fn build(s: Scenario) -> RobotResult<Self> {
        twinlab::lab::scenario_timing!(s).check()?;
        check_positive("torque_limit", s.torque_limit, 1e4, "N·m")?;
        check_within("initial.shoulder", s.initial.shoulder, -1.5, 1.5, "rad")?;
        check_within("initial.elbow", s.initial.elbow, -3.0, 3.0, "rad")?;
        check_positive("r", s.r, 1e6, "")?;
        check(s.q.iter().all(|v| *v >= 0.0), "q", format!("{:?}", s.q), "every q >= 0")?;
        check_positive("gravity", s.gravity, 100.0, "m/s²")?;
        let urdf = Arc::new(match s.urdf.as_os_str() == "builtin:acrobot.urdf" {
            true => UrdfModel::parse(URDF, &s.urdf)?,
            false => UrdfModel::load(&s.urdf)?,
        });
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
        let roles = if models { &roles[..] } else { &roles[..1] };
        let members = roles.iter().map(|r| self.member(*r)).collect::<Result<_, _>>()?;
        Ok(Twin::new(members, &STATES.map(|s| s.name), 1e4))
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
        let angles = |t: &Trajectory, k: usize| t.x.get(k).map(|x| x.rows(0, 2).into_owned());
        let scale = (0..phys.x.len())
            .filter_map(|k| angles(phys, k))
            .map(|q| q.amax())
            .fold(1e-3, f64::max);
        let error = |other: &Trajectory| {
            let gap = |k| Some((angles(phys, k)? - angles(other, k)?).amax());
            (0..phys.x.len()).filter_map(gap).fold(0.0, f64::max) / scale
        };
        let last = phys.x.last().map(|x| x.amax()).unwrap_or(f64::NAN);
        vec![
            ("model_error".into(), error(run.model())),
            ("linear_error".into(), error(run.trajectory(Role::Linear))),
            ("largest_joint_angle".into(), scale),
            ("physics_final_deviation".into(), last),
        ]
    }
    fn assets(&self) -> Vec<PathBuf> {
        vec![self.scenario.urdf.clone()]
    }
    fn description(&self) -> Option<Description<'_>> {
        let mjcf = Err(RobotError::Config("no MJCF export for the acrobot".into()));
        Some(Description { drawn: &self.urdf, physics: &self.urdf, mjcf })
    }
    fn linearize(&self, source: LinearizationSource) -> RobotResult<Option<LinearizationOutput>> {
        let (x0, u0) = (DVector::zeros(4), DVector::zeros(1));
        let lin = match source {
            LinearizationSource::Analytic => self.lin.clone(),
            LinearizationSource::Physics => {
                physics_jacobians(&self.physics(&x0)?, &x0, &u0, 1e-3, 0.1)
            }
            LinearizationSource::Seed => return Ok(None),
        };
        let d = Self::design(&self.scenario, &lin)?;
        Ok(Some(linearization::<Self>(source, &lin, Some(&d))))
    }
    /// Where the upright linearisation stops holding: the initial shoulder angle swept
    /// from 0.005 to 0.15 rad under the same LQR and torque limit.
    fn validate() -> RobotResult<Option<ReportSection>> {
        let mut points = Vec::new(); // [angle, model error, linear error, swing, recovered]
        for a in (1..=30).map(|k| 0.005 * k as f64) {
            let mut scenario = Scenario::default();
            scenario.initial.shoulder = a;
            let e = Acrobot::build(scenario)?;
            let m: Vec<f64> = e
                .metrics(&twinlab::lab::runner::run(&e, None)?)
                .into_iter()
                .map(|(_, v)| v)
                .collect();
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
            "Deviation: the initial shoulder angle from upright (elbow 0), swept 0.005–0.15 rad. Metric: the largest joint-angle difference between model and physics over {} s, divided by the largest joint angle the physics reaches, every plant under the same discrete LQR (Q = diag{:?}, R = {}, {} s) and the same ±{} N·m elbow torque limit. The physics recovers when both joints are within 0.01 rad of upright at the end.\n\n| model | error > 5% from | > 10% from | > 25% from |\n|---|---|---|---|\n| linear (upright) | {} rad | {} rad | {} rad |\n\nLargest initial shoulder angle from which the LQR recovers the physics: {largest:.3} rad.\n\nFindings:\n\n- The LQR recovers the shoulder by swinging the elbow through {:.0}× the initial shoulder angle, so the upright linearisation is left far sooner than the initial angle suggests: the linear model's error passes 10% from {} rad.\n- The nonlinear manipulator equation follows the physics within {:.3}% at the smallest angle and within {:.1}% wherever the physics recovers, the worst at the edge of recovery, where the swing is largest and most sensitive: the two are the same dynamics, and the gap is the engine's first-order integration. See `acrobot_error.svg`.\n",
            s.duration, s.q, s.r, s.control_period, s.torque_limit, first(0.05), first(0.10), first(0.25),
            p0[3] / p0[0], first(0.10), 100.0 * p0[1], 100.0 * worst
        );
        let names = ["shoulder0_rad", "model_error", "linear_error", "largest_joint_angle"];
        let names = [names[0], names[1], names[2], names[3], "physics_recovered"];
        let column = |i: usize| Column::of(names[i], &points, |p| p[i]);
        let series = |i: usize, label: &str| (label.to_string(), column(i).values);
        let figure = Figure::Lines {
            name: "acrobot_error".into(),
            title: "acrobot: model error vs initial shoulder angle".into(),
            x_label: "initial shoulder angle (rad)".into(),
            y_label: "max |Δθ1| / θ1(0)".into(),
            x: column(0).values,
            series: vec![series(2, "linear model"), series(1, "nonlinear model")],
            log_y: true,
            thresholds: vec![("10%".into(), 0.1)],
        };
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
