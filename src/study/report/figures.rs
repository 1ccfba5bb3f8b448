//! The study report's figures: ratios against the numeric axes, the regime map (in
//! [`super::regime`]) and every run against the best fixed master.

use std::collections::BTreeMap;
use std::path::Path;

use super::RatioStat;
use crate::report::plot::{controller_colour, write_png, LinePlot, Scale, Series};
use crate::study::StudyError;

/// The figures: each controller's median ratio to the leave-one-out fixed master (the one a
/// user could pick in advance) against every numeric axis with more than one value, one line
/// per controller and combination of the other axes, with its bootstrap interval as points.
#[derive(Default)]
pub(super) struct Figures {
    /// Every controller's ratio to every comparator, per cell.
    stats: Vec<Stat>,
    /// The runs of every cell.
    cells: Vec<CellRuns>,
    /// Per cell with a Pareto figure: its file, title and each controller's medians and trips.
    pareto: Vec<(String, String, ParetoPoints)>,
}

/// A controller's medians over a cell's records (attitude, wall-clock translation,
/// acceleration NRMSE) and its trips.
type ParetoPoints = Vec<(String, [Option<f64>; 3], usize)>;

/// A cell's axis values, a controller, a comparator and the ratio's statistics.
#[derive(Debug, Clone)]
pub(super) struct Stat {
    pub axes: Vec<(String, String)>,
    pub controller: String,
    pub comparator: String,
    pub stat: RatioStat,
}

/// A cell's axis values, a controller and its ratio to one comparator, borrowed.
type StatRef<'a> = (&'a [(String, String)], &'a str, &'a RatioStat);

/// What a cell's runs gave, for the figures that look past the medians.
#[derive(Debug, Clone)]
pub(super) struct CellRuns {
    /// The cell's axis values.
    pub axes: Vec<(String, String)>,
    /// Records in the cell.
    pub records: usize,
    /// Per controller, the records on which it did not complete.
    pub stopped: BTreeMap<String, usize>,
    /// Per controller and record: its score and the best fixed master's (`None`: did not
    /// complete).
    pub scores: Vec<(String, Option<f64>, Option<f64>)>,
}

impl Figures {
    pub(super) fn stat(
        &mut self,
        axes: &[(String, String)],
        controller: &str,
        comparator: &str,
        stat: RatioStat,
    ) {
        self.stats.push(Stat {
            axes: axes.to_vec(),
            controller: controller.to_string(),
            comparator: comparator.to_string(),
            stat,
        });
    }

    pub(super) fn cell(&mut self, cell: CellRuns) {
        self.cells.push(cell);
    }

    /// Schedules cell `c`'s Pareto figure and returns its file name, when some controller has
    /// an attitude error and a fidelity to draw.
    pub(super) fn pareto(&mut self, c: usize, cell: &super::paired::Cell<'_>) -> Option<String> {
        let points: ParetoPoints = cell
            .medians()
            .into_iter()
            .map(|(ctl, m, trips)| (ctl.to_string(), [m[0], m[1], m[2]], trips))
            .collect();
        let drawable = points
            .iter()
            .any(|(_, m, _)| m[0].is_some_and(|v| v > 0.0) && m[1].is_some_and(|v| v > 0.0));
        if !drawable {
            return None;
        }
        let file = format!("pareto_{}.png", c + 1);
        self.pareto
            .push((file.clone(), format!("cell {}", c + 1), points));
        Some(file)
    }

    /// The Pareto figures: every controller's median attitude error against its time fidelity
    /// (left) and its table-acceleration fidelity (right), log-log; down and left is better.
    fn write_pareto(&self, dir: &Path) -> Result<Vec<String>, StudyError> {
        let mut names = Vec::new();
        for (file, title, points) in &self.pareto {
            let panel = |k: usize, ylabel: &str| {
                let drawn: Vec<(f64, f64)> = points
                    .iter()
                    .filter_map(|(_, m, _)| Some((m[0]?, m[k]?)))
                    .filter(|(x, y)| *x > 0.0 && *y > 0.0)
                    .collect();
                let span = |v: &mut dyn Iterator<Item = f64>| {
                    v.fold((f64::INFINITY, 0.0_f64), |(lo, hi), x| {
                        (lo.min(x), hi.max(x))
                    })
                };
                let (x0, x1) = span(&mut drawn.iter().map(|p| p.0));
                let (y0, y1) = span(&mut drawn.iter().map(|p| p.1));
                let mut plot = LinePlot::new(
                    format!(
                        "{title}: {}",
                        if k == 1 {
                            "time fidelity"
                        } else {
                            "acceleration fidelity"
                        }
                    ),
                    "median RMS attitude error [rad]",
                    ylabel,
                )
                .x_scale(Scale::Log10)
                .y_scale(Scale::Log10)
                .size(760, 560);
                if !drawn.is_empty() {
                    // Room above the points for the legend.
                    plot = plot
                        .x_range(x0 / 2.0, x1 * 2.0)
                        .y_range(y0 / 2.0, y1 * 30.0);
                }
                for (ctl, m, trips) in points {
                    if let (Some(x), Some(y)) = (m[0], m[k]) {
                        if x > 0.0 && y > 0.0 {
                            let name = format!("{ctl} ({trips} tripped)");
                            plot = plot.series(
                                Series::points(name, vec![(x, y)])
                                    .with_color(controller_colour(ctl)),
                            );
                        }
                    }
                }
                plot
            };
            let mut plots = vec![panel(1, "median RMS translation error, wall clock [m]")];
            let accel = panel(2, "median acceleration NRMSE [-]");
            if !accel.series.is_empty() {
                plots.push(accel);
            }
            crate::report::plot::write_png_row(&plots, &dir.join(file))
                .map_err(drawing(dir, file))?;
            names.push(file.clone());
        }
        Ok(names)
    }

    /// Writes the figures into `dir`; returns their file names.
    pub(super) fn write(&self, dir: &Path) -> Result<Vec<String>, StudyError> {
        let mut names = self.ratio_vs_axes(dir)?;
        names.extend(super::regime::write(&self.stats, &self.cells, dir)?);
        names.extend(self.scatter(dir)?);
        // The Pareto figures are linked from their cells, not listed at the end.
        self.write_pareto(dir)?;
        Ok(names)
    }

    /// The ratio to the leave-one-out fixed master against every numeric axis.
    fn ratio_vs_axes(&self, dir: &Path) -> Result<Vec<String>, StudyError> {
        let stats: Vec<StatRef> = self
            .stats
            .iter()
            .filter(|s| s.comparator == "leave-one-out fixed")
            .map(|s| (s.axes.as_slice(), s.controller.as_str(), &s.stat))
            .collect();
        let Some((first, _, _)) = stats.first() else {
            return Ok(Vec::new());
        };
        let mut names = Vec::new();
        for (a, (key, _)) in first.iter().enumerate() {
            let numeric = |v: &str| v.parse::<f64>().ok();
            let mut values: Vec<f64> = stats
                .iter()
                .filter_map(|(ax, _, _)| numeric(&ax[a].1))
                .collect();
            values.sort_by(f64::total_cmp);
            values.dedup();
            if values.len() < 2 || stats.iter().any(|(ax, _, _)| numeric(&ax[a].1).is_none()) {
                continue;
            }
            // Lines: controller x the other axes' values.
            let mut lines: BTreeMap<(String, String), Vec<(f64, RatioStat)>> = BTreeMap::new();
            for &(ax, ctl, s) in &stats {
                if ctl.starts_with("fixed") {
                    continue;
                }
                let others: Vec<String> = ax
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != a)
                    .filter(|(i, _)| {
                        // Only axes that vary label a line.
                        let mut vs: Vec<&str> =
                            stats.iter().map(|(x, _, _)| x[*i].1.as_str()).collect();
                        vs.sort();
                        vs.dedup();
                        vs.len() > 1
                    })
                    .map(|(_, (k, v))| format!("{k} = {v}"))
                    .collect();
                let x = numeric(&ax[a].1).unwrap_or(f64::NAN);
                lines
                    .entry((ctl.to_string(), others.join(", ")))
                    .or_default()
                    .push((x, *s));
            }
            let mut plot = LinePlot::new(
                format!("RMS attitude error over the leave-one-out fixed master, vs {key}"),
                key,
                "median ratio over records [-] (points: 95 % interval)",
            );
            let mut any = false;
            for ((ctl, others), mut pts) in lines {
                pts.sort_by(|p, q| p.0.total_cmp(&q.0));
                let finite = |v: f64| v.is_finite();
                let name = if others.is_empty() {
                    ctl.clone()
                } else {
                    format!("{ctl} ({others})")
                };
                let color = controller_colour(&ctl);
                let mid: Vec<(f64, f64)> = pts
                    .iter()
                    .filter(|(_, s)| finite(s.median))
                    .map(|(x, s)| (*x, s.median))
                    .collect();
                let bounds: Vec<(f64, f64)> = pts
                    .iter()
                    .flat_map(|(x, s)| [(*x, s.interval[0]), (*x, s.interval[1])])
                    .filter(|(_, y)| finite(*y))
                    .collect();
                if !mid.is_empty() {
                    any = true;
                    plot = plot.series(Series::line(name.clone(), mid).with_color(color));
                }
                if !bounds.is_empty() {
                    plot = plot
                        .series(Series::points(format!("{name} 95 %"), bounds).with_color(color));
                }
            }
            if !any {
                continue;
            }
            let file = format!("ratio_vs_{}.png", key.replace('.', "_"));
            write_png(&plot, &dir.join(&file)).map_err(drawing(dir, &file))?;
            names.push(file);
        }
        Ok(names)
    }

    /// Every run against the best fixed master of its record and cell, log-log, with the
    /// diagonal: on it a controller ties with the best fixed master, below it beats it.
    fn scatter(&self, dir: &Path) -> Result<Vec<String>, StudyError> {
        let mut by: BTreeMap<&str, Vec<(f64, f64)>> = BTreeMap::new();
        let mut stopped: Vec<(Option<f64>, Option<f64>)> = Vec::new();
        for (ctl, mine, oracle) in self.cells.iter().flat_map(|c| &c.scores) {
            if ctl.starts_with("fixed") {
                continue;
            }
            match (mine, oracle) {
                (Some(m), Some(o)) if *m > 0.0 && *o > 0.0 => {
                    by.entry(ctl.as_str()).or_default().push((*o, *m));
                }
                _ => stopped.push((*oracle, *mine)),
            }
        }
        if by.is_empty() {
            return Ok(Vec::new());
        }
        let all = by.values().flatten().flat_map(|&(x, y)| [x, y]);
        let (lo, hi) = all.fold((f64::INFINITY, 0.0_f64), |(l, h), v| (l.min(v), h.max(v)));
        // A run that did not complete is drawn at twice the largest score, on its axis.
        let edge = 2.0 * hi;
        let mut plot = LinePlot::new(
            "Every run: its RMS attitude error against the best fixed master's",
            "best fixed master (oracle) on the same record and cell [rad]",
            "controller [rad]",
        )
        .x_scale(Scale::Log10)
        .y_scale(Scale::Log10)
        .size(900, 800)
        .series(Series::line("equal", vec![(lo, lo), (hi, hi)]).with_color((0, 0, 0)));
        for (ctl, pts) in by {
            plot = plot.series(Series::points(ctl, pts).with_color(controller_colour(ctl)));
        }
        if !stopped.is_empty() {
            let pts = stopped
                .iter()
                .map(|(o, m)| (o.unwrap_or(edge), m.unwrap_or(edge)))
                .collect();
            plot = plot.series(
                Series::points(
                    format!(
                        "{} runs that did not complete (drawn at 2x the largest)",
                        stopped.len()
                    ),
                    pts,
                )
                .with_color((127, 127, 127)),
            );
        }
        let file = "scatter_records.png".to_string();
        write_png(&plot, &dir.join(&file)).map_err(drawing(dir, &file))?;
        Ok(vec![file])
    }
}

/// The error of drawing `file`.
pub(super) fn drawing<'a>(
    dir: &'a Path,
    file: &'a str,
) -> impl Fn(crate::report::plot::PlotError) -> StudyError + 'a {
    move |e| StudyError::Mismatch {
        path: dir.join(file).display().to_string(),
        reason: format!("drawing the figure: {e}"),
    }
}
