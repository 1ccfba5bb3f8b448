//! Bode plots of an OMCT: gain and phase against frequency for each test, with the washout's
//! own response (from its transfer functions) beside the measured points of a direct test.

use std::path::{Path, PathBuf};

use super::expected::direct_response;
use super::{OmctPoint, OmctTest};
use crate::config::Config;
use crate::report::plot::{write_png, LinePlot, PlotError, Scale, Series};

/// The measured points of `test`, and the transfer-function curve where there is one, as
/// gain and phase plots.
pub fn plots(config: &Config, test: OmctTest, points: &[OmctPoint]) -> Vec<(String, LinePlot)> {
    let mine: Vec<&OmctPoint> = points.iter().filter(|p| p.test == test).collect();
    if mine.is_empty() {
        return Vec::new();
    }
    let label = format!("{} ({})", test.name(), config.controller.kind);
    let unit = test.gain_unit();
    let mut gain = LinePlot::new(
        format!("OMCT {label}: gain"),
        "frequency (rad/s)",
        if unit == "-" {
            "gain".to_string()
        } else {
            format!("gain ({unit})")
        },
    )
    .x_scale(Scale::Log10)
    .y_scale(Scale::Log10);
    let mut phase = LinePlot::new(
        format!("OMCT {label}: phase"),
        "frequency (rad/s)",
        "phase (deg)",
    )
    .x_scale(Scale::Log10);
    gain.series.push(Series::points(
        "measured",
        mine.iter()
            .filter(|p| p.gain > 0.0)
            .map(|p| (p.omega_rad_s, p.gain))
            .collect(),
    ));
    phase.series.push(Series::points(
        "measured",
        mine.iter().map(|p| (p.omega_rad_s, p.phase_deg)).collect(),
    ));
    let (lo, hi) = mine.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.omega_rad_s), hi.max(p.omega_rad_s))
    });
    let curve: Vec<(f64, f64, f64)> = (0..=200)
        .filter_map(|i| {
            let w = lo * (hi / lo).powf(i as f64 / 200.0);
            direct_response(
                test,
                &config.cueing,
                w,
                config.run.control_period_s,
                config.live.lookahead_periods,
            )
            .map(|h| (w, h.norm(), h.arg().to_degrees()))
        })
        .collect();
    if !curve.is_empty() && hi > lo {
        let name = "washout transfer functions";
        gain.series.push(Series::line(
            name,
            curve.iter().map(|c| (c.0, c.1)).collect(),
        ));
        phase.series.push(Series::line(
            name,
            curve.iter().map(|c| (c.0, c.2)).collect(),
        ));
    }
    vec![
        (format!("omct_{}_gain.png", test.name()), gain),
        (format!("omct_{}_phase.png", test.name()), phase),
    ]
}

/// Writes the plots of every test in `points` into `dir`; returns the files written.
pub fn write_all(
    config: &Config,
    points: &[OmctPoint],
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    for test in super::TESTS {
        for (name, plot) in plots(config, test, points) {
            let path = dir.join(name);
            write_png(&plot, &path)?;
            written.push(path);
        }
    }
    Ok(written)
}
