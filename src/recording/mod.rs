//! Recording runs with Rerun: poses, loads and master switches to a viewer or an .rrd file.
//!
//! - [`schema`]: every entity path with its archetype and unit (the one place that names them).
//! - [`scene`]: the static scene from the URDF's visuals and the [`crate::platform::Platform`].
//! - [`cycle`]: the [`Recorder`], a [`crate::run::RunObserver`] that logs every control cycle on
//!   the `sim_time` and `cycle` timelines, plus the events.
//! - [`blueprint`]: the layout sent with the recording.
//! - [`sink`]: file, spawn, connect and serve sinks, the atomic .rrd write, serving a file.
//! - [`read`]: decoding an .rrd with rerun's own decoder.

pub mod blueprint;
pub mod cues;
pub mod cycle;
pub mod file;
pub mod read;
pub mod scene;
pub mod schema;
pub mod sink;
pub mod viewer;

use std::path::PathBuf;

pub use cycle::{Recorder, RecorderOptions, RunEnd};
pub use read::{summarize, EntitySummary, RrdSummary};
pub use scene::Scene;
pub use sink::{serve_file, Finished, ServeOptions, Session, SinkOptions};

/// Sends `values`, `width` per row, as scalars at `times` (columns: a whole series at once).
pub fn send_scalars(
    rec: &rerun::RecordingStream,
    entity: &str,
    times: impl IntoIterator<Item = rerun::TimeColumn>,
    width: usize,
    values: Vec<f64>,
) -> Result<(), RecordingError> {
    let rows = values.len() / width.max(1);
    if rows == 0 {
        return Ok(());
    }
    let c = rerun::Scalars::new(values).columns(std::iter::repeat_n(width, rows))?;
    rec.send_columns(entity, times, c)?;
    Ok(())
}

/// Errors of recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The URDF's visuals could not be read.
    #[error("{file}: {reason}")]
    Urdf {
        /// The URDF.
        file: String,
        /// Why.
        reason: String,
    },
    /// The .rrd file could not be written.
    #[error("recording {}: {reason}", path.display())]
    File {
        /// The target file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// An .rrd file could not be decoded.
    #[error("{}: not a valid recording: {reason}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The path given to read is not a regular file (a FIFO, a directory).
    #[error(transparent)]
    NotRegular(#[from] crate::input::NotRegularFile),
    /// The perception model refused the run's cues (its settings are checked before any run,
    /// so this names a trace that is not finite).
    #[error("the percepts of the run's cues")]
    Perception(#[from] crate::cueing::perception::PerceptionError),
    /// A viewer URL is malformed.
    #[error("--connect: {0}")]
    Url(String),
    /// The viewer could not be spawned.
    #[error("--spawn: cannot start a viewer (it needs `rerun` on the PATH and a display): {0}")]
    Spawn(String),
    /// The gRPC server or the web viewer could not be started.
    #[error("cannot serve on {0}")]
    Serve(String),
    /// Flushing the recording failed.
    #[error("flushing the recording: {0}")]
    Flush(String),
    /// The stream refused data.
    #[error("rerun: {0}")]
    Stream(#[from] rerun::RecordingStreamError),
    /// Data could not be serialised.
    #[error("rerun serialisation: {0}")]
    Serialize(#[from] rerun::SerializationError),
}
