//! Recording a twin run: the same layout for every robot — the physics robot and the
//! analytic model's ghost in 3D, one plot per state component and input with one series
//! per plant, a blueprint, and the summary as a document.

use crate::error::RobotError;
use crate::robot::Timing;
use crate::twin::{Saturation, Tick, Twin, TwinTimings};
use twinlab_record::{standard_blueprint, RecordError, Recorder, Rgba, VisualStyle};
use twinlab_sim::UrdfModel;

/// What one plot shows.
#[derive(Clone, Copy, Debug)]
pub enum Quantity {
    /// State component `i`.
    State(usize),
    /// Input component `i`.
    Input(usize),
}

/// One plot: title (with unit), entity path, and the quantity.
#[derive(Clone, Copy, Debug)]
pub struct PlotSpec {
    /// Title shown above the plot, e.g. `pole angle (rad)`.
    pub title: &'static str,
    /// Entity path prefix, e.g. `plots/pole_angle`; each plant logs `<path>/<label>`.
    pub path: &'static str,
    /// What is plotted.
    pub quantity: Quantity,
}

impl PlotSpec {
    /// A plot of state `i`.
    pub const fn state(title: &'static str, path: &'static str, i: usize) -> Self {
        Self {
            title,
            path,
            quantity: Quantity::State(i),
        }
    }
    /// A plot of input `i`.
    pub const fn input(title: &'static str, path: &'static str, i: usize) -> Self {
        Self {
            title,
            path,
            quantity: Quantity::Input(i),
        }
    }
}

/// Colour of a plant's series and whether it is drawn in 3D.
fn style(label: &str) -> (Rgba, f32) {
    match label {
        "physics" => (Rgba([0.2, 0.45, 0.9, 1.0]), 2.0),
        "model" => (Rgba([0.95, 0.5, 0.1, 1.0]), 1.5),
        "linear" => (Rgba([0.3, 0.7, 0.3, 1.0]), 1.0),
        _ => (Rgba([0.6, 0.3, 0.7, 1.0]), 1.0),
    }
}

/// Logs a reference path as a static green line in the world: `point(t)` sampled every
/// `spacing` seconds from 0 to `duration`.
pub fn log_reference_path(
    rec: &Recorder,
    duration: f64,
    spacing: f64,
    point: impl Fn(f64) -> [f32; 3],
) -> Result<(), RecordError> {
    let n = (duration / spacing) as usize;
    let points: Vec<[f32; 3]> = (0..=n).map(|k| point(k as f64 * spacing)).collect();
    rec.static_path("world/reference_path", &points, Rgba([0.3, 0.8, 0.45, 1.0]))
}

/// The analytic model's ghost colour.
pub const GHOST: Rgba = Rgba([0.95, 0.5, 0.1, 0.35]);

/// A robot's recording layout.
pub struct TwinRecording<'a> {
    /// The plots.
    pub plots: &'a [PlotSpec],
    /// The robot's URDF (shapes for both the physics robot and the ghost).
    pub urdf: &'a UrdfModel,
    /// Labels of the twin's members, in order.
    pub labels: Vec<String>,
    /// More time-series views `(title, entity-path prefix)` for signals the robot logs
    /// itself.
    pub extra_views: &'a [(&'static str, &'static str)],
    /// An entity a second 3D view follows (for a robot that travels far, e.g. the
    /// quadrotor's `world/physics/base_link`).
    pub follow: Option<&'static str>,
}

impl TwinRecording<'_> {
    /// Logs shapes, series styles and the blueprint.
    pub fn setup(&self, rec: &Recorder) -> Result<(), RecordError> {
        rec.z_up("world")?;
        rec.log_robot_shapes("world/physics", self.urdf, VisualStyle::Solid)?;
        if self.labels.iter().any(|l| l == "model") {
            rec.log_robot_shapes("world/model", self.urdf, VisualStyle::Ghost(GHOST))?;
        }
        for p in self.plots {
            for label in &self.labels {
                let (color, width) = style(label);
                rec.style_series(&format!("{}/{label}", p.path), label, color, width)?;
            }
        }
        let mut plots: Vec<(&str, &str)> = self.plots.iter().map(|p| (p.title, p.path)).collect();
        plots.extend(self.extra_views.iter().copied());
        rec.send_blueprint(standard_blueprint(&plots, self.follow))
    }

    /// Logs one tick: every plot's sample for every member, and the link poses of the
    /// physics robot and the model's ghost.
    pub fn log_tick(&self, rec: &Recorder, tick: &Tick) -> Result<(), RecordError> {
        rec.set_time(tick.time);
        for m in tick.members {
            let (Some(x), Some(u)) = (m.trajectory.x.last(), m.trajectory.u.last()) else {
                continue;
            };
            for p in self.plots {
                let v = match p.quantity {
                    Quantity::State(i) => x[i],
                    Quantity::Input(i) => u[i],
                };
                rec.scalar(&format!("{}/{}", p.path, m.label), v)?;
            }
            if m.label == "physics" || m.label == "model" {
                rec.log_link_poses(&format!("world/{}", m.label), &m.plant.link_poses())?;
            }
        }
        Ok(())
    }

    /// Runs `twin` over `timing` within the symmetric input `limits`, recording through
    /// this layout if a recorder is given: its set-up first, then on every
    /// `timing.control_ticks_per_record()`-th tick the members' samples and poses
    /// ([`TwinRecording::log_tick`]). `observe` sees every tick, with the recorder on the
    /// recorded ones (after the layout's samples), to collect or log what is the robot's own.
    pub fn run(
        &self,
        twin: &mut Twin,
        timing: Timing,
        limits: Vec<f64>,
        recorder: Option<&Recorder>,
        mut observe: impl FnMut(&Tick, Option<&Recorder>) -> Result<(), RecordError>,
    ) -> Result<TwinTimings, RobotError> {
        if let Some(rec) = recorder {
            self.setup(rec)?;
        }
        let every = timing.control_ticks_per_record();
        let limits = Saturation(nalgebra::DVector::from_vec(limits));
        let timings = twin.run(
            timing.duration,
            timing.dt,
            timing.physics_steps_per_control(),
            &limits,
            |tick| {
                let rec = recorder.filter(|_| tick.step % every == 0);
                rec.map_or(Ok(()), |rec| self.log_tick(rec, tick))
                    .and_then(|()| observe(tick, rec))
                    .map_err(|e| e.to_string())
            },
        )?;
        Ok(timings)
    }
}
