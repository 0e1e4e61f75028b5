//! A robot from outside twinlab: the acrobot, written in this one file against the public
//! [`Robot`] trait and joined to every lab command through the registry.
//!
//! ```sh
//! cargo run --release --example acrobot                       # run: acrobot.rrd + summary
//! cargo run --release --example acrobot -- validate --out acrobot_report
//! cargo run --release --example acrobot -- linearize
//! cargo run --release --example acrobot -- sweep --over initial.shoulder=0.02..0.3 --steps 8
//! cargo run --release --example acrobot -- bench
//! ```
//!
//! The robot: `assets/acrobot.urdf` (Drake's acrobot parameters, after Spong) in Rapier, a
//! passive shoulder and a driven elbow; the analytic model is the manipulator equation
//! `M(q) q̈ + C(q, q̇) q̇ + G(q) = [0, τ]` with the URDF's masses, lengths and inertias,
//! generic over the scalar so that automatic differentiation gives its exact upright
//! linearisation; a discrete LQR designed on that linearisation balances the physics, the
//! nonlinear model and the linear model side by side.

use nalgebra::{DMatrix, DVector, Isometry3, Translation3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use twinlab::control::{LqrDesign, StateFeedback};
use twinlab::models::linearize::jacobians;
use twinlab::models::{Dynamics, LinearModel, Scalar};
use twinlab::robots::error::RobotError;
use twinlab::robots::joint_plant::JointSpacePlant;
use twinlab::robots::lab::{
    rows, Column, Figure, LinearizationOutput, LinearizationSource, ReportSection,
};
use twinlab::robots::linearize::physics_jacobians;
use twinlab::robots::recording::{PlotSpec, TwinRecording};
use twinlab::robots::robot::Experiment as _;
use twinlab::robots::robot::{Lab, PlantRuns, Robot, RobotRun, Signal, Summary, Timing};
use twinlab::robots::scenario::{check, check_timing};
use twinlab::robots::twin::{Member, ModelPlant, Role, Trajectory, Twin};
use twinlab::robots::TwinTimings;
use twinlab::sim::kinematics::forward_kinematics;
use twinlab::sim::{UrdfModel, WorldOptions};

/// The example's own copy of its URDF, for the default `builtin:acrobot.urdf`.
const URDF: &str = include_str!("../assets/acrobot.urdf");
const JOINTS: [&str; 2] = ["shoulder", "elbow"];
const STATES: [Signal; 4] = [
    Signal::new("shoulder", "rad"),
    Signal::new("elbow", "rad"),
    Signal::new("shoulder_rate", "rad/s"),
    Signal::new("elbow_rate", "rad/s"),
];

/// The acrobot's parameters, read from the URDF.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Acrobot {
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

impl Acrobot {
    /// Reads masses, COM offsets, inertias and the shoulder–elbow distance from `urdf`.
    pub fn from_urdf(urdf: &UrdfModel, g: f64) -> Result<Self, RobotError> {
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

impl Dynamics for Acrobot {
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

/// Initial angles and rates.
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
        Self {
            shoulder: 0.05,
            elbow: 0.0,
        }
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

/// A prepared acrobot experiment.
pub struct Experiment {
    scenario: Scenario,
    urdf: Arc<UrdfModel>,
    model: Acrobot,
    linear: LinearModel,
    lqr: LqrDesign,
}

/// What a run produced.
pub struct Run {
    trajectories: [Trajectory; 3],
    timings: TwinTimings,
}

/// The acrobot robot.
pub struct AcrobotRobot;

const PLOTS: [PlotSpec; 3] = [
    PlotSpec::state("shoulder (rad)", "plots/shoulder", 0),
    PlotSpec::state("elbow (rad)", "plots/elbow", 1),
    PlotSpec::input("elbow torque (N·m)", "plots/torque", 0),
];

impl Experiment {
    fn new(s: Scenario) -> Result<Self, RobotError> {
        check_timing(
            s.duration,
            s.dt,
            s.substeps,
            s.control_period,
            s.record_period,
        )?;
        check(
            s.torque_limit > 0.0 && s.torque_limit.is_finite(),
            "torque_limit",
            s.torque_limit,
            "> 0 N·m",
        )?;
        check(
            s.initial.shoulder.abs() <= 1.5,
            "initial.shoulder",
            s.initial.shoulder,
            "|θ| <= 1.5 rad",
        )?;
        check(
            s.initial.elbow.abs() <= 3.0,
            "initial.elbow",
            s.initial.elbow,
            "|θ| <= 3 rad",
        )?;
        check(
            s.q.iter().all(|v| *v >= 0.0) && s.r > 0.0,
            "q, r",
            format!("{:?}, {}", s.q, s.r),
            "q >= 0, r > 0",
        )?;
        check(
            s.gravity.is_finite() && s.gravity > 0.0,
            "gravity",
            s.gravity,
            "> 0 m/s²",
        )?;
        let urdf = Arc::new(if s.urdf.as_os_str() == "builtin:acrobot.urdf" {
            UrdfModel::parse(URDF, &s.urdf)?
        } else {
            UrdfModel::load(&s.urdf)?
        });
        let model = Acrobot::from_urdf(&urdf, s.gravity)?;
        twinlab::models::dynamics::check_positive(&[
            ("m1", model.m[0]),
            ("m2", model.m[1]),
            ("l1", model.l1),
        ])?;
        let (x0, u0) = (DVector::zeros(4), DVector::zeros(1));
        let linear = jacobians::<_, 5>(&model, &x0, &u0)?.into_model(&model, &x0, &u0)?;
        let q = DMatrix::from_diagonal(&DVector::from_row_slice(&s.q));
        let lqr = LqrDesign::discrete(
            &linear.a,
            &linear.b,
            &q,
            &DMatrix::from_element(1, 1, s.r),
            s.control_period,
        )?;
        Ok(Self {
            scenario: s,
            urdf,
            model,
            linear,
            lqr,
        })
    }

    fn x0(&self) -> DVector<f64> {
        let i = &self.scenario.initial;
        DVector::from_vec(vec![i.shoulder, i.elbow, 0.0, 0.0])
    }

    fn physics(&self, x0: &DVector<f64>) -> Result<JointSpacePlant, RobotError> {
        let s = &self.scenario;
        let options = WorldOptions {
            dt: s.dt,
            substeps: s.substeps,
            gravity: [0.0, 0.0, -s.gravity],
            fixed_root: true,
            ..Default::default()
        };
        Ok(JointSpacePlant::new(
            self.urdf.clone(),
            options,
            &JOINTS,
            &["elbow"],
            x0,
        )?)
    }

    fn member(&self, role: Role) -> Result<Member, RobotError> {
        let lqr = Box::new(StateFeedback::regulator(self.lqr.k.clone(), "LQR"));
        let (s, x0) = (&self.scenario, self.x0());
        let urdf = self.urdf.clone();
        let poses = Box::new(move |x: &DVector<f64>| {
            let root = Isometry3::from_parts(Translation3::new(0.0, 0.6, 0.0), Default::default());
            forward_kinematics(&urdf, root, |j| {
                JOINTS.iter().position(|n| *n == j).map(|i| x[i])
            })
        });
        let plant: Box<dyn twinlab::robots::Plant> = match role {
            Role::Physics => Box::new(self.physics(&x0)?),
            Role::Model(_) => Box::new(ModelPlant::new(self.model, x0, s.dt, poses)),
            Role::Linear => Box::new(ModelPlant::new(self.linear.clone(), x0, s.dt, poses)),
        };
        Ok(Member::new(role, plant, lqr))
    }

    fn twin_of(&self, roles: &[Role]) -> Result<Twin, RobotError> {
        let members = roles
            .iter()
            .map(|r| self.member(*r))
            .collect::<Result<_, _>>()?;
        Ok(Twin::new(members, &STATES.map(|s| s.name), 1e4))
    }
}

const ROLES: [Role; 3] = [Role::Physics, Role::Model("model"), Role::Linear];

impl twinlab::robots::robot::Experiment for Experiment {
    type Scenario = Scenario;
    type Run = Run;

    fn build(s: Scenario) -> Result<Experiment, RobotError> {
        Experiment::new(s)
    }
    fn twin(&self, models: bool) -> Result<Twin, RobotError> {
        self.twin_of(if models { &ROLES } else { &ROLES[..1] })
    }
    fn run(&self, rec: Option<&twinlab::record::Recorder>) -> Result<Run, RobotError> {
        let e = self;
        let mut twin = e.twin_of(&ROLES)?;
        let layout = TwinRecording {
            plots: &PLOTS,
            urdf: &e.urdf,
            labels: ROLES.map(|r| r.label().to_string()).to_vec(),
            extra_views: &[],
            follow: None,
        };
        let timing = AcrobotRobot.timing(e);
        let limits = AcrobotRobot.input_limits(e);
        let timings = layout.run(&mut twin, timing, limits, rec, |_, _| Ok(()))?;
        Ok(Run {
            trajectories: twin.into_trajectories(),
            timings,
        })
    }
}

impl RobotRun for Run {
    fn plants(&self) -> PlantRuns<'_> {
        PlantRuns {
            trajectories: ROLES
                .iter()
                .copied()
                .zip(self.trajectories.iter())
                .collect(),
            timings: self.timings,
        }
    }
}

impl Robot for AcrobotRobot {
    type Experiment = Experiment;

    const NAME: &'static str = "acrobot";
    const DESCRIPTION: &'static str = "acrobot (Spong; Drake's parameters): LQR at the upright on a Rapier multibody vs the manipulator equation";
    const STATES: &'static [Signal] = &STATES;
    const INPUTS: &'static [Signal] = &[Signal::new("elbow_torque", "N·m")];
    fn timing(&self, e: &Experiment) -> Timing {
        let s = &e.scenario;
        Timing {
            dt: s.dt,
            substeps: s.substeps,
            control_period: s.control_period,
            record_period: s.record_period,
            duration: s.duration,
        }
    }
    fn input_limits(&self, e: &Experiment) -> Vec<f64> {
        vec![e.scenario.torque_limit]
    }
    fn assets(&self, e: &Experiment) -> Vec<PathBuf> {
        vec![e.scenario.urdf.clone()]
    }
    fn summary(&self, e: &Experiment, run: &Run) -> Result<Summary, RobotError> {
        let m = self.metrics(e, run);
        let k: Vec<String> = e.lqr.k.iter().map(|v| format!("{v:.2}")).collect();
        let markdown = format!(
            "# acrobot: LQR from shoulder {} rad, elbow {} rad\n\nK = [{}] (discrete, {} s)\n\n| quantity | value |\n|---|---|\n{}",
            e.scenario.initial.shoulder, e.scenario.initial.elbow, k.join(", "), e.scenario.control_period,
            m.iter().map(|(n, v)| format!("| {n} | {v:.4e} |\n")).collect::<String>()
        );
        let json = serde_json::json!({
            "parameters": serde_json::to_value(e.model).map_err(|x| RobotError::Config(x.to_string()))?,
            "k": rows(&e.lqr.k),
            "metrics": m.iter().map(|(n, v)| (n.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        });
        Ok(Summary { markdown, json })
    }
    /// The models' largest joint-angle error against the physics, relative to the largest
    /// joint angle the physics reaches (the LQR swings the elbow far beyond the initial
    /// shoulder angle, and this scale is defined at a zero initial angle too), and the
    /// physics' final distance from upright.
    fn metrics(&self, _e: &Experiment, run: &Run) -> Vec<(String, f64)> {
        let [phys, model, lin] = &run.trajectories;
        let angles = |t: &Trajectory, k: usize| t.x.get(k).map(|x| x.rows(0, 2).into_owned());
        let scale = (0..phys.x.len())
            .filter_map(|k| angles(phys, k))
            .map(|q| q.amax())
            .fold(1e-3, f64::max);
        let error = |other: &Trajectory| {
            (0..phys.x.len())
                .filter_map(|k| Some((angles(phys, k)? - angles(other, k)?).amax()))
                .fold(0.0, f64::max)
                / scale
        };
        let last = phys.x.last().map(|x| x.amax()).unwrap_or(f64::NAN);
        vec![
            ("model_error".into(), error(model)),
            ("linear_error".into(), error(lin)),
            ("largest_joint_angle".into(), scale),
            ("physics_final_deviation".into(), last),
        ]
    }
    fn linearization_sources(&self) -> Vec<LinearizationSource> {
        vec![LinearizationSource::Analytic, LinearizationSource::Physics]
    }
    fn linearize(
        &self,
        e: &Experiment,
        source: LinearizationSource,
    ) -> Result<Option<LinearizationOutput>, RobotError> {
        let lin = match source {
            LinearizationSource::Analytic => twinlab::models::Linearization {
                a: e.linear.a.clone(),
                b: e.linear.b.clone(),
            },
            LinearizationSource::Physics => {
                let x0 = DVector::zeros(4);
                physics_jacobians(&e.physics(&x0)?, &x0, &DVector::zeros(1), 1e-3, 1e-1)
            }
            LinearizationSource::Seed => return Ok(None),
        };
        let q = DMatrix::from_diagonal(&DVector::from_row_slice(&e.scenario.q));
        let d = LqrDesign::discrete(
            &lin.a,
            &lin.b,
            &q,
            &DMatrix::from_element(1, 1, e.scenario.r),
            e.scenario.control_period,
        )?;
        Ok(Some(LinearizationOutput {
            source: source.name(),
            states: STATES.iter().map(|s| s.name.to_string()).collect(),
            inputs: vec!["elbow_torque".into()],
            a: rows(&lin.a),
            b: rows(&lin.b),
            k: Some(rows(&d.k)),
            closed_loop_poles: Some(d.continuous_poles().iter().map(|c| [c.re, c.im]).collect()),
        }))
    }
    /// Where the upright linearisation stops holding: the initial shoulder angle swept
    /// from 0.005 to 0.15 rad under the same LQR and torque limit.
    fn validate(&self) -> Result<ReportSection, RobotError> {
        let angles: Vec<f64> = (1..=30).map(|k| 0.005 * k as f64).collect();
        let mut table = vec![Vec::new(); 5];
        for &a in &angles {
            let e = Experiment::new(Scenario {
                initial: Initial {
                    shoulder: a,
                    elbow: 0.0,
                },
                ..Default::default()
            })?;
            let m = self.metrics(&e, &e.run(None)?);
            for (col, v) in table.iter_mut().zip([
                a,
                m[0].1,
                m[1].1,
                m[2].1,
                f64::from(u8::from(m[3].1 < 1e-2)),
            ]) {
                col.push(v);
            }
        }
        let first = |t: f64| {
            table[2]
                .iter()
                .zip(&angles)
                .find(|(v, _)| **v > t)
                .map(|(_, a)| format!("{a:.3} rad"))
                .unwrap_or_else(|| "beyond 0.15 rad".into())
        };
        // The largest initial angle of an unbroken run of recoveries from the smallest.
        let recovered = angles
            .iter()
            .zip(&table[4])
            .take_while(|(_, r)| **r > 0.5)
            .last()
            .map(|(a, _)| *a);
        // The nonlinear model's worst error over the runs the physics recovers from.
        let worst = angles
            .iter()
            .zip(&table[1])
            .take_while(|(a, _)| Some(**a) <= recovered)
            .map(|(_, e)| *e)
            .fold(0.0, f64::max);
        let at_smallest = table[1].first().copied().unwrap_or(f64::NAN);
        let swing = table[3].first().zip(angles.first()).map(|(q, a)| q / a);
        let s = Scenario::default();
        let markdown = format!(
            "Deviation: the initial shoulder angle from upright (elbow 0), swept 0.005–0.15 rad. Metric: the largest joint-angle difference between model and physics over {} s, divided by the largest joint angle the physics reaches, every plant under the same discrete LQR (Q = diag{:?}, R = {}, {} s) and the same ±{} N·m elbow torque limit. The physics recovers when both joints are within 0.01 rad of upright at the end.\n\n| model | error > 5% from | > 10% from | > 25% from |\n|---|---|---|---|\n| linear (upright) | {} | {} | {} |\n\nLargest initial shoulder angle from which the LQR recovers the physics: {}.\n\nFindings:\n\n- The LQR recovers the shoulder by swinging the elbow through {:.0}× the initial shoulder angle, so the upright linearisation is left far sooner than the initial angle suggests: the linear model's error passes 10% from {}.\n- The nonlinear manipulator equation follows the physics within {:.3}% at the smallest angle and within {:.1}% wherever the physics recovers, the worst at the edge of recovery, where the swing is largest and most sensitive: the two are the same dynamics, and the gap is the engine's first-order integration. See `acrobot_error.svg`.\n",
            s.duration, s.q, s.r, s.control_period, s.torque_limit,
            first(0.05), first(0.10), first(0.25),
            recovered.map(|a| format!("{a:.3} rad")).unwrap_or_else(|| "none in the sweep".into()),
            swing.unwrap_or(f64::NAN), first(0.10),
            100.0 * at_smallest,
            100.0 * worst
        );
        let names = [
            "shoulder0_rad",
            "model_error",
            "linear_error",
            "largest_joint_angle",
            "physics_recovered",
        ];
        let columns: Vec<Column> = names
            .iter()
            .zip(&table)
            .map(|(n, v)| Column {
                name: n.to_string(),
                values: v.clone(),
            })
            .collect();
        let figure = Figure::Lines {
            name: "acrobot_error".into(),
            title: "acrobot: model error vs initial shoulder angle".into(),
            x_label: "initial shoulder angle (rad)".into(),
            y_label: "max |Δθ1| / θ1(0)".into(),
            x: angles.clone(),
            series: vec![
                ("linear model".into(), table[2].clone()),
                ("nonlinear model".into(), table[1].clone()),
            ],
            log_y: true,
            thresholds: vec![("10%".into(), 0.1)],
        };
        Ok(ReportSection {
            title: "Acrobot".into(),
            markdown,
            figures: vec![figure],
            tables: vec![("acrobot_sweep".into(), columns)],
        })
    }
}

/// The built-in robots and the acrobot.
pub fn registry() -> twinlab_cli::Registry {
    twinlab::robots::registry::builtin().with(Box::new(Lab(AcrobotRobot)))
}

#[allow(dead_code)]
fn main() -> std::process::ExitCode {
    twinlab_cli::robot_main(&registry(), "acrobot")
}
