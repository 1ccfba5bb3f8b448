//! The motion tests' plots: the frequency responses, each controller's turn-around and the
//! step.

use super::{MotionTestsReport, DOFS};

/// The plots of `report`: the frequency responses (amplitude ratio and phase of every degree
/// of freedom), each controller's turn-around trace, and the step.
pub fn plots(report: &MotionTestsReport) -> Vec<(String, crate::report::plot::LinePlot)> {
    use crate::report::plot::{controller_colour, LinePlot, Scale, Series};
    let mut gain = LinePlot::new(
        format!(
            "platform frequency response ({}): amplitude ratio",
            report.controller
        ),
        "frequency (Hz)",
        "actual / planned",
    )
    .x_scale(Scale::Log10);
    let mut phase = LinePlot::new(
        format!("platform frequency response ({}): phase", report.controller),
        "frequency (Hz)",
        "actual - planned (deg)",
    )
    .x_scale(Scale::Log10);
    for (_, name) in DOFS {
        let pts: Vec<&super::DofResponse> = report
            .frequency_response
            .iter()
            .filter(|r| r.dof == name)
            .collect();
        gain.series.push(Series::line(
            name,
            pts.iter()
                .map(|r| (r.frequency_hz, r.amplitude_ratio))
                .collect(),
        ));
        phase.series.push(Series::line(
            name,
            pts.iter().map(|r| (r.frequency_hz, r.phase_deg)).collect(),
        ));
    }
    let mut out = vec![
        ("motion_frequency_gain.png".to_string(), gain),
        ("motion_frequency_phase.png".to_string(), phase),
    ];
    for ta in &report.turn_around {
        let mut p = LinePlot::new(
            format!(
                "turn-around ({}): bump {:.3} m/s^2",
                ta.controller, ta.bump_m_s2
            ),
            "time (s)",
            "surge acceleration of G (m/s^2)",
        );
        p.series.push(Series::line(
            "planned",
            ta.trace.iter().map(|r| (r.0, r.1)).collect(),
        ));
        p.series.push(
            Series::line("actual", ta.trace.iter().map(|r| (r.0, r.2)).collect())
                .with_color(controller_colour(&ta.controller)),
        );
        out.push((
            format!("motion_turn_around_{}.png", ta.controller.replace(':', "_")),
            p,
        ));
    }
    let mut step = LinePlot::new(
        format!(
            "acceleration step ({}): transport delay {:.1} ms",
            report.controller,
            1e3 * report.transport_delay_s.value
        ),
        "time (s)",
        "heave offset (m)",
    );
    step.series.push(Series::line(
        "planned",
        report.step_trace.iter().map(|r| (r.0, r.1)).collect(),
    ));
    step.series.push(Series::line(
        "actual",
        report.step_trace.iter().map(|r| (r.0, r.2)).collect(),
    ));
    out.push(("motion_step.png".to_string(), step));
    out
}
