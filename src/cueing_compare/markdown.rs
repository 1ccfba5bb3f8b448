//! `comparison.md`: the tables of a comparison, computed from its rows alone (what
//! `comparison.csv` and `omct.csv` hold), so that the committed report regenerates from the
//! committed files.

use std::fmt::Write as _;

use super::table::{FlightRow, OmctRow};
use crate::cueing::perception::CHANNEL_NAMES;
use crate::stats::{mcnemar_exact_p, median, sign_test_p};

/// The sets in the order of the tables.
const SETS: [&str; 3] = ["training", "held-out", "other"];

/// An OMCT fit whose residual is past this is marked in the table.
const RESIDUAL_MARK: f64 = 0.1;

/// Channel units, in [`CHANNEL_NAMES`] order.
const UNITS: [&str; 6] = ["m/s^2", "m/s^2", "m/s^2", "rad/s", "rad/s", "rad/s"];

/// `x` to four significant digits; an infinite value (a trip ranked worst) as `trip`.
fn sig(x: f64) -> String {
    if x.is_infinite() {
        return "trip".into();
    }
    if x.is_nan() {
        return "-".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..=5).contains(&mag) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - mag).max(0) as usize;
    format!("{x:.decimals$}")
}

fn p_value(p: f64) -> String {
    format!("{p:.3}")
}

/// The labels of `items` in order of first appearance.
pub(super) fn ordered<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for i in items {
        if !out.contains(&i) {
            out.push(i);
        }
    }
    out
}

struct View<'a> {
    rows: &'a [FlightRow],
    presets: Vec<&'a str>,
    flights: Vec<&'a str>,
    sets: Vec<&'static str>,
}

impl<'a> View<'a> {
    fn new(rows: &'a [FlightRow], omct: &'a [OmctRow]) -> Self {
        let presets = ordered(
            rows.iter()
                .map(|r| r.preset.as_str())
                .chain(omct.iter().map(|r| r.preset.as_str())),
        );
        let flights = ordered(rows.iter().map(|r| r.flight.as_str()));
        let sets = SETS
            .into_iter()
            .filter(|s| rows.iter().any(|r| r.set == *s))
            .collect();
        Self {
            rows,
            presets,
            flights,
            sets,
        }
    }

    fn of(&self, preset: &str, set: Option<&str>) -> Vec<&'a FlightRow> {
        self.rows
            .iter()
            .filter(|r| r.preset == preset && set.is_none_or(|s| r.set == s))
            .collect()
    }

    fn row(&self, preset: &str, flight: &str) -> Option<&'a FlightRow> {
        self.rows
            .iter()
            .find(|r| r.preset == preset && r.flight == flight)
    }
}

/// The median over `rows` of `f`, a tripped run counting as worst (+inf); `NaN` for none.
pub(super) fn median_trips_worst(
    rows: &[&FlightRow],
    f: impl Fn(&FlightRow) -> Option<f64>,
) -> f64 {
    let mut v: Vec<f64> = rows
        .iter()
        .filter_map(|r| {
            if r.completed() {
                f(r)
            } else {
                Some(f64::INFINITY)
            }
        })
        .collect();
    median(&mut v)
}

/// The median over the completed runs of `rows` of `f`; `NaN` for none.
fn median_completed(rows: &[&FlightRow], f: impl Fn(&FlightRow) -> Option<f64>) -> f64 {
    let mut v: Vec<f64> = rows
        .iter()
        .filter(|r| r.completed())
        .filter_map(|r| f(r))
        .collect();
    median(&mut v)
}

fn intro(s: &mut String, v: &View<'_>, omct: &[OmctRow]) {
    let list = |items: &[&str]| {
        items
            .iter()
            .map(|i| format!("`{i}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let plants = ordered(v.rows.iter().map(|r| r.plant.as_str()));
    let controllers = ordered(v.rows.iter().map(|r| r.controller.as_str()));
    let _ = writeln!(
        s,
        "Presets {} (each paired against the first), on the {} plant through the {} \
         controller, live as fast as the machine goes.",
        list(&v.presets),
        plants.join(" and "),
        controllers.join(" and ")
    );
    for set in &v.sets {
        let flights: Vec<String> = v
            .flights
            .iter()
            .filter_map(|f| v.rows.iter().find(|r| r.flight == *f && r.set == *set))
            .map(|r| format!("`{}` ({} s)", r.flight, r.flight_s))
            .collect();
        let _ = writeln!(s, "{} flights: {}.", title(set), flights.join(", "));
    }
    let tests = ordered(omct.iter().map(|r| r.test.as_str()));
    let mut ws: Vec<f64> = Vec::new();
    for r in omct {
        if !ws.contains(&r.omega_rad_s) {
            ws.push(r.omega_rad_s);
        }
    }
    let ws: Vec<String> = ws.iter().map(|w| w.to_string()).collect();
    let _ = writeln!(
        s,
        "OMCT: {} at {} rad/s.\n",
        tests.join(", "),
        ws.join(", ")
    );
}

fn title(set: &str) -> &'static str {
    match set {
        "training" => "Training",
        "held-out" => "Held-out",
        _ => "Other",
    }
}

fn perceived_tables(s: &mut String, v: &View<'_>) {
    s.push_str(
        "**Perceived error.** Per preset and set of flights, the median over the flights of \
         the RMS error between what the pilot perceives in the aircraft and on the platform \
         (the vestibular model of `[perception]`), per channel; a run that tripped ranks \
         worst (`trip` where it is the median).\n\n",
    );
    let head: Vec<String> = CHANNEL_NAMES
        .iter()
        .zip(UNITS)
        .map(|(c, u)| format!("{c} ({u})"))
        .collect();
    let _ = writeln!(
        s,
        "| preset | flights | trips | {} |\n|---|---|---|{}",
        head.join(" | "),
        "---|".repeat(6)
    );
    for p in &v.presets {
        for set in &v.sets {
            let rows = v.of(p, Some(set));
            let trips = rows.iter().filter(|r| !r.completed()).count();
            let cells: Vec<String> = (0..6)
                .map(|c| {
                    sig(median_trips_worst(&rows, |r| {
                        r.perceived.map(|x| x.rms_error[c])
                    }))
                })
                .collect();
            let _ = writeln!(
                s,
                "| {p} | {set} ({}) | {trips} | {} |",
                rows.len(),
                cells.join(" | ")
            );
        }
    }
    s.push_str(
        "\n**False cues.** The median over the flights of the share of samples (%) where the \
         platform gives a percept above threshold that the aircraft does not, or of the other \
         sign.\n\n",
    );
    let _ = writeln!(
        s,
        "| preset | flights | {} |\n|---|---|{}",
        CHANNEL_NAMES.join(" | "),
        "---|".repeat(6)
    );
    for p in &v.presets {
        for set in &v.sets {
            let rows = v.of(p, Some(set));
            let cells: Vec<String> = (0..6)
                .map(|c| {
                    let m = median_trips_worst(&rows, |r| {
                        r.perceived.map(|x| 100.0 * x.false_cue_share[c])
                    });
                    if m.is_finite() {
                        format!("{m:.2}")
                    } else {
                        sig(m)
                    }
                })
                .collect();
            let _ = writeln!(s, "| {p} | {set} | {} |", cells.join(" | "));
        }
    }
}

fn platform_table(s: &mut String, v: &View<'_>) {
    s.push_str(
        "\n**Workspace, delay, tracking.** Medians over the flights that completed: the \
         largest share of any slider's stroke swept, the transport delay (the lag at which the \
         delivered pose best matches the cue as it arrived), the ECAM's RMS attitude error \
         against its plan (the three angles' root mean square); the MPC's fallbacks to the \
         washout over all its periods.\n\n",
    );
    s.push_str(
        "| preset | flights | completed | workspace use (%) | transport delay (ms) | RMS attitude error (rad) | MPC fallbacks |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for p in &v.presets {
        for set in &v.sets {
            let rows = v.of(p, Some(set));
            let done = rows.iter().filter(|r| r.completed()).count();
            let ws = median_completed(&rows, |r| r.workspace_use.map(|x| 100.0 * x));
            let delay = median_completed(&rows, |r| r.transport_delay_s.map(|x| 1e3 * x));
            let att = median_completed(&rows, FlightRow::attitude_rms_rad);
            let mpc: Vec<[u64; 3]> = rows.iter().filter_map(|r| r.mpc).collect();
            let fallbacks = if mpc.is_empty() {
                "-".to_string()
            } else {
                let (f, n) = mpc.iter().fold((0, 0), |(f, n), m| (f + m[1], n + m[0]));
                format!("{f} of {n}")
            };
            let fmt1 = |x: f64| {
                if x.is_nan() {
                    "-".into()
                } else {
                    format!("{x:.1}")
                }
            };
            let att = if att.is_nan() {
                "-".into()
            } else {
                format!("{att:.3e}")
            };
            let _ = writeln!(
                s,
                "| {p} | {set} | {done} of {} | {} | {} | {att} | {fallbacks} |",
                rows.len(),
                fmt1(ws),
                fmt1(delay)
            );
        }
    }
}

fn runs_table(s: &mut String, v: &View<'_>) {
    s.push_str("\n**Runs.** How each run ended (the supervisor's trip, when and why).\n\n");
    let _ = writeln!(
        s,
        "| flight | set | {} |\n|---|---|{}",
        v.presets.join(" | "),
        "---|".repeat(v.presets.len())
    );
    for f in &v.flights {
        let set = v
            .rows
            .iter()
            .find(|r| r.flight == *f)
            .map_or("", |r| r.set.as_str());
        let cells: Vec<String> = v
            .presets
            .iter()
            .map(|p| match v.row(p, f) {
                None => "-".into(),
                Some(r) if r.completed() => "completed".into(),
                Some(r) => {
                    let at = r
                        .trip_time_s
                        .map_or_else(String::new, |t| format!(" at {t:.2} s"));
                    let why = r.trip_kind.clone().unwrap_or_default();
                    let axis = r
                        .trip_axis
                        .map_or_else(String::new, |a| format!(", axis {a}"));
                    format!("tripped{at} ({why}{axis})")
                }
            })
            .collect();
        let _ = writeln!(s, "| {f} | {set} | {} |", cells.join(" | "));
    }
}

/// Win, loss or tie of `a` against `base` on one flight, by `f` (lower is better): a run
/// that tripped loses to one that completed, two that tripped tie.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Score {
    Win,
    Loss,
    Tie,
}

fn score(a: &FlightRow, base: &FlightRow, f: &dyn Fn(&FlightRow) -> Option<f64>) -> Score {
    match (a.completed(), base.completed()) {
        (false, true) => Score::Loss,
        (true, false) => Score::Win,
        (false, false) => Score::Tie,
        (true, true) => match (f(a), f(base)) {
            (Some(x), Some(y)) if x < y => Score::Win,
            (Some(x), Some(y)) if x > y => Score::Loss,
            _ => Score::Tie,
        },
    }
}

fn count(scores: &[Score]) -> [usize; 3] {
    [Score::Win, Score::Loss, Score::Tie].map(|k| scores.iter().filter(|s| **s == k).count())
}

/// A per-flight metric of the paired table (lower is better).
type Metric = Box<dyn Fn(&FlightRow) -> Option<f64>>;

fn paired_tables(s: &mut String, v: &View<'_>) {
    let Some((base, others)) = v.presets.split_first() else {
        return;
    };
    if others.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n**Paired against `{base}`.** Per flight, a win is a lower perceived RMS error than \
         `{base}`'s on the same flight (for `attitude`, a lower RMS attitude error of the \
         ECAM); a run that tripped loses to one that completed on every channel and two that \
         tripped tie. Wins/losses/ties per set, and the exact two-sided sign test over all \
         the flights (ties left out).\n"
    );
    let sets: Vec<String> = v.sets.iter().map(|x| format!("{x} W/L/T")).collect();
    let _ = writeln!(
        s,
        "| preset | channel | {} | all W/L/T | sign test p |\n|---|---|{}---|---|",
        sets.join(" | "),
        "---|".repeat(sets.len())
    );
    let metrics: Vec<(String, Metric)> = (0..6)
        .map(|c| {
            let f: Metric = Box::new(move |r: &FlightRow| r.perceived.map(|x| x.rms_error[c]));
            (CHANNEL_NAMES[c].to_string(), f)
        })
        .chain(std::iter::once((
            "attitude".to_string(),
            Box::new(FlightRow::attitude_rms_rad) as Metric,
        )))
        .collect();
    for p in others {
        for (name, f) in &metrics {
            let scores = |set: Option<&str>| -> Vec<Score> {
                v.of(p, set)
                    .iter()
                    .filter_map(|a| v.row(base, &a.flight).map(|b| score(a, b, f.as_ref())))
                    .collect()
            };
            let per_set: Vec<String> = v
                .sets
                .iter()
                .map(|set| {
                    let [w, l, t] = count(&scores(Some(set)));
                    format!("{w}/{l}/{t}")
                })
                .collect();
            let [w, l, t] = count(&scores(None));
            let _ = writeln!(
                s,
                "| {p} | {name} | {} | {w}/{l}/{t} | {} |",
                per_set.join(" | "),
                p_value(sign_test_p(w, l))
            );
        }
    }
    let _ = writeln!(
        s,
        "\n**Trips, paired against `{base}`** (McNemar's exact test on the flights where only \
         one of the two tripped).\n\n\
         | preset | both tripped | only the preset | only `{base}` | neither | McNemar p |\n\
         |---|---|---|---|---|---|"
    );
    for p in others {
        let mut t = [0usize; 4];
        for a in v.of(p, None) {
            if let Some(b) = v.row(base, &a.flight) {
                let i = match (a.completed(), b.completed()) {
                    (false, false) => 0,
                    (false, true) => 1,
                    (true, false) => 2,
                    (true, true) => 3,
                };
                t[i] += 1;
            }
        }
        let _ = writeln!(
            s,
            "| {p} | {} | {} | {} | {} | {} |",
            t[0],
            t[1],
            t[2],
            t[3],
            p_value(mcnemar_exact_p(t[1], t[2]))
        );
    }
}

fn omct_table(s: &mut String, presets: &[&str], omct: &[OmctRow]) {
    if omct.is_empty() {
        return;
    }
    s.push_str(
        "\n**OMCT.** Gain and phase of what the platform delivers at G against the aircraft's \
         motion (ICAO 9625's objective motion cueing test on the whole chain, see \
         `sp120 omct`). The direct tests' gains are dimensionless; pitch-surge and roll-sway \
         are in m/s^2 per rad, surge-pitch and sway-roll in rad per m/s^2. `*` marks a fit \
         whose residual (in `omct.csv`) is past 0.1 of the fitted sinusoid: the response is not \
         one sinusoid at the test frequency (a nonlinearity, or a gain so small that the rest \
         shows).\n\n",
    );
    let head: Vec<String> = presets
        .iter()
        .map(|p| format!("{p} gain | {p} phase (deg)"))
        .collect();
    let _ = writeln!(
        s,
        "| test | w (rad/s) | {} |\n|---|---|{}",
        head.join(" | "),
        "---|".repeat(2 * presets.len())
    );
    let mut cases: Vec<(&str, f64)> = Vec::new();
    for r in omct {
        if !cases.contains(&(r.test.as_str(), r.omega_rad_s)) {
            cases.push((r.test.as_str(), r.omega_rad_s));
        }
    }
    for (test, w) in cases {
        let cells: Vec<String> = presets
            .iter()
            .map(|p| {
                let r = omct
                    .iter()
                    .find(|r| r.preset == *p && r.test == test && r.omega_rad_s == w);
                match r.map(|r| r.fit) {
                    Some(Some([g, ph, residual])) => {
                        let mark = if residual > RESIDUAL_MARK { "*" } else { "" };
                        format!("{}{mark} | {ph:.1}", sig(g))
                    }
                    Some(None) => "trip | trip".into(),
                    None => "- | -".into(),
                }
            })
            .collect();
        let _ = writeln!(s, "| {test} | {w} | {} |", cells.join(" | "));
    }
}

/// The report of `rows` and `omct`.
pub fn markdown(rows: &[FlightRow], omct: &[OmctRow]) -> String {
    let v = View::new(rows, omct);
    let mut s = String::new();
    intro(&mut s, &v, omct);
    perceived_tables(&mut s, &v);
    platform_table(&mut s, &v);
    runs_table(&mut s, &v);
    paired_tables(&mut s, &v);
    omct_table(&mut s, &v.presets, omct);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits_and_trips() {
        assert_eq!(sig(0.47942), "0.4794");
        assert_eq!(sig(0.028521), "0.02852");
        assert_eq!(sig(12.5), "12.50");
        assert_eq!(sig(1.0e-6), "1.000e-6");
        assert_eq!(sig(f64::INFINITY), "trip");
        assert_eq!(sig(0.0), "0");
    }
}
