//! What a robot may have beyond its core ([`crate::Robot`]): each capability one group with
//! its own small trait, handed to the lab through [`Capabilities`], and absent unless the
//! robot says it has it.
//!
//! - [`Provenance`]: the files an experiment is built from and the seeds of its random
//!   numbers. Without it, summaries and manifests name none.
//! - [`Drawing`]: plots, telemetry views, a followed entity, the URDF drawn in 3D, the robot's
//!   own drawing. Without it, a recording has one plot per state and input and no 3D.
//! - [`Studies`]: linearisations, the validation report, a sweep's own figures of merit,
//!   notes on NaN metrics, what `bench` ran. Without it, `linearize` and `validate` say the
//!   robot has none, and a sweep scores one run.
//! - [`Environment`]: reset ranges, action levels and their inner loops, action limits,
//!   reward and termination. Without it, an environment starts where the scenario does, on
//!   the plant's own input, with `Q = I`.
//! - [`Fitting`]: fittable keys, the replay, its inputs, states, start and warm-up, first
//!   guesses, fits of other log formats. Without it, `identify` says the robot declares no
//!   fittable keys.
//! - [`Export`]: the MJCF export and the stage a second engine runs. Without it, `export
//!   mjcf` and the cross-check say the robot has none.
//! - [`UrdfGenerator`]: its URDF written from a parameter file. Without it, `generate-urdf`
//!   does not offer it.
//!
//! A robot gives the groups it has as trait objects on itself (or on a part of itself):
//!
//! ```text
//! fn capabilities(&self) -> Capabilities<'_> {
//!     Capabilities::default().drawing(self).studies(self)
//! }
//! ```

mod drawing;
mod environment;
mod export;
mod fitting;
mod generator;
mod provenance;
mod studies;

pub use drawing::Drawing;
pub use environment::Environment;
pub use export::Export;
pub use fitting::{Fitting, ReplayAt};
pub use generator::UrdfGenerator;
pub use provenance::Provenance;
pub use studies::Studies;

/// The groups a robot has, each `None` unless it has it ([`crate::Robot::capabilities`]).
#[derive(Clone, Copy, Default)]
pub struct Capabilities<'a> {
    /// The files and seeds an experiment is made of.
    pub provenance: Option<&'a dyn Provenance>,
    /// What a recording draws.
    pub drawing: Option<&'a dyn Drawing>,
    /// Linearisations, the validation report, sweep figures.
    pub studies: Option<&'a dyn Studies>,
    /// What an environment offers beyond the plant's own input.
    pub environment: Option<&'a dyn Environment>,
    /// What `identify` can fit, and how it replays a log.
    pub fitting: Option<&'a dyn Fitting>,
    /// The robot for a second engine.
    pub export: Option<&'a dyn Export>,
    /// Its URDF written from a parameter file.
    pub generator: Option<&'a dyn UrdfGenerator>,
}

impl<'a> Capabilities<'a> {
    /// With the provenance group `group`.
    pub fn provenance(self, group: &'a dyn Provenance) -> Self {
        Self {
            provenance: Some(group),
            ..self
        }
    }
    /// With the drawing group `group`.
    pub fn drawing(self, group: &'a dyn Drawing) -> Self {
        Self {
            drawing: Some(group),
            ..self
        }
    }
    /// With the studies group `group`.
    pub fn studies(self, group: &'a dyn Studies) -> Self {
        Self {
            studies: Some(group),
            ..self
        }
    }
    /// With the environment group `group`.
    pub fn environment(self, group: &'a dyn Environment) -> Self {
        Self {
            environment: Some(group),
            ..self
        }
    }
    /// With the fitting group `group`.
    pub fn fitting(self, group: &'a dyn Fitting) -> Self {
        Self {
            fitting: Some(group),
            ..self
        }
    }
    /// With the export group `group`.
    pub fn export(self, group: &'a dyn Export) -> Self {
        Self {
            export: Some(group),
            ..self
        }
    }
    /// With the URDF generator `group`.
    pub fn generator(self, group: &'a dyn UrdfGenerator) -> Self {
        Self {
            generator: Some(group),
            ..self
        }
    }
}
