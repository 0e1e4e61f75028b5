//! How a twin run is recorded, the same for every robot: the physics robot and the
//! analytic model's ghost in 3D, one plot per declared quantity with one series per plant,
//! every plant's and controller's telemetry, the views a robot declares over it, a
//! blueprint, and the summary as a document.

use crate::signal::Signal;
use crate::twin::Tick;
use twinlab_record::{standard_blueprint, RecordError, Recorder, Rgba, VisualShape, VisualStyle};

/// What one plot shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// State component `i`.
    State(usize),
    /// Input component `i`.
    Input(usize),
}

/// One plot: title (with unit), entity path, the quantity, and optionally a reference
/// drawn with it.
#[derive(Clone, Copy, Debug)]
pub struct PlotSpec {
    /// Title shown above the plot, e.g. `pole angle (rad)`.
    pub title: &'static str,
    /// Entity path prefix, e.g. `plots/pole_angle`; each plant logs `<path>/<label>`.
    pub path: &'static str,
    /// What is plotted.
    pub quantity: Quantity,
    /// A telemetry signal of the physics plant's controller (or plant) drawn in the same
    /// plot as `<path>/reference`, e.g. the path's `ref_x` beside the ball's x.
    pub reference: Option<&'static str>,
}

impl PlotSpec {
    /// A plot of state `i`.
    pub const fn state(title: &'static str, path: &'static str, i: usize) -> Self {
        Self {
            title,
            path,
            quantity: Quantity::State(i),
            reference: None,
        }
    }
    /// A plot of input `i`.
    pub const fn input(title: &'static str, path: &'static str, i: usize) -> Self {
        Self {
            title,
            path,
            quantity: Quantity::Input(i),
            reference: None,
        }
    }
    /// The same plot with the telemetry signal `name` drawn as its reference.
    pub const fn with_reference(self, name: &'static str) -> Self {
        Self {
            reference: Some(name),
            ..self
        }
    }
}

/// A plot as the recording lays it out (titles and paths owned, so that the default plots
/// can be derived from the robot's signals).
#[derive(Clone, Debug)]
pub struct Plot {
    /// Title with unit.
    pub title: String,
    /// Entity path prefix.
    pub path: String,
    /// What is plotted.
    pub quantity: Quantity,
    /// The reference drawn with it, if any.
    pub reference: Option<&'static str>,
}

impl From<&PlotSpec> for Plot {
    fn from(p: &PlotSpec) -> Self {
        Self {
            title: p.title.to_string(),
            path: p.path.to_string(),
            quantity: p.quantity,
            reference: p.reference,
        }
    }
}

/// The plots of a robot: its declared ones, or by default one per state and input, titled
/// by the signal's name (underscores as spaces) and unit, at `plots/<name>`.
pub fn plots(declared: &[PlotSpec], states: &[Signal], inputs: &[Signal]) -> Vec<Plot> {
    if !declared.is_empty() {
        return declared.iter().map(Plot::from).collect();
    }
    let plot = |s: &Signal, quantity| Plot {
        title: format!("{} ({})", s.name.replace('_', " "), s.unit),
        path: format!("plots/{}", s.name),
        quantity,
        reference: None,
    };
    let states = states
        .iter()
        .enumerate()
        .map(|(i, s)| plot(s, Quantity::State(i)));
    let inputs = inputs
        .iter()
        .enumerate()
        .map(|(i, s)| plot(s, Quantity::Input(i)));
    states.chain(inputs).collect()
}

/// A time-series view over telemetry signals: each plant's value of each signal is logged
/// at `<path>/<signal>/<label>`, and the view shows everything under `path`.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// Title with unit.
    pub title: &'static str,
    /// Entity path prefix.
    pub path: &'static str,
    /// The telemetry signals it shows.
    pub signals: &'static [&'static str],
}

/// Where telemetry that no view names is logged: `telemetry/<signal>/<label>`.
pub const TELEMETRY_PATH: &str = "telemetry";

/// Colour and width of a plant's series.
fn style(label: &str) -> (Rgba, f32) {
    match label {
        "physics" => (Rgba([0.2, 0.45, 0.9, 1.0]), 2.0),
        "model" => (Rgba([0.95, 0.5, 0.1, 1.0]), 1.5),
        "linear" => (Rgba([0.3, 0.7, 0.3, 1.0]), 1.0),
        _ => (Rgba([0.6, 0.3, 0.7, 1.0]), 1.0),
    }
}

/// The colour of a reference series.
const REFERENCE: Rgba = Rgba([0.3, 0.8, 0.45, 1.0]);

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
    rec.static_path("world/reference_path", &points, REFERENCE)
}

/// The analytic model's ghost colour.
pub const GHOST: Rgba = Rgba([0.95, 0.5, 0.1, 0.35]);

/// A robot's recording layout.
pub struct TwinRecording<'a> {
    /// The plots.
    pub plots: Vec<Plot>,
    /// The telemetry views.
    pub views: &'a [View],
    /// The robot's shapes (both the physics robot and the ghost), if it is drawn.
    pub shapes: Option<Vec<VisualShape>>,
    /// Labels of the twin's members, in order.
    pub labels: Vec<String>,
    /// An entity a second 3D view follows (for a robot that travels far, e.g. the
    /// quadrotor's `world/physics/base_link`).
    pub follow: Option<&'static str>,
}

impl TwinRecording<'_> {
    /// The entity path of a member's telemetry signal: under the view that names it, else
    /// under [`TELEMETRY_PATH`].
    fn telemetry_path(&self, signal: &str, label: &str) -> String {
        let prefix = self
            .views
            .iter()
            .find(|v| v.signals.contains(&signal))
            .map_or(TELEMETRY_PATH, |v| v.path);
        format!("{prefix}/{signal}/{label}")
    }

    /// Logs shapes, series styles and the blueprint.
    pub fn setup(&self, rec: &Recorder) -> Result<(), RecordError> {
        rec.z_up("world")?;
        if let Some(shapes) = &self.shapes {
            rec.log_robot_shapes("world/physics", shapes, VisualStyle::Solid)?;
            if self.labels.iter().any(|l| l == "model") {
                rec.log_robot_shapes("world/model", shapes, VisualStyle::Ghost(GHOST))?;
            }
        }
        for p in &self.plots {
            for label in &self.labels {
                let (color, width) = style(label);
                rec.style_series(&format!("{}/{label}", p.path), label, color, width)?;
            }
            if p.reference.is_some() {
                rec.style_series(
                    &format!("{}/reference", p.path),
                    "reference",
                    REFERENCE,
                    1.0,
                )?;
            }
        }
        for v in self.views {
            for signal in v.signals {
                for label in &self.labels {
                    let path = self.telemetry_path(signal, label);
                    rec.name_series(&path, &format!("{signal} ({label})"))?;
                }
            }
        }
        let mut plots: Vec<(&str, &str)> = self
            .plots
            .iter()
            .map(|p| (p.title.as_str(), p.path.as_str()))
            .collect();
        plots.extend(self.views.iter().map(|v| (v.title, v.path)));
        rec.send_blueprint(standard_blueprint(&plots, self.follow))
    }

    /// Logs one tick: every plot's sample for every member (and its reference from the
    /// first member), every member's telemetry (`telemetry[k]`: member `k`'s plant's, then
    /// its controller's), and the link poses of the physics robot and the model's ghost.
    pub fn log_tick(
        &self,
        rec: &Recorder,
        tick: &Tick,
        telemetry: &[Vec<(&'static str, f64)>],
    ) -> Result<(), RecordError> {
        rec.set_time(tick.time);
        for (k, m) in tick.members.iter().enumerate() {
            let (Some(x), Some(u)) = (m.trajectory.x.last(), m.trajectory.u.last()) else {
                continue;
            };
            let telemetry = telemetry.get(k).map_or(&[][..], |t| t.as_slice());
            for p in &self.plots {
                let v = match p.quantity {
                    Quantity::State(i) => x[i],
                    Quantity::Input(i) => u[i],
                };
                rec.scalar(&format!("{}/{}", p.path, m.label), v)?;
                let reference = p
                    .reference
                    .filter(|_| k == 0)
                    .and_then(|r| telemetry.iter().find(|(n, _)| *n == r));
                if let Some((_, v)) = reference {
                    rec.scalar(&format!("{}/reference", p.path), *v)?;
                }
            }
            for (name, v) in telemetry {
                rec.scalar(&self.telemetry_path(name, &m.label), *v)?;
            }
            if self.shapes.is_some() && (m.label == "physics" || m.label == "model") {
                rec.log_link_poses(&format!("world/{}", m.label), &m.plant.link_poses())?;
            }
        }
        Ok(())
    }
}
