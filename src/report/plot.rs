//! PNG line plots with several named series, linear or log10 axes, a title, axis labels and a
//! legend.
//!
//! ```no_run
//! use sp120::report::plot::{write_png, LinePlot, Scale, Series};
//!
//! let plot = LinePlot::new("sigma_bar(G1(jw))", "frequency [rad/s]", "sigma_bar [-]")
//!     .x_scale(Scale::Log10)
//!     .y_scale(Scale::Log10)
//!     .series(Series::line("K_a = 1", vec![(1e-3, 18.6), (1e-2, 9.0), (1e-1, 0.9)]));
//! write_png(&plot, std::path::Path::new("fig10.png"))?;
//! # Ok::<(), sp120::report::plot::PlotError>(())
//! ```
//!
//! Text uses DejaVu Sans embedded in the binary (`assets/fonts/`), registered once with
//! plotters' `ab_glyph` backend, so rendering needs no system fonts. Files are written to a
//! temporary file in the target's directory and renamed into place, so a reader never sees a
//! half-written PNG and a failed render leaves the old file (if any) untouched.
//!
//! Log axes are drawn by plotting `log10` of the data on a linear axis whose tick labels show the
//! original values; every point on a log axis must therefore be positive.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;

use crate::controller::ControllerKind;

/// The embedded text font.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Family name the font is registered under.
pub(crate) const FONT_FAMILY: &str = "sans-serif";

/// A bitmap drawing area, as the report's figures draw on.
pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// A drawing failure as the figures report it.
pub(super) fn draw_err(e: &dyn std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// The figures' text of `size`, anchored at `(h, v)`.
pub(super) fn text_style(
    root: &Area<'_>,
    size: f64,
    h: plotters::style::text_anchor::HPos,
    v: plotters::style::text_anchor::VPos,
) -> TextStyle<'static> {
    (FONT_FAMILY, size)
        .into_font()
        .into_text_style(root)
        .pos(plotters::style::text_anchor::Pos::new(h, v))
}

/// A y axis's label, read bottom to top, centred at `at`.
pub(super) fn draw_y_label(root: &Area<'_>, label: &str, at: (i32, i32)) -> Result<(), PlotError> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let style = (FONT_FAMILY, 15.0)
        .into_font()
        .transform(FontTransform::Rotate270)
        .into_text_style(root)
        .pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(label.to_string(), at, style))
        .map_err(|e| draw_err(&e))
}

/// Errors of [`write_png`].
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plot has no series, or a series has no points.
    #[error("nothing to plot: {0}")]
    Empty(String),
    /// A coordinate is NaN or infinite.
    #[error("series `{series}` point {index}: {axis} coordinate {value} is not finite")]
    NonFinite {
        /// Series name.
        series: String,
        /// Index of the point.
        index: usize,
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// The value.
        value: f64,
    },
    /// A coordinate on a log10 axis is zero or negative.
    #[error("series `{series}` point {index}: {axis} = {value} cannot go on a log10 axis")]
    NonPositiveOnLogAxis {
        /// Series name.
        series: String,
        /// Index of the point.
        index: usize,
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// The value.
        value: f64,
    },
    /// Width or height out of range.
    #[error("image size {width_px}x{height_px} px is outside 64..=8192 per side")]
    Size {
        /// Width \[px\].
        width_px: u32,
        /// Height \[px\].
        height_px: u32,
    },
    /// An explicit axis range is empty, inverted, non-finite, or non-positive on a log axis.
    #[error("invalid {axis} range {low}..{high}")]
    Range {
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// The embedded font could not be registered.
    #[error("the embedded font could not be loaded")]
    Font,
    /// plotters failed while drawing or encoding.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The output path has no file name.
    #[error("output path {0:?} has no file name")]
    Path(PathBuf),
    /// Moving the finished file into place failed.
    #[error(transparent)]
    Io(#[from] crate::atomic::AtomicWriteError),
}

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear axis.
    #[default]
    Linear,
    /// Logarithmic (base 10) axis; data must be positive.
    Log10,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A polyline through the points in order.
    #[default]
    Line,
    /// A small circle at each point.
    Points,
    /// Both.
    LineAndPoints,
}

/// One named series of `(x, y)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points in data units, drawn in order.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
    /// The colour (RGB); `None` takes the palette's colour for the series' position.
    pub color: Option<(u8, u8, u8)>,
}

impl Series {
    /// A line series.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: Style::Line,
            color: None,
        }
    }

    /// A scatter series.
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: Style::Points,
            color: None,
        }
    }

    /// The same series in `rgb`, so a quantity keeps its colour from figure to figure.
    pub fn with_color(mut self, rgb: (u8, u8, u8)) -> Self {
        self.color = Some(rgb);
        self
    }
}

/// One axis: label (put the unit in it, e.g. `"frequency [rad/s]"`), scale, optional range.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    /// Axis label with unit.
    pub label: String,
    /// Linear or log10.
    pub scale: Scale,
    /// Fixed `(low, high)` in data units; `None` fits the data with a 5% margin.
    pub range: Option<(f64, f64)>,
}

/// A line plot: title, two axes, series, image size.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Series, drawn in order with distinct colours.
    pub series: Vec<Series>,
    /// Image width \[px\], 64..=8192.
    pub width_px: u32,
    /// Image height \[px\], 64..=8192.
    pub height_px: u32,
}

impl LinePlot {
    /// An empty 1024x640 plot with linear axes.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x: Axis {
                label: x_label.into(),
                ..Axis::default()
            },
            y: Axis {
                label: y_label.into(),
                ..Axis::default()
            },
            series: Vec::new(),
            width_px: 1024,
            height_px: 640,
        }
    }

    /// Sets the x scale.
    pub fn x_scale(mut self, scale: Scale) -> Self {
        self.x.scale = scale;
        self
    }

    /// Sets the y scale.
    pub fn y_scale(mut self, scale: Scale) -> Self {
        self.y.scale = scale;
        self
    }

    /// Fixes the x range (data units).
    pub fn x_range(mut self, low: f64, high: f64) -> Self {
        self.x.range = Some((low, high));
        self
    }

    /// Fixes the y range (data units).
    pub fn y_range(mut self, low: f64, high: f64) -> Self {
        self.y.range = Some((low, high));
        self
    }

    /// Appends a series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Sets the image size \[px\].
    pub fn size(mut self, width_px: u32, height_px: u32) -> Self {
        self.width_px = width_px;
        self.height_px = height_px;
        self
    }
}

pub(crate) fn register_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

fn to_plot_space(scale: Scale, v: f64) -> f64 {
    match scale {
        Scale::Linear => v,
        Scale::Log10 => v.log10(),
    }
}

/// Tick label for a plot-space value: log axes show `10^v`; three significant digits, plain
/// notation from 1e-3 to 1e4 and scientific outside.
fn tick_label(scale: Scale, v: f64) -> String {
    let value = match scale {
        Scale::Linear => v,
        // Snap decades so 10^-3 prints as 0.001 rather than 0.0009999.
        Scale::Log10 if (v - v.round()).abs() < 1e-9 => 10f64.powi(v.round() as i32),
        Scale::Log10 => 10f64.powf(v),
    };
    let mag = value.abs();
    if mag < 1e-12 {
        return "0".to_string();
    }
    if (1e-3..1e4).contains(&mag) {
        let decimals = (2 - mag.log10().floor() as i32).max(0) as usize;
        let s = format!("{value:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" {
            "0".to_string()
        } else {
            s
        }
    } else {
        format!("{value:.2e}")
    }
}

/// Number of tick labels: one per decade on a log axis (so ticks land on powers of ten),
/// plotters' usual density on a linear one.
fn label_count(scale: Scale, low: f64, high: f64) -> usize {
    match scale {
        Scale::Linear => 10,
        Scale::Log10 => ((high - low).floor() as usize + 1).clamp(2, 12),
    }
}

/// Series colours: the ten Tableau colours, dark enough on white and distinct in print.
pub const COLOURS: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (255, 127, 14),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// One colour per controller label, the same in every figure of every report: the palette's
/// by the controller's place in the registry ([`ControllerKind::all`]), and its last colour
/// (grey) for a label that is no controller's.
pub fn controller_colour(label: &str) -> (u8, u8, u8) {
    let index = ControllerKind::parse(label, 1).map_or(COLOURS.len() - 1, |k| k.index());
    COLOURS[index.min(COLOURS.len() - 1)]
}

/// Checks the data and returns the plot-space points per series.
fn prepare(plot: &LinePlot) -> Result<Vec<Vec<(f64, f64)>>, PlotError> {
    if plot.series.is_empty() {
        return Err(PlotError::Empty("the plot has no series".into()));
    }
    if !(64..=8192).contains(&plot.width_px) || !(64..=8192).contains(&plot.height_px) {
        return Err(PlotError::Size {
            width_px: plot.width_px,
            height_px: plot.height_px,
        });
    }
    plot.series
        .iter()
        .map(|s| {
            if s.points.is_empty() {
                return Err(PlotError::Empty(format!(
                    "series `{}` has no points",
                    s.name
                )));
            }
            s.points
                .iter()
                .enumerate()
                .map(|(index, &(x, y))| {
                    for (axis, value, scale) in [("x", x, plot.x.scale), ("y", y, plot.y.scale)] {
                        if !value.is_finite() {
                            return Err(PlotError::NonFinite {
                                series: s.name.clone(),
                                index,
                                axis,
                                value,
                            });
                        }
                        if scale == Scale::Log10 && value <= 0.0 {
                            return Err(PlotError::NonPositiveOnLogAxis {
                                series: s.name.clone(),
                                index,
                                axis,
                                value,
                            });
                        }
                    }
                    Ok((
                        to_plot_space(plot.x.scale, x),
                        to_plot_space(plot.y.scale, y),
                    ))
                })
                .collect()
        })
        .collect()
}

/// Plot-space range of one axis: the explicit range, or the data's with a 5% margin.
fn axis_range(
    axis: &Axis,
    name: &'static str,
    values: impl Iterator<Item = f64>,
) -> Result<(f64, f64), PlotError> {
    if let Some((low, high)) = axis.range {
        let bad = !low.is_finite()
            || !high.is_finite()
            || low >= high
            || (axis.scale == Scale::Log10 && low <= 0.0);
        if bad {
            return Err(PlotError::Range {
                axis: name,
                low,
                high,
            });
        }
        return Ok((
            to_plot_space(axis.scale, low),
            to_plot_space(axis.scale, high),
        ));
    }
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    // A constant series still needs a non-empty range to draw on.
    let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    Ok((lo - 0.05 * span, hi + 0.05 * span))
}

fn draw(plot: &LinePlot, data: &[Vec<(f64, f64)>], path: &Path) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw(e.to_string());
    let root = BitMapBackend::new(path, (plot.width_px, plot.height_px)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    draw_on(&root, plot, data)?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Renders `plots` side by side into one PNG at `path` (each at its own width; the image is
/// as tall as the tallest), atomically.
pub fn write_png_row(plots: &[LinePlot], path: &Path) -> Result<(), PlotError> {
    if plots.is_empty() {
        return Err(PlotError::Empty("no plots to draw".into()));
    }
    let data = plots.iter().map(prepare).collect::<Result<Vec<_>, _>>()?;
    register_font()?;
    if path.file_name().is_none() {
        return Err(PlotError::Path(path.to_path_buf()));
    }
    let width: u32 = plots.iter().map(|p| p.width_px).sum();
    let height = plots.iter().map(|p| p.height_px).max().unwrap_or(64);
    crate::atomic::write_with(path, |tmp| {
        let err = |e: &dyn std::fmt::Display| PlotError::Draw(e.to_string());
        let root = BitMapBackend::new(tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut rest = root.clone();
        for (plot, data) in plots.iter().zip(&data) {
            let (left, right) = rest.split_horizontally(plot.width_px);
            draw_on(&left, plot, data)?;
            rest = right;
        }
        root.present().map_err(|e| err(&e))?;
        Ok(())
    })
}

fn draw_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    plot: &LinePlot,
    data: &[Vec<(f64, f64)>],
) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw(e.to_string());
    let (x0, x1) = axis_range(&plot.x, "x", data.iter().flatten().map(|p| p.0))?;
    let (y0, y1) = axis_range(&plot.y, "y", data.iter().flatten().map(|p| p.1))?;
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, (FONT_FAMILY, 24))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(88)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let (xs, ys) = (plot.x.scale, plot.y.scale);
    chart
        .configure_mesh()
        .x_desc(plot.x.label.as_str())
        .y_desc(plot.y.label.as_str())
        .x_labels(label_count(xs, x0, x1))
        .y_labels(label_count(ys, y0, y1))
        .x_label_formatter(&|v| tick_label(xs, *v))
        .y_label_formatter(&|v| tick_label(ys, *v))
        .label_style((FONT_FAMILY, 15))
        .axis_desc_style((FONT_FAMILY, 17))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, (series, points)) in plot.series.iter().zip(data).enumerate() {
        let (r, g, b) = series.color.unwrap_or(COLOURS[i % COLOURS.len()]);
        let color = RGBColor(r, g, b).to_rgba();
        let stroke = color.stroke_width(2);
        if matches!(series.style, Style::Line | Style::LineAndPoints) {
            chart
                .draw_series(LineSeries::new(points.iter().copied(), stroke))
                .map_err(|e| err(&e))?
                .label(series.name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], stroke));
        }
        if matches!(series.style, Style::Points | Style::LineAndPoints) {
            let anno = chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| err(&e))?;
            if series.style == Style::Points {
                anno.label(series.name.as_str())
                    .legend(move |(x, y)| Circle::new((x + 12, y), 3, color.filled()));
            }
        }
    }
    chart
        .configure_series_labels()
        .label_font((FONT_FAMILY, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}

/// Renders `plot` to a PNG at `path`, atomically (temporary file in the same directory, then
/// rename). The parent directory must exist.
pub fn write_png(plot: &LinePlot, path: &Path) -> Result<(), PlotError> {
    let data = prepare(plot)?;
    register_font()?;
    if path.file_name().is_none() {
        return Err(PlotError::Path(path.to_path_buf()));
    }
    // The image encoder picks the format from the extension, which the temporary name keeps.
    crate::atomic::write_with(path, |tmp| draw(plot, &data, tmp))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sp120-plot-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_a_png_and_leaves_no_temporary_file() {
        let dir = scratch_dir("ok");
        let path = dir.join("bode.png");
        let a: Vec<(f64, f64)> = (0..50)
            .map(|i| {
                let w = 10f64.powf(-3.0 + i as f64 * 0.1);
                (w, 1.0 / (1.0 + w * w).sqrt())
            })
            .collect();
        let b: Vec<(f64, f64)> = a.iter().map(|&(w, g)| (w, 0.5 * g)).collect();
        let plot = LinePlot::new("Test: two series", "frequency [rad/s]", "gain [-]")
            .x_scale(Scale::Log10)
            .y_scale(Scale::Log10)
            .series(Series::line("first", a))
            .series(Series::points("second", b));
        write_png(&plot, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp."))
            .collect();
        assert!(leftovers.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_data_is_an_error_and_writes_nothing() {
        let dir = scratch_dir("bad");
        let path = dir.join("bad.png");
        let plot = LinePlot::new("t", "x [m]", "y [m]")
            .y_scale(Scale::Log10)
            .series(Series::line("s", vec![(0.0, 1.0), (1.0, 0.0)]));
        assert!(matches!(
            write_png(&plot, &path),
            Err(PlotError::NonPositiveOnLogAxis {
                index: 1,
                axis: "y",
                ..
            })
        ));
        let plot = LinePlot::new("t", "x", "y").series(Series::line("s", vec![(f64::NAN, 1.0)]));
        assert!(matches!(
            write_png(&plot, &path),
            Err(PlotError::NonFinite { .. })
        ));
        assert!(matches!(
            write_png(&LinePlot::new("t", "x", "y"), &path),
            Err(PlotError::Empty(_))
        ));
        let missing_dir = dir.join("no/such/dir/p.png");
        let plot =
            LinePlot::new("t", "x", "y").series(Series::line("s", vec![(0.0, 1.0), (1.0, 2.0)]));
        assert!(write_png(&plot, &missing_dir).is_err());
        assert!(!path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_registered_controller_has_its_own_colour_and_an_unknown_label_the_grey() {
        let all = ControllerKind::all();
        assert!(all.len() < COLOURS.len(), "the palette needs a colour more");
        let mut colours: Vec<_> = all.iter().map(|k| controller_colour(&k.label())).collect();
        colours.sort();
        colours.dedup();
        assert_eq!(colours.len(), all.len());
        let grey = controller_colour("no such controller");
        assert_eq!(grey, COLOURS[COLOURS.len() - 1]);
        assert!(!colours.contains(&grey));
    }

    #[test]
    fn log_tick_labels_show_data_values() {
        assert_eq!(tick_label(Scale::Log10, -3.0), "0.001");
        assert_eq!(tick_label(Scale::Log10, 1.0), "10");
        assert_eq!(tick_label(Scale::Log10, -6.0), "1.00e-6");
        assert_eq!(tick_label(Scale::Log10, 0.5), "3.16");
        assert_eq!(tick_label(Scale::Linear, 2.5), "2.5");
        assert_eq!(tick_label(Scale::Linear, 1200.0), "1200");
    }
}
