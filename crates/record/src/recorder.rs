//! The recording stream and what twinlab logs into it.

use crate::shapes::{self, Rgba, VisualStyle};
use nalgebra::Isometry3;
use rerun::RecordingStream;
use std::path::{Path, PathBuf};
use twinlab_sim::UrdfModel;

/// The timeline every twinlab recording uses: simulated time in seconds.
pub const SIM_TIME: &str = "sim_time";

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created.
    #[error("{path}: cannot create recording: {message}")]
    Create {
        /// The file.
        path: PathBuf,
        /// Rerun's message.
        message: String,
    },
    /// Logging failed.
    #[error("{path}: cannot write to recording: {message}")]
    Log {
        /// The file.
        path: PathBuf,
        /// Rerun's message.
        message: String,
    },
}

/// A headless `.rrd` recording.
pub struct Recorder {
    rec: RecordingStream,
    path: PathBuf,
}

impl Recorder {
    /// Creates (truncates) the file at `path` and starts a recording for `app_id`.
    pub fn create(app_id: &'static str, path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| RecordError::Create {
                path: path.clone(),
                message: e.to_string(),
            })?;
        }
        let rec = rerun::RecordingStreamBuilder::new(app_id)
            .save(&path)
            .map_err(|e| RecordError::Create {
                path: path.clone(),
                message: e.to_string(),
            })?;
        Ok(Self { rec, path })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The underlying Rerun stream, for logging anything else.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    fn err(&self, e: impl std::fmt::Display) -> RecordError {
        RecordError::Log {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// Sets the current simulated time for what is logged next.
    pub fn set_time(&self, t: f64) {
        self.rec.set_duration_secs(SIM_TIME, t);
    }

    /// Logs a robot's URDF shapes (static) under `root`.
    pub fn log_robot_shapes(
        &self,
        root: &str,
        urdf: &UrdfModel,
        style: VisualStyle,
    ) -> Result<(), RecordError> {
        shapes::log_urdf_visuals(&self.rec, root, urdf, style).map_err(|e| self.err(e))
    }

    /// Logs link poses (world frame) at the current time under `root/<link>`.
    pub fn log_link_poses(
        &self,
        root: &str,
        poses: &[(String, Isometry3<f64>)],
    ) -> Result<(), RecordError> {
        for (name, pose) in poses {
            self.rec
                .log(format!("{root}/{name}"), &shapes::transform(pose))
                .map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    /// Names and colours a scalar series (static, once per series).
    pub fn style_series(
        &self,
        path: &str,
        name: &str,
        color: Rgba,
        width: f32,
    ) -> Result<(), RecordError> {
        self.rec
            .log_static(
                path,
                &rerun::SeriesLines::new()
                    .with_names([name])
                    .with_colors([color.to_rerun()])
                    .with_widths([width]),
            )
            .map_err(|e| self.err(e))
    }

    /// Logs one scalar sample at the current time.
    pub fn scalar(&self, path: &str, value: f64) -> Result<(), RecordError> {
        self.rec
            .log(path, &rerun::Scalars::single(value))
            .map_err(|e| self.err(e))
    }

    /// Logs a static 3D polyline, e.g. a reference path.
    pub fn static_path(
        &self,
        path: &str,
        points: &[[f32; 3]],
        color: Rgba,
    ) -> Result<(), RecordError> {
        self.rec
            .log_static(
                path,
                &rerun::LineStrips3D::new([points.to_vec()]).with_colors([color.to_rerun()]),
            )
            .map_err(|e| self.err(e))
    }

    /// Logs a Markdown document (static), e.g. the run's summary.
    pub fn markdown(&self, path: &str, text: &str) -> Result<(), RecordError> {
        self.rec
            .log_static(path, &rerun::TextDocument::from_markdown(text))
            .map_err(|e| self.err(e))
    }

    /// Sends a blueprint that becomes the default layout of the recording.
    pub fn send_blueprint(
        &self,
        blueprint: rerun::blueprint::Blueprint,
    ) -> Result<(), RecordError> {
        blueprint
            .send(
                &self.rec,
                rerun::blueprint::BlueprintActivation {
                    make_active: true,
                    make_default: true,
                },
            )
            .map_err(|e| self.err(e))
    }

    /// Flushes everything to disk. Dropping a recorder flushes too; this reports errors.
    pub fn finish(self) -> Result<PathBuf, RecordError> {
        self.rec.flush_blocking().map_err(|e| self.err(e))?;
        Ok(self.path)
    }
}

/// A blueprint with a 3D view of `world` on the left and one time-series plot per
/// `(title, entity-path prefix)` stacked on the right.
pub fn standard_blueprint(plots: &[(&str, &str)]) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, ContainerLike, Horizontal, Spatial3DView, TimeSeriesView, Vertical,
    };
    let views: Vec<ContainerLike> = plots
        .iter()
        .map(|(title, origin)| TimeSeriesView::new(*title).with_origin(*origin).into())
        .collect();
    Blueprint::new(Horizontal::new([
        Spatial3DView::new("robot").with_origin("world").into(),
        Vertical::new(views).into(),
    ]))
}
