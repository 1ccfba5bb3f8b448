//! The motion tests' results as Markdown: what `sp120 motion-tests` prints and what its
//! recording shows.

use std::fmt::Write as _;

use super::MotionTestsReport;

/// The tables and verdicts of `r`.
pub fn markdown(r: &MotionTestsReport) -> String {
    let verdict = |pass: bool| if pass { "pass" } else { "FAIL" };
    let mut s = String::new();
    let _ = writeln!(s, "motion-system tests, controller {}\n", r.controller);
    s.push_str("| dof | f (Hz) | amplitude | amplitude ratio | phase (deg) | residual |\n");
    s.push_str("|---|---|---|---|---|---|\n");
    for d in &r.frequency_response {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {:.2} | {:.4} |",
            d.dof, d.frequency_hz, d.amplitude, d.amplitude_ratio, d.phase_deg, d.residual
        );
    }
    s.push_str("\n| controller | turn-around bump (m/s^2) | elsewhere (m/s^2) |\n");
    s.push_str("|---|---|---|\n");
    for t in &r.turn_around {
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.4} |",
            t.controller, t.bump_m_s2, t.elsewhere_m_s2
        );
    }
    let _ = writeln!(
        s,
        "\nleg balance (0.5 Hz heave): amplitude spread {:.3} %, phase spread {:.3} deg",
        r.leg_balance.amplitude_spread_percent, r.leg_balance.phase_spread_deg
    );
    let _ = writeln!(
        s,
        "repeatability: {:.2e} g (limit {} g): {}",
        r.repeatability_g.value,
        r.repeatability_g.limit,
        verdict(r.repeatability_g.pass)
    );
    let _ = writeln!(
        s,
        "transport delay: {:.1} ms (limit {:.0} ms): {}",
        1e3 * r.transport_delay_s.value,
        1e3 * r.transport_delay_s.limit,
        verdict(r.transport_delay_s.pass)
    );
    s
}
