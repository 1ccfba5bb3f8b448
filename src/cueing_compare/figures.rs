//! The figures of a comparison: the perceived RMS error per channel and preset as grouped
//! bars (`perceived_rms.png`, a row per set of flights) and each OMCT test's gain and phase
//! per preset (`omct_TEST.png`).

use std::path::{Path, PathBuf};

use super::markdown::{median_trips_worst, ordered};
use super::table::{FlightRow, OmctRow};
use super::CompareError;
use crate::cueing::perception::CHANNEL_NAMES;
use crate::report::bars::{self, BarPanel, BarSeries};
use crate::report::plot::{write_png_row, LinePlot, Scale, Series, Style, COLOURS};

fn plot_err(file: &str) -> impl FnOnce(crate::report::plot::PlotError) -> CompareError + '_ {
    move |source| CompareError::Plot {
        file: file.to_string(),
        source,
    }
}

fn perceived(rows: &[FlightRow], presets: &[&str], dir: &Path) -> Result<PathBuf, CompareError> {
    let sets = ordered(rows.iter().map(|r| r.set.as_str()));
    let mut panels = Vec::new();
    for set in &sets {
        for (channels, unit, what) in [
            (0..3, "m/s^2", "specific force"),
            (3..6, "rad/s", "rotation rate"),
        ] {
            let mut panel = BarPanel::new(
                format!("{what}, {set} flights"),
                format!("median perceived RMS error [{unit}]"),
                CHANNEL_NAMES[channels.clone()].iter().copied(),
            )
            .missing("tripped");
            for (k, p) in presets.iter().enumerate() {
                let of: Vec<&FlightRow> = rows
                    .iter()
                    .filter(|r| r.preset == *p && r.set == *set)
                    .collect();
                let values = channels
                    .clone()
                    .map(|c| {
                        let m = median_trips_worst(&of, |r| r.perceived.map(|x| x.rms_error[c]));
                        m.is_finite().then_some(m)
                    })
                    .collect();
                let mut series = BarSeries::new(*p, values);
                series.color = Some(COLOURS[k % COLOURS.len()]);
                panel = panel.series(series);
            }
            panels.push(panel);
        }
    }
    let name = "perceived_rms.png";
    let path = dir.join(name);
    bars::write_png(
        "Perceived RMS error per channel (median over the flights; lower is better)",
        &panels,
        2,
        &path,
    )
    .map_err(plot_err(name))?;
    Ok(path)
}

fn omct(omct: &[OmctRow], presets: &[&str], dir: &Path) -> Result<Vec<PathBuf>, CompareError> {
    let mut written = Vec::new();
    for test in ordered(omct.iter().map(|r| r.test.as_str())) {
        let mut gain = LinePlot::new(format!("OMCT {test}: gain"), "frequency [rad/s]", "gain")
            .x_scale(Scale::Log10)
            .y_scale(Scale::Log10)
            .size(760, 520);
        let mut phase = LinePlot::new(
            format!("OMCT {test}: phase"),
            "frequency [rad/s]",
            "phase [deg]",
        )
        .x_scale(Scale::Log10)
        .size(760, 520);
        for (k, p) in presets.iter().enumerate() {
            let fits: Vec<(f64, [f64; 3])> = omct
                .iter()
                .filter(|r| r.preset == *p && r.test == test)
                .filter_map(|r| r.fit.map(|f| (r.omega_rad_s, f)))
                .collect();
            let g: Vec<(f64, f64)> = fits
                .iter()
                .filter(|(_, f)| f[0] > 0.0)
                .map(|(w, f)| (*w, f[0]))
                .collect();
            let ph: Vec<(f64, f64)> = fits.iter().map(|(w, f)| (*w, f[1])).collect();
            let colour = COLOURS[k % COLOURS.len()];
            let style = |s: Series| Series {
                style: Style::LineAndPoints,
                ..s.with_color(colour)
            };
            if !g.is_empty() {
                gain = gain.series(style(Series::line(*p, g)));
            }
            if !ph.is_empty() {
                phase = phase.series(style(Series::line(*p, ph)));
            }
        }
        if gain.series.is_empty() || phase.series.is_empty() {
            continue;
        }
        let name = format!("omct_{test}.png");
        let path = dir.join(&name);
        write_png_row(&[gain, phase], &path).map_err(plot_err(&name))?;
        written.push(path);
    }
    Ok(written)
}

/// Writes the figures into `dir`; the files written.
pub(super) fn write(
    rows: &[FlightRow],
    omct_rows: &[OmctRow],
    dir: &Path,
) -> Result<Vec<PathBuf>, CompareError> {
    let presets = ordered(
        rows.iter()
            .map(|r| r.preset.as_str())
            .chain(omct_rows.iter().map(|r| r.preset.as_str())),
    );
    let mut files = Vec::new();
    if !rows.is_empty() {
        files.push(perceived(rows, &presets, dir)?);
    }
    files.extend(omct(omct_rows, &presets, dir)?);
    Ok(files)
}
