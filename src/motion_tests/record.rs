//! The motion tests in a Rerun recording: the frequency response of each degree of freedom
//! against frequency, each controller's turn-around trace, the step, and the results table.

use rerun::{RecordingStream, TimeColumn};

use super::{MotionTestsReport, DOFS};
use crate::recording::schema as path;
use crate::recording::{send_scalars as send, RecordingError};

/// Logs `report`.
pub fn log(rec: &RecordingStream, report: &MotionTestsReport) -> Result<(), RecordingError> {
    rec.log_static(
        path::MOTION_SUMMARY,
        &rerun::TextDocument::new(super::table::markdown(report))
            .with_media_type(rerun::MediaType::markdown()),
    )?;
    for (_, dof) in DOFS {
        let mut mine: Vec<_> = report
            .frequency_response
            .iter()
            .filter(|d| d.dof == dof)
            .collect();
        mine.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        let at = TimeColumn::new_sequence(
            path::TIMELINE_FREQUENCY,
            mine.iter().map(|d| path::centidecades(d.frequency_hz)),
        );
        let values = mine
            .iter()
            .flat_map(|d| [d.amplitude_ratio, d.phase_deg])
            .collect();
        send(rec, &path::motion_response(dof), [at], 2, values)?;
    }
    let traced = |entity: &str, trace: &[(f64, f64, f64)]| {
        let at = TimeColumn::new_duration_secs(path::TIMELINE_SIM_TIME, trace.iter().map(|r| r.0));
        send(
            rec,
            entity,
            [at],
            2,
            trace.iter().flat_map(|r| [r.1, r.2]).collect(),
        )
    };
    for ta in &report.turn_around {
        traced(&path::motion_turn_around(&ta.controller), &ta.trace)?;
    }
    traced(path::MOTION_STEP, &report.step_trace)
}
