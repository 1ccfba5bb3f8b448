//! An OMCT in a Rerun recording: each test's gain and phase against frequency beside the
//! washout's own, each run's fitted window (input, output, fit), and the results table.
//!
//! The runs are logged in test-major order once they are all done, whatever order the threads
//! finished them in, so the same OMCT gives the same recording.

use rerun::{RecordingStream, TimeColumn};

use super::expected::direct_response;
use super::{OmctPoint, OmctTest};
use crate::config::Config;
use crate::recording::schema as path;
use crate::recording::{send_scalars as send, RecordingError};

/// One run's fitted window, kept for the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RunWindow {
    /// The test.
    pub test: OmctTest,
    /// The frequency (rad/s).
    pub omega_rad_s: f64,
    /// Time (s), input, output, fitted output.
    pub samples: Vec<[f64; 4]>,
}

/// Logs the results of `points` (run on `config`) and the `windows` of their runs.
pub fn log(
    rec: &RecordingStream,
    config: &Config,
    points: &[OmctPoint],
    windows: &[RunWindow],
) -> Result<(), RecordingError> {
    rec.log_static(
        path::OMCT_SUMMARY,
        &rerun::TextDocument::new(super::table::markdown(config, points))
            .with_media_type(rerun::MediaType::markdown()),
    )?;
    let mut tests: Vec<OmctTest> = Vec::new();
    for p in points {
        if !tests.contains(&p.test) {
            tests.push(p.test);
        }
    }
    let period = config.run.control_period_s;
    let m = config.live.lookahead_periods;
    for test in tests {
        let mut mine: Vec<&OmctPoint> = points.iter().filter(|p| p.test == test).collect();
        mine.sort_by(|a, b| a.omega_rad_s.total_cmp(&b.omega_rad_s));
        let at = || {
            TimeColumn::new_sequence(
                path::TIMELINE_FREQUENCY,
                mine.iter().map(|p| path::centidecades(p.omega_rad_s)),
            )
        };
        let measured: Vec<f64> = mine.iter().flat_map(|p| [p.gain, p.phase_deg]).collect();
        send(rec, &path::omct_response(test.name()), [at()], 2, measured)?;
        let expected: Option<Vec<f64>> = mine
            .iter()
            .map(|p| {
                direct_response(test, &config.cueing, p.omega_rad_s, period, m)
                    .map(|h| [h.norm(), h.arg().to_degrees()])
            })
            .collect::<Option<Vec<_>>>()
            .map(|v| v.concat());
        if let Some(e) = expected {
            send(rec, &path::omct_expected(test.name()), [at()], 2, e)?;
        }
    }
    for w in windows {
        let times =
            TimeColumn::new_duration_secs(path::TIMELINE_SIM_TIME, w.samples.iter().map(|s| s[0]));
        let values = w.samples.iter().flat_map(|s| [s[1], s[2], s[3]]).collect();
        send(
            rec,
            &path::omct_run(w.test.name(), w.omega_rad_s),
            [times],
            3,
            values,
        )?;
    }
    Ok(())
}
