//! Validation 3: where the decoupled planar models stop holding — closed-loop runs from a
//! tilt, physics against each planar model under its own controller, and their report.

use super::experiment::BallbotExperiment;
use super::path::PathSegment;
use super::scenario::{BallbotInitial, BallbotScenario, ModelKind, Push};
use nalgebra::DVector;
use serde::Serialize;
use twinlab_lab::outputs::{Column, Figure};
use twinlab_lab::Robot as _;
use twinlab_lab::RobotError;

/// One point of a tilt sweep.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TiltPoint {
    /// Initial tilt (rad).
    pub tilt: f64,
    /// Largest |lean_model − lean_physics| over the first 3 s, over the initial tilt: the
    /// model with drives ([`ModelKind::Drives`]).
    pub model_error: f64,
    /// The same for the model whose ball accelerates as commanded
    /// ([`ModelKind::Commanded`]).
    pub commanded_model_error: f64,
    /// Whether the physics ended upright (both leans < 0.02 rad after 8 s) without falling
    /// (a lean beyond 1 rad) on the way.
    pub recovered: bool,
}

/// A named sweep.
#[derive(Clone, Debug, Serialize)]
pub struct TiltSweep {
    /// What was swept.
    pub name: String,
    /// Points.
    pub points: Vec<TiltPoint>,
    /// The same case from upright (tilt 0): the largest lean difference (rad) between the
    /// physics and the model with drives — the floor the discrete rollers' jitter sets;
    /// the relative error cannot pass below 10% at tilts under ten times this.
    pub floor: f64,
    /// First tilt where the model with drives' error passes 10%.
    pub model_breaks_at: Option<f64>,
    /// First tilt where the commanded-acceleration model's error passes 10%.
    pub commanded_model_breaks_at: Option<f64>,
    /// Largest tilt recovered.
    pub largest_recovered: Option<f64>,
}

/// One closed-loop run of a sweep: the largest lean difference over the first 3 s (rad)
/// and whether the physics recovered; `None` when the run failed (diverged).
pub(crate) fn sweep_run(s: BallbotScenario) -> Result<Option<(f64, bool)>, RobotError> {
    let exp = BallbotExperiment::build(s)?;
    let Ok(run) = twinlab_lab::runner::run(&exp, None) else {
        return Ok(None);
    };
    let (physics, model) = (run.physics(), run.model());
    let n = physics.x.len().min(model.x.len());
    let e = (0..n)
        .filter(|&k| physics.t[k] <= 3.0)
        .map(|k| {
            let (p, m) = (&physics.x[k], &model.x[k]);
            ((p[0] - m[0]).powi(2) + (p[4] - m[4]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    // Upright at the end and never fallen on the way (a robot upside down has small
    // sines: judge by the angles themselves).
    let lean = |x: &DVector<f64>| x[0].abs().max(x[4].abs());
    let fell = physics.x.iter().any(|x| lean(x) > 1.0);
    let last = physics.x.last().map(lean).unwrap_or(f64::NAN);
    Ok(Some((e, !fell && last < 0.02)))
}

/// The cases of a tilt sweep: what starts tilted, and whether the robot drives meanwhile.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TiltCase {
    /// Leaning towards +x only.
    OnePlane,
    /// Leaning by the same angle in both planes.
    BothPlanes,
    /// Both planes, spinning about the vertical at 1 rad/s.
    BothPlanesYawing,
    /// One plane, while driving 2.5 m in 5 s.
    OnePlaneDriving,
}

impl TiltCase {
    /// Every case, in the order of the report's columns.
    pub const ALL: [TiltCase; 4] = [
        TiltCase::OnePlane,
        TiltCase::BothPlanes,
        TiltCase::BothPlanesYawing,
        TiltCase::OnePlaneDriving,
    ];

    /// The case's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            TiltCase::OnePlane => "one plane (lean towards +x)",
            TiltCase::BothPlanes => "both planes",
            TiltCase::BothPlanesYawing => "both planes, yaw rate 1 rad/s",
            TiltCase::OnePlaneDriving => "one plane, driving 2.5 m in 5 s",
        }
    }

    fn initial(self, tilt: f64) -> BallbotInitial {
        let both = !matches!(self, TiltCase::OnePlane | TiltCase::OnePlaneDriving);
        BallbotInitial {
            lean_x: tilt,
            lean_y: if both { tilt } else { 0.0 },
            yaw: 0.0,
            yaw_rate: if self == TiltCase::BothPlanesYawing {
                1.0
            } else {
                0.0
            },
        }
    }

    fn driving(self) -> bool {
        self == TiltCase::OnePlaneDriving
    }
}

/// Validation 3: closed-loop runs from a tilt, for each of `cases` ([`TiltCase::ALL`] in
/// the report), physics against each planar model (with drives; with the commanded
/// acceleration) under its own controller, on the plant `base.wheels` says. Metric:
/// largest |lean_model − lean_physics| over the first 3 s divided by the initial tilt
/// (both leans together when both planes start tilted: `√2 tilt`).
pub fn tilt_sweeps(
    base: &BallbotScenario,
    tilts: &[f64],
    cases: &[TiltCase],
) -> Result<Vec<TiltSweep>, RobotError> {
    let mut out = Vec::new();
    for &case in cases {
        let (name, init, driving) = (case.name(), |t| case.initial(t), case.driving());
        let scenario = |t: f64, model: ModelKind| BallbotScenario {
            duration: 8.0,
            initial: init(t),
            path: if driving {
                vec![PathSegment::Move {
                    by: [3.0, 0.0],
                    duration: 6.0,
                }]
            } else {
                vec![]
            },
            push: Push {
                time: -1.0,
                ..Default::default()
            },
            record_period: base.balance_period,
            model,
            ..base.clone()
        };
        let floor = sweep_run(scenario(0.0, ModelKind::Drives))?
            .map(|r| r.0)
            .unwrap_or(f64::INFINITY);
        let mut points = Vec::new();
        for &t in tilts {
            let scale = t * if init(t).lean_y != 0.0 {
                2f64.sqrt()
            } else {
                1.0
            };
            let drives = sweep_run(scenario(t, ModelKind::Drives))?;
            let commanded = sweep_run(scenario(t, ModelKind::Commanded))?;
            let relative = |r: Option<(f64, bool)>| r.map(|r| r.0 / scale).unwrap_or(f64::INFINITY);
            points.push(TiltPoint {
                tilt: t,
                model_error: relative(drives),
                commanded_model_error: relative(commanded),
                recovered: drives.map(|r| r.1).unwrap_or(false),
            });
        }
        let first_over =
            |error: fn(&TiltPoint) -> f64| points.iter().find(|p| error(p) > 0.1).map(|p| p.tilt);
        let model_breaks_at = first_over(|p| p.model_error);
        let commanded_model_breaks_at = first_over(|p| p.commanded_model_error);
        let largest_recovered = points
            .iter()
            .take_while(|p| p.recovered)
            .last()
            .map(|p| p.tilt);
        out.push(TiltSweep {
            name: name.into(),
            points,
            floor,
            model_breaks_at,
            commanded_model_breaks_at,
            largest_recovered,
        });
    }
    Ok(out)
}

/// The Markdown of one plant's sweeps: where each model passes 10%, the floor, the
/// largest tilt recovered, and the errors per tilt.
pub(crate) fn sweep_markdown(md: &mut String, plant: &str, sweeps: &[TiltSweep], tilts: &[f64]) {
    md.push_str(&format!(
        include_str!("templates/sweeps_sweep_markdown.md"),
        plant = plant
    ));
    let from = |t: Option<f64>| {
        t.map(|t| format!("{t:.2} rad"))
            .unwrap_or_else(|| format!("not within {:.2} rad", tilts.last().unwrap_or(&0.0)))
    };
    for s in sweeps {
        md.push_str(&format!(
            "| {} | {} | {} | {:.4} | {} |\n",
            s.name,
            from(s.model_breaks_at),
            from(s.commanded_model_breaks_at),
            s.floor,
            s.largest_recovered
                .map(|t| format!("{t:.2} rad"))
                .unwrap_or_else(|| "none".into())
        ));
    }
    md.push_str(&format!(
        "\nErrors per tilt, {plant} (with drives / commanded acceleration):\n\n| tilt (rad) |"
    ));
    for s in sweeps {
        md.push_str(&format!(" {} |", s.name));
    }
    md.push_str(&format!("\n|---|{}\n", "---|".repeat(sweeps.len())));
    for (k, t) in tilts.iter().enumerate() {
        md.push_str(&format!("| {t:.2} |"));
        for s in sweeps {
            let p = &s.points[k];
            md.push_str(&format!(
                " {:.3} / {:.3} |",
                p.model_error, p.commanded_model_error
            ));
        }
        md.push('\n');
    }
}

/// One plant's sweeps as a figure and a table named `file`.
pub(crate) fn sweep_figure(
    file: &str,
    plant: &str,
    sweeps: &[TiltSweep],
    tilts: &[f64],
) -> (Figure, (String, Vec<Column>)) {
    let series = |kind: &str, error: fn(&TiltPoint) -> f64| {
        sweeps
            .iter()
            .map(|s| {
                (
                    format!("{} ({kind})", s.name),
                    s.points.iter().map(error).collect::<Vec<_>>(),
                )
            })
            .collect::<Vec<_>>()
    };
    let all: Vec<(String, Vec<f64>)> = series("drives", |p| p.model_error)
        .into_iter()
        .chain(series("commanded", |p| p.commanded_model_error))
        .collect();
    let figure = Figure::Lines {
        name: file.into(),
        title: format!("ballbot ({plant}): planar models vs physics"),
        x_label: "initial tilt (rad)".into(),
        y_label: "largest lean difference / tilt".into(),
        x: tilts.to_vec(),
        series: all
            .iter()
            .map(|(n, v)| (n.clone(), v.iter().map(|e| e.min(100.0)).collect()))
            .collect(),
        log_y: true,
        thresholds: vec![("10%".into(), 0.1)],
    };
    let table = (
        file.into(),
        std::iter::once(Column {
            name: "tilt".into(),
            values: tilts.to_vec(),
        })
        .chain(
            all.into_iter()
                .map(|(name, values)| Column { name, values }),
        )
        .collect(),
    );
    (figure, table)
}
