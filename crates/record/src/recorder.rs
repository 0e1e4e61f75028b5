//! The recording stream and what twinlab logs into it.

use crate::shapes::{self, Rgba, VisualShape, VisualStyle};
use nalgebra::Isometry3;
use rerun::RecordingStream;
use std::path::{Path, PathBuf};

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

/// Samples of one entity waiting to be sent as columns.
#[derive(Default)]
struct Pending {
    times: Vec<f64>,
    scalars: Vec<f64>,
    translations: Vec<[f32; 3]>,
    quaternions: Vec<rerun::Quaternion>,
}

/// How many samples of an entity are gathered before they are sent as one column chunk.
///
/// The file's footer (which `rerun rrd verify` reads) keeps an entry per chunk in memory
/// until the recording is finished, so the chunk count sets how memory grows with a run's
/// duration: at 200 samples a chunk, the ballbot's 50 Hz recording grew the peak RSS by
/// 53 MB from 600 s to 3,600 s of simulated time; at 2,000 by a tenth of that
/// (`bench/run_memory.sh`). A batch of 2,000 holds at most 2,000 samples per entity in
/// memory (the most a hard kill can lose of the file).
const BATCH: usize = 2000;

/// A headless `.rrd` recording.
///
/// Time series (scalars and link poses) are gathered per entity and sent as columns every
/// 2,000 samples: one serialisation per batch instead of one per sample, which makes 100 Hz
/// recording cost a few percent of a run. Pending samples are sent by [`Recorder::finish`]
/// and when the recorder is dropped (also while a panic unwinds), so a run that stops early
/// still leaves everything it computed in the file.
pub struct Recorder {
    rec: RecordingStream,
    path: PathBuf,
    now: std::cell::Cell<f64>,
    pending: std::cell::RefCell<std::collections::BTreeMap<String, Pending>>,
}

impl Recorder {
    /// Creates (truncates) the file at `path` and starts a recording for `app_id`.
    pub fn create(app_id: &str, path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| RecordError::Create {
                path: path.clone(),
                message: e.to_string(),
            })?;
        }
        let rec =
            rerun::RecordingStreamBuilder::new(re_log_types::ApplicationId::new_or_unknown(app_id))
                .save(&path)
                .map_err(|e| RecordError::Create {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
        Ok(Self {
            rec,
            path,
            now: std::cell::Cell::new(0.0),
            pending: Default::default(),
        })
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
        self.now.set(t);
        self.rec.set_duration_secs(SIM_TIME, t);
    }

    fn send_entity(&self, path: &str, p: Pending) -> Result<(), RecordError> {
        if p.times.is_empty() {
            return Ok(());
        }
        let time = re_chunk::TimeColumn::new_duration_secs(SIM_TIME, p.times);
        if !p.scalars.is_empty() {
            let cols = rerun::Scalars::new(p.scalars)
                .columns_of_unit_batches()
                .map_err(|e| self.err(e))?;
            self.rec
                .send_columns(path, [time], cols)
                .map_err(|e| self.err(e))
        } else {
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(p.translations)
                .with_many_quaternion(p.quaternions)
                .columns_of_unit_batches()
                .map_err(|e| self.err(e))?;
            self.rec
                .send_columns(path, [time], cols)
                .map_err(|e| self.err(e))
        }
    }

    fn push(&self, path: &str, add: impl FnOnce(&mut Pending)) -> Result<(), RecordError> {
        let full = {
            let mut map = self.pending.borrow_mut();
            let p = map.entry(path.to_string()).or_default();
            p.times.push(self.now.get());
            add(p);
            if p.times.len() >= BATCH {
                Some(std::mem::take(p))
            } else {
                None
            }
        };
        match full {
            Some(p) => self.send_entity(path, p),
            None => Ok(()),
        }
    }

    /// Sends every pending sample.
    pub fn flush_pending(&self) -> Result<(), RecordError> {
        let all = std::mem::take(&mut *self.pending.borrow_mut());
        for (path, p) in all {
            self.send_entity(&path, p)?;
        }
        Ok(())
    }

    /// Logs a robot's shapes (static) under `root`.
    pub fn log_robot_shapes(
        &self,
        root: &str,
        shapes: &[VisualShape],
        style: VisualStyle,
    ) -> Result<(), RecordError> {
        shapes::log_visuals(&self.rec, root, shapes, style).map_err(|e| self.err(e))
    }

    /// Logs link poses (world frame) at the current time under `root/<link>`.
    pub fn log_link_poses(
        &self,
        root: &str,
        poses: &[(String, Isometry3<f64>)],
    ) -> Result<(), RecordError> {
        for (name, pose) in poses {
            let t = pose.translation.vector;
            let q = pose.rotation.coords;
            self.push(&format!("{root}/{name}"), |p| {
                p.translations.push([t.x as f32, t.y as f32, t.z as f32]);
                p.quaternions.push(rerun::Quaternion::from_xyzw([
                    q.x as f32, q.y as f32, q.z as f32, q.w as f32,
                ]));
            })?;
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

    /// Names a scalar series (static, once per series), leaving its colour to the viewer.
    pub fn name_series(&self, path: &str, name: &str) -> Result<(), RecordError> {
        self.rec
            .log_static(path, &rerun::SeriesLines::new().with_names([name]))
            .map_err(|e| self.err(e))
    }

    /// Logs one scalar sample at the current time.
    pub fn scalar(&self, path: &str, value: f64) -> Result<(), RecordError> {
        self.push(path, |p| p.scalars.push(value))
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

    /// Declares `path` (the world) right-handed with z up, so the viewer's camera and grid
    /// match the URDF's frames.
    pub fn z_up(&self, path: &str) -> Result<(), RecordError> {
        self.rec
            .log_static(path, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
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
        self.flush_pending()?;
        self.rec.flush_blocking().map_err(|e| self.err(e))?;
        Ok(self.path.clone())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // Nothing computed is lost: pending samples go to the file even on an early exit.
        let _ = self.flush_pending();
        let _ = self.rec.flush_blocking();
    }
}

/// The default layout: on the left a 3D view of `world` (and, with `follow`, a second 3D
/// view whose origin is that moving entity, so the camera rides with the robot); on the
/// right one time-series plot per `(title, entity-path prefix)`, stacked when there are few
/// and in a two-column grid when there are more than four, so that each stays readable.
pub fn standard_blueprint(
    plots: &[(&str, &str)],
    follow: Option<&str>,
) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, TimeSeriesView, Vertical,
    };
    let views: Vec<ContainerLike> = plots
        .iter()
        .map(|(title, origin)| TimeSeriesView::new(*title).with_origin(*origin).into())
        .collect();
    let plots: ContainerLike = if views.len() > 4 {
        Grid::new(views).with_grid_columns(2).into()
    } else {
        Vertical::new(views).into()
    };
    let overview: ContainerLike = Spatial3DView::new("robot").with_origin("world").into();
    let scene: ContainerLike = match follow {
        Some(entity) => Vertical::new([
            overview,
            Spatial3DView::new("following the robot")
                .with_origin(entity)
                .into(),
        ])
        .into(),
        None => overview,
    };
    Blueprint::new(Horizontal::new([scene, plots]).with_column_shares([0.45, 0.55]))
}
