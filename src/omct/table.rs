//! The OMCT's results as a Markdown table, with the washout's own response beside each direct
//! test: what `sp120 omct` prints and what its recording shows.

use std::fmt::Write as _;

use super::expected::{chain_deviation, direct_response};
use super::OmctPoint;
use crate::config::Config;

/// The table of `points`, run on `config`, with a summary line of the direct tests' deviation
/// from the washout.
pub fn markdown(config: &Config, points: &[OmctPoint]) -> String {
    let period = config.run.control_period_s;
    let m = config.live.lookahead_periods;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "OMCT: controller {}, look-ahead M = {m}, {} runs\n",
        config.controller.kind,
        points.len()
    );
    s.push_str(
        "| test | w (rad/s) | gain | phase (deg) | residual | washout TF gain | TF phase (deg) |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|\n");
    for p in points {
        let tf = direct_response(p.test, &config.cueing, p.omega_rad_s, period, m);
        let (g, ph) = tf.map_or((String::new(), String::new()), |h| {
            (
                format!("{:.4}", h.norm()),
                format!("{:.1}", h.arg().to_degrees()),
            )
        });
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.4} | {:.1} | {:.3} | {g} | {ph} |",
            p.test.name(),
            p.omega_rad_s,
            p.gain,
            p.phase_deg,
            p.residual
        );
    }
    if let Some((gain, phase)) = chain_deviation(points, &config.cueing, period, m) {
        let _ = writeln!(
            s,
            "\ndirect tests against the washout's own response: RMS gain deviation {:.2} %, mean phase difference at 6 rad/s and up {phase:+.2} deg",
            100.0 * gain
        );
    }
    s
}
