//! Rerun recording for twinlab.
//!
//! A [`Recorder`] writes a headless `.rrd` file: a robot's link shapes (plain data, [`VisualShape`]) and
//! their poses over simulated time, a translucent "ghost" for an analytic model's robot,
//! scalar series with names and colours, and a blueprint that opens the file laid out.
//! Data reaches the file as it is logged (Rerun's file sink streams), so a run that stops
//! early leaves a readable recording of everything logged so far; [`Recorder::finish`]
//! flushes it. [`read_back`] decodes a recording and counts rows per entity, for tests and
//! for users who want to check a file without the viewer.

#![warn(missing_docs)]

mod readback;
mod recorder;
mod shapes;

pub use readback::{read_back, RecordingContents};
pub use recorder::{standard_blueprint, RecordError, Recorder, SIM_TIME};
pub use shapes::{Geometry, Rgba, VisualShape, VisualStyle};
