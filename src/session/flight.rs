//! What a flight run (`motion.source = "flight_csv"`) knows beyond any run's metrics: the
//! pilot's cues judged as a live run judges them, against the log the cueing ran over, so
//! that `sp120 run` on a flight and `sp120 live --source csv:` on the same log report the
//! same kind of numbers.

use serde::Serialize;

use super::SessionError;
use crate::cueing::perception::PerceptionMetrics;
use crate::live::cues::{evaluate, perceive, workspace_use, CueThresholds};
use crate::live::{CueTrace, DeliveredTrace, PilotCues};
use crate::platform::AXES;
use crate::scenario::{FlightTrace, Scenario};

/// A flight run's cues (the summary's `flight`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightFacts {
    /// What the cueing asked the platform for against what it delivered (the cueing's own
    /// output, after its scale and limits).
    pub demanded_vs_delivered: PilotCues,
    /// What the pilot perceives of the aircraft against what the pilot perceives of the
    /// platform, through the vestibular model (`[perception]`); `None` for a run too short.
    pub perceived: Option<PerceptionMetrics>,
    /// The largest share of any slider's stroke the run swept.
    pub workspace_use: f64,
}

/// The log's demand at the run's cycles: the aircraft at the wall-clock time of each cycle,
/// so that a controller that slows the replay is judged by what the pilot felt when.
pub fn demand_at_cycles(scenario: &Scenario, flight: &FlightTrace, cycles: usize) -> CueTrace {
    flight.trace.at_cycles(
        flight.period_s,
        scenario.config.run.control_period_s,
        cycles,
    )
}

/// The cues of a flight run whose cockpit went through `delivered`.
pub(super) fn facts(
    scenario: &Scenario,
    flight: &FlightTrace,
    delivered: &DeliveredTrace,
) -> Result<FlightFacts, SessionError> {
    let period_s = scenario.config.run.control_period_s;
    let demand = demand_at_cycles(scenario, flight, delivered.poses.len());
    let live = &scenario.config.live;
    let thresholds = CueThresholds {
        specific_force_m_s2: live.false_cue_specific_force_m_s2,
        omega_rad_s: live.false_cue_omega_rad_s,
        max_delay_s: live.max_delay_s,
    };
    let strokes_m: [[f64; 2]; AXES] =
        std::array::from_fn(|i| scenario.platform.sliders[i].stroke_m);
    Ok(FlightFacts {
        demanded_vs_delivered: evaluate(&demand, &delivered.poses, period_s, &thresholds),
        perceived: perceive(
            &demand,
            &delivered.poses,
            period_s,
            &scenario.config.perception,
        )?,
        workspace_use: workspace_use(&delivered.sliders_m, &strokes_m),
    })
}
