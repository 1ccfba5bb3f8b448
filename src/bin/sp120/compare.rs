//! `sp120 compare`: every controller on the same scenario, the paper's Table 3, and the
//! control-rate study; `--report DIR` adds table3.md, summary.json and PNG figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use sp120::controller::ControllerKind;
use sp120::report::plot::{controller_colour, write_png, LinePlot, Scale, Series, Style};
use sp120::report::trace::Trace;
use sp120::run::Observers;
use sp120::scenario::Scenario;
use sp120::signal::welch_psd;

use sp120::session::{self, RunReport, RunRequest, SessionError};

use crate::common::{write_atomic, ModelArgs};
use crate::run::Progress;

/// Arguments of `sp120 compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The scenario (default: the built-in default scenario).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[arg(long, default_value_t = ControllerKind::all_list(), help = ControllerKind::list_help())]
    pub controllers: String,
    /// Comma-separated control rates (Hz) for the rate study; none by default.
    #[arg(long)]
    pub rates: Option<String>,
    /// The plant (default: the scenario's).
    #[arg(long)]
    pub plant: Option<String>,
    /// Run length in seconds (default: the scenario's).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write table3.md, summary.json and PNG plots into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Everything `compare` measured.
#[derive(Debug, Serialize)]
pub struct CompareReport {
    /// One run per controller at the scenario's rate.
    pub runs: Vec<RunReport>,
    /// RMS switching / RMS fixed for roll, pitch, yaw, for every fixed master that ran.
    pub switching_over_fixed: Vec<FixedRatio>,
    /// The paper's Table 3 ratios (0.49, 0.58, 0.35).
    pub paper_switching_over_fixed: [f64; 3],
    /// The rate study: runs at each rate.
    pub rates: Vec<RunReport>,
    /// Runs that ended early (a supervisor trip, a plant fault), with the reason.
    pub stopped: Vec<Stopped>,
    /// The ground-motion processing, if the scenario has one.
    pub ground_motion: Option<sp120::motion::ground::ProcessingReport>,
}

/// A run that ended before the end of the plan.
#[derive(Debug, Serialize)]
pub struct Stopped {
    /// The controller.
    pub controller: String,
    /// The rate of the rate study it belonged to, if any (Hz).
    pub rate_hz: Option<f64>,
    /// Why it stopped.
    pub reason: String,
}

/// Master switching against one fixed master.
#[derive(Debug, Serialize)]
pub struct FixedRatio {
    /// The fixed master, `fixed:i`.
    pub fixed: String,
    /// RMS switching / RMS fixed: roll, pitch, yaw.
    pub ratio: [f64; 3],
}

/// The paper's Table 3 (rad): conventional (fixed master) and master switching.
const PAPER_FIXED: [f64; 3] = [0.0015150, 0.003427, 0.0004285];
const PAPER_SWITCHING: [f64; 3] = [0.0007445, 0.001988, 0.0001499];

fn build(args: &CompareArgs, rate_hz: Option<f64>) -> anyhow::Result<Scenario> {
    let mut sources = args.model.sources(crate::common::Scenario::or_default(
        args.scenario.as_deref(),
    ))?;
    if let Some(p) = &args.plant {
        sources = sources.flag("--plant", "plant.kind", toml::Value::String(p.clone()));
    }
    let sources = crate::common::timing_flags(sources, args.duration, rate_hz)?;
    crate::signal::interruptible(|| {
        let config = sources.resolve()?;
        let platform = args.model.platform(&config)?;
        Ok(Scenario::build(config, platform)?)
    })
}

/// One supervised run of `kind` on the scenario's plant.
fn run_one(
    scenario: &Scenario,
    kind: ControllerKind,
    observer: &mut dyn sp120::run::RunObserver,
    stop: &AtomicBool,
) -> Result<RunReport, SessionError> {
    session::run(
        scenario,
        &RunRequest::new(scenario).controller(kind),
        observer,
        stop,
    )
}

fn rms(r: &RunReport) -> [f64; 3] {
    let a = r.summary.rms_attitude_error_rad;
    [a.roll, a.pitch, a.yaw]
}

pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let scenario = build(args, None)?;
    let kinds =
        ControllerKind::parse_list(&args.controllers, scenario.config.controller.fixed_master)?;
    let stop = AtomicBool::new(false);
    // Each run's bar says which of the comparison's runs it is.
    let rate_count = args.rates.as_deref().map_or(0, |r| r.split(',').count());
    let total = kinds.len() * (1 + rate_count);
    let mut started = 0;
    let mut label = |what: String| {
        started += 1;
        format!("{what} [{started}/{total}]")
    };
    let mut runs = Vec::new();
    let mut ran = Vec::new();
    let mut stopped = Vec::new();
    let mut traces = Vec::new();
    for &kind in &kinds {
        let mut progress = Progress::new(scenario.plan.read().len() - 1, &label(kind.label()));
        let mut trace = Trace::new(1);
        let report = run_one(
            &scenario,
            kind,
            &mut Observers(vec![&mut progress, &mut trace]),
            &stop,
        );
        progress.finish();
        // A controller that trips the supervisor is a result, not a failure of the comparison.
        match report {
            Ok(r) => {
                runs.push(r);
                ran.push(kind);
                traces.push((kind, trace));
            }
            Err(e) => stopped.push(Stopped {
                controller: kind.label(),
                rate_hz: None,
                reason: format!("{:#}", anyhow::Error::from(e)),
            }),
        }
    }
    anyhow::ensure!(
        !runs.is_empty(),
        "every controller stopped; the first: {}",
        stopped[0].reason
    );
    let ratio = ratio_of(&ran, &runs);

    let mut rate_runs = Vec::new();
    if let Some(rates) = &args.rates {
        for r in rates.split(',') {
            let hz: f64 = r
                .trim()
                .parse()
                .with_context(|| format!("--rates: `{r}` is not a number"))?;
            let s = build(args, Some(hz))?;
            for &kind in &kinds {
                let mut progress = Progress::new(
                    s.plan.read().len() - 1,
                    &label(format!("{} {hz} Hz", kind.label())),
                );
                let report = run_one(&s, kind, &mut progress, &stop);
                progress.finish();
                match report {
                    Ok(r) => rate_runs.push(r),
                    Err(e) => stopped.push(Stopped {
                        controller: kind.label(),
                        rate_hz: Some(hz),
                        reason: format!("{:#}", anyhow::Error::from(e)),
                    }),
                }
            }
        }
    }
    let out = CompareReport {
        runs,
        switching_over_fixed: ratio,
        paper_switching_over_fixed: std::array::from_fn(|c| PAPER_SWITCHING[c] / PAPER_FIXED[c]),
        rates: rate_runs,
        stopped,
        ground_motion: scenario.ground_motion.clone(),
    };
    let table = table3(&out);
    print!("{table}");
    if let Some(dir) = &args.report {
        write_report(dir, &out, &table, &traces, &scenario)?;
        println!("report written to {}", dir.display());
    }
    // A comparison with a run missing is incomplete: the tables say which and why, and the
    // exit status says so too.
    anyhow::ensure!(
        out.stopped.is_empty(),
        "{} of {total} runs stopped early (listed above): the comparison is incomplete",
        out.stopped.len()
    );
    Ok(())
}

fn ratio_of(kinds: &[ControllerKind], runs: &[RunReport]) -> Vec<FixedRatio> {
    let Some(sw) = kinds.iter().position(|k| *k == ControllerKind::Switching) else {
        return Vec::new();
    };
    let a = rms(&runs[sw]);
    kinds
        .iter()
        .zip(runs)
        .filter(|(k, _)| matches!(k, ControllerKind::Fixed(_)))
        .map(|(k, r)| {
            let b = rms(r);
            FixedRatio {
                fixed: k.label(),
                ratio: std::array::from_fn(|c| a[c] / b[c]),
            }
        })
        .collect()
}

/// Table 3 and the rest as Markdown.
fn table3(r: &CompareReport) -> String {
    let mut s = String::new();
    let first = &r.runs[0];
    let _ = writeln!(
        s,
        "Scenario {} on the {} plant at {} Hz, cam {:?} (content {:.2} Hz vs threshold {:.2} Hz)\n",
        first.scenario,
        first.summary.backend,
        (1.0 / first.summary.control_period_s).round(),
        first.cam.method,
        first.cam.content_hz,
        first.cam.threshold_hz
    );
    let _ = writeln!(s, "| controller | RMS roll (rad) | RMS pitch (rad) | RMS yaw (rad) | max roll | max pitch | max yaw | max lag (s) | saturated | max setpoint accel (m/s^2) | switches | fallbacks: no root (master ahead) / still |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for run in &r.runs {
        let m = &run.summary;
        let (a, x) = (m.rms_attitude_error_rad, m.max_attitude_error_rad);
        let _ = writeln!(
            s,
            "| {} | {:.4e} | {:.4e} | {:.4e} | {:.3e} | {:.3e} | {:.3e} | {:.4} | {:.2} % | {:.1} | {} | {} ({}) / {} |",
            m.controller, a.roll, a.pitch, a.yaw, x.roll, x.pitch, x.yaw,
            m.max_time_index_lag_s, 100.0 * m.saturated_fraction,
            m.max_setpoint_acceleration_m_s2, m.master_switches,
            m.fallbacks.no_root, m.fallbacks.no_root_master_ahead, m.fallbacks.flat
        );
    }
    let _ = writeln!(
        s,
        "| paper: conventional | {:.4e} | {:.4e} | {:.4e} | | | | | | | | |",
        PAPER_FIXED[0], PAPER_FIXED[1], PAPER_FIXED[2]
    );
    let _ = writeln!(
        s,
        "| paper: master switching | {:.4e} | {:.4e} | {:.4e} | | | | | | | | |",
        PAPER_SWITCHING[0], PAPER_SWITCHING[1], PAPER_SWITCHING[2]
    );
    for x in &r.stopped {
        let at = x.rate_hz.map(|h| format!(" at {h} Hz")).unwrap_or_default();
        let _ = writeln!(s, "\n{}{at} stopped early: {}", x.controller, x.reason);
    }
    if !r.switching_over_fixed.is_empty() {
        let p = r.paper_switching_over_fixed;
        let _ = writeln!(
            s,
            "\nswitching / fixed RMS (paper: roll {:.2}, pitch {:.2}, yaw {:.2}):",
            p[0], p[1], p[2]
        );
        // The paper does not say which axis its conventional method's master was; the best
        // fixed master is the fair comparison, so it is named.
        let mean = |f: &FixedRatio| f.ratio.iter().sum::<f64>() / 3.0;
        let best = r
            .switching_over_fixed
            .iter()
            .max_by(|a, b| mean(a).total_cmp(&mean(b)));
        for f in &r.switching_over_fixed {
            let q = f.ratio;
            let tag =
                if best.is_some_and(|b| std::ptr::eq(b, f)) && r.switching_over_fixed.len() > 1 {
                    " (the best fixed master)"
                } else {
                    ""
                };
            let _ = writeln!(
                s,
                "  {}: roll {:.3}, pitch {:.3}, yaw {:.3}{tag}",
                f.fixed, q[0], q[1], q[2]
            );
        }
    }
    if !r.rates.is_empty() || r.stopped.iter().any(|x| x.rate_hz.is_some()) {
        let _ = writeln!(
            s,
            "\n| rate (Hz) | controller | RMS roll | RMS pitch | RMS yaw | saturated |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        // Every run of the study is a row, a stopped one with its reason, in rate order.
        let mut rows: Vec<(f64, String)> = r
            .rates
            .iter()
            .map(|run| {
                let m = &run.summary;
                let a = m.rms_attitude_error_rad;
                let hz = 1.0 / m.control_period_s;
                let row = format!(
                    "| {} | {} | {:.4e} | {:.4e} | {:.4e} | {:.2} % |",
                    hz.round(),
                    m.controller,
                    a.roll,
                    a.pitch,
                    a.yaw,
                    100.0 * m.saturated_fraction
                );
                (hz, row)
            })
            .collect();
        for x in &r.stopped {
            if let Some(hz) = x.rate_hz {
                let reason = x.reason.replace('|', "/").replace('\n', " ");
                rows.push((
                    hz,
                    format!("| {hz} | {} | stopped: {reason} | | | |", x.controller),
                ));
            }
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, row) in rows {
            let _ = writeln!(s, "{row}");
        }
    }
    if let Some(g) = &r.ground_motion {
        let _ = writeln!(
            s,
            "\nground motion: scale {:.4} ({:?}; length {:.4}, time {:.4}), high-pass {} Hz, {:.1} s",
            g.scale_factor, g.scaling, g.length_scale, g.time_scale, g.highpass_corner_hz, g.duration_s
        );
    }
    s
}

fn write_report(
    dir: &Path,
    r: &CompareReport,
    table: &str,
    traces: &[(ControllerKind, Trace)],
    scenario: &Scenario,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(&dir.join("table3.md"), table.as_bytes())?;
    write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(r)?.as_bytes(),
    )?;
    // Nine controllers' errors over a 90 s record overlap into a smear; the envelope (the
    // largest |error| in each window, about 200 windows a run) shows where each one is worst.
    let window_s = {
        let plan = scenario.plan.read();
        (plan.end_s() / 200.0).max(plan.period_s())
    };
    for (c, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let mut plot = LinePlot::new(
            format!("{name} error, actual minus planned (Figs. 14-16): largest |error| per {window_s:.2} s"),
            "time (s)",
            format!("|{name} error| (rad)"),
        );
        for (kind, trace) in traces {
            plot = plot.series(
                Series::line(kind.label(), envelope(&trace.attitude_series(c), window_s))
                    .with_color(controller_colour(&kind.label())),
            );
        }
        write_png(&plot, &dir.join(format!("{name}_error.png")))?;
    }
    // Fig. 13: the power spectrum of the planned cockpit acceleration per axis.
    let plan = scenario.plan.read();
    let t = plan.period_s();
    let seg = ((plan.len().min(2048)) / 2) * 2;
    if seg >= 4 {
        let mut plot = LinePlot::new(
            "Power spectral density of the planned acceleration (Fig. 13)",
            "frequency (Hz)",
            "PSD ((m/s^2)^2/Hz)",
        )
        .y_scale(Scale::Log10);
        for (axis, name) in ["X", "Y", "Z"].iter().enumerate() {
            let accel: Vec<f64> = (0..plan.len())
                .map(|k| plan.motion(k).accel_base[axis])
                .collect();
            if accel.iter().all(|a| a.abs() < 1e-12) {
                continue;
            }
            let psd = welch_psd(&accel, t, seg)?;
            let points: Vec<(f64, f64)> = psd
                .frequencies_hz()
                .into_iter()
                .zip(psd.density.iter().copied())
                .filter(|(f, d)| *f > 0.0 && *d > 0.0)
                .collect();
            plot = plot.series(Series::line(*name, points));
        }
        write_png(&plot, &dir.join("spectrum.png"))?;
    }
    if !r.rates.is_empty() {
        for (c, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
            let mut plot = LinePlot::new(
                format!("RMS {name} error vs control rate"),
                "control rate (Hz)",
                format!("RMS {name} error (rad)"),
            )
            .x_scale(Scale::Log10)
            .y_scale(Scale::Log10);
            let mut labels: Vec<String> = r
                .rates
                .iter()
                .map(|x| x.summary.controller.clone())
                .collect();
            labels.dedup();
            labels.sort();
            labels.dedup();
            for label in labels {
                let pts: Vec<(f64, f64)> = r
                    .rates
                    .iter()
                    .filter(|x| x.summary.controller == label)
                    .map(|x| (1.0 / x.summary.control_period_s, rms(x)[c]))
                    .collect();
                let color = Some(controller_colour(&label));
                plot = plot.series(Series {
                    name: label,
                    points: pts,
                    style: Style::LineAndPoints,
                    color,
                });
            }
            write_png(&plot, &dir.join(format!("rate_{name}.png")))?;
        }
    }
    Ok(())
}

/// The largest |y| of `points` in each window of `window_s`, at the window's middle.
fn envelope(points: &[(f64, f64)], window_s: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut current: Option<(i64, f64)> = None;
    for &(t, y) in points {
        let w = (t / window_s).floor() as i64;
        match &mut current {
            Some((cw, peak)) if *cw == w => *peak = peak.max(y.abs()),
            _ => {
                if let Some((cw, peak)) = current {
                    out.push(((cw as f64 + 0.5) * window_s, peak));
                }
                current = Some((w, y.abs()));
            }
        }
    }
    if let Some((cw, peak)) = current {
        out.push(((cw as f64 + 0.5) * window_s, peak));
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_envelope_keeps_each_windows_largest_magnitude() {
        let pts: Vec<(f64, f64)> = (0..10)
            .map(|i| (i as f64 * 0.1, if i == 3 { -5.0 } else { i as f64 }))
            .collect();
        assert_eq!(super::envelope(&pts, 0.5), vec![(0.25, 5.0), (0.75, 9.0)]);
    }
}
