//! A live run's cues in its recording: what was asked for and what was delivered, the
//! aircraft's attitude and the washout's tilt, logged as columns once the run is over (the
//! delivered cues are central differences, known one cycle late, and the whole trace is
//! cheaper to send at once than cycle by cycle).

use rerun::{RecordingStream, TimeColumn};

use super::schema as path;
use super::RecordingError;
use crate::cueing::perception::VestibularSettings;
use crate::live::cues::{delivered, percepts, CueTrace};
use crate::pose::Pose;

/// Logs `trace`, the cues delivered by the `actual` poses of the same cycles, what the pilot
/// perceives of both through `perception`, and `counts` (what a live run's gate and feed
/// counted) as an event at the last cycle.
pub fn log(
    rec: &RecordingStream,
    trace: &CueTrace,
    actual: &[Pose],
    period_s: f64,
    perception: &VestibularSettings,
    counts: Option<&str>,
) -> Result<(), RecordingError> {
    let n = trace.samples.len().min(actual.len());
    let last = n.saturating_sub(1);
    rec.set_time_sequence(path::TIMELINE_CYCLE, last as i64);
    rec.set_duration_secs(path::TIMELINE_SIM_TIME, last as f64 * period_s);
    if let Some(counts) = counts {
        rec.log(
            path::EVENTS_LIVE,
            &rerun::TextLog::new(counts).with_level(rerun::TextLogLevel::INFO),
        )?;
    }
    if n < 3 {
        return Ok(());
    }
    let times = |range: std::ops::Range<usize>| {
        let cycles: Vec<i64> = range.clone().map(|k| k as i64).collect();
        let secs: Vec<f64> = range.map(|k| k as f64 * period_s).collect();
        [
            TimeColumn::new_sequence(path::TIMELINE_CYCLE, cycles),
            TimeColumn::new_duration_secs(path::TIMELINE_SIM_TIME, secs),
        ]
    };
    let send = |entity: &str, range: std::ops::Range<usize>, width: usize, values: Vec<f64>| {
        super::send_scalars(rec, entity, times(range), width, values)
    };
    let s = &trace.samples[..n];
    let flat = |f: &dyn Fn(&crate::live::cues::CueSample) -> Vec<f64>| -> Vec<f64> {
        s.iter().flat_map(f).collect()
    };
    send(
        path::CUES_SPECIFIC_FORCE_DEMANDED,
        0..n,
        3,
        flat(&|c| c.specific_force_m_s2.to_vec()),
    )?;
    send(
        path::CUES_OMEGA_DEMANDED,
        0..n,
        3,
        flat(&|c| c.omega_rad_s.to_vec()),
    )?;
    send(
        path::CUES_AIRCRAFT_ATTITUDE,
        0..n,
        3,
        flat(&|c| c.aircraft_attitude_rad.to_vec()),
    )?;
    send(path::CUES_TILT, 0..n, 2, flat(&|c| c.tilt_rad.to_vec()))?;
    send(path::CUES_POSE_ARRIVED, 0..n, 6, flat(&|c| c.pose.to_vec()))?;
    let got = delivered(&actual[..n], period_s);
    send(
        path::CUES_SPECIFIC_FORCE_DELIVERED,
        1..1 + got.len(),
        3,
        got.iter().flat_map(|(f, _)| *f).collect(),
    )?;
    send(
        path::CUES_OMEGA_DELIVERED,
        1..1 + got.len(),
        3,
        got.iter().flat_map(|(_, w)| *w).collect(),
    )?;
    if let Some(p) = percepts(trace, &actual[..n], period_s, perception)? {
        for (entity, series) in [
            (path::CUES_PERCEIVED_AIRCRAFT, &p.aircraft),
            (path::CUES_PERCEIVED_PLATFORM, &p.platform),
        ] {
            let values = series.iter().flat_map(|x| x.channels()).collect();
            send(entity, 1..1 + series.len(), 6, values)?;
        }
    }
    Ok(())
}
