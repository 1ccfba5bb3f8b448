//! PNG heat maps of ratios: a grid of panels, each a table of cells over two categorical axes,
//! coloured on a log scale diverging at 1 (blue below, red above), with the value and a note
//! written in each cell and some cells framed.
//!
//! ```no_run
//! use sp120::report::heatmap::{write_png, HeatCell, HeatMap, Panel};
//!
//! let cell = |v: f64| HeatCell { value: Some(v), note: String::new(), marked: false };
//! let map = HeatMap::new("switching / best fixed", "force [N]", "amplitude [-]")
//!     .x_ticks(["600", "800"])
//!     .y_ticks(["0.6", "1.0"])
//!     .panel(Panel::new("payload 0 kg", vec![cell(0.5), cell(1.0), cell(1.0), cell(2.0)]));
//! write_png(&map, std::path::Path::new("regime.png"))?;
//! # Ok::<(), sp120::report::plot::PlotError>(())
//! ```
//!
//! Written like [`super::plot`]: the embedded font, atomically.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::plot::{draw_err, draw_y_label, register_font, text_style, Area, PlotError};

/// One cell of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatCell {
    /// The ratio; `None` draws the cell grey with a dash.
    pub value: Option<f64>,
    /// A second line of text under the value (may be empty).
    pub note: String,
    /// Framed in black.
    pub marked: bool,
}

/// One panel: a title and its cells, row by row from the first y tick (drawn at the bottom),
/// the x ticks fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Drawn above the panel.
    pub title: String,
    /// `x_ticks.len() * y_ticks.len()` cells.
    pub cells: Vec<HeatCell>,
}

impl Panel {
    /// A panel with these cells.
    pub fn new(title: impl Into<String>, cells: Vec<HeatCell>) -> Self {
        Self {
            title: title.into(),
            cells,
        }
    }
}

/// A heat map: shared axes and colour scale, panels laid out in `columns`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    title: String,
    x_label: String,
    y_label: String,
    x_ticks: Vec<String>,
    y_ticks: Vec<String>,
    panels: Vec<Panel>,
    columns: usize,
    /// Ratios at or beyond `span` (or its inverse) get the full colour.
    span: f64,
    legend: String,
    panel_px: (u32, u32),
}

impl HeatMap {
    /// An empty map; ratios saturate the colour at 10 and 0.1 unless [`Self::span`] says
    /// otherwise.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_ticks: Vec::new(),
            y_ticks: Vec::new(),
            panels: Vec::new(),
            columns: 1,
            span: 10.0,
            legend: String::new(),
            panel_px: (520, 360),
        }
    }

    /// The x axis's categories, left to right.
    pub fn x_ticks<S: Into<String>>(mut self, ticks: impl IntoIterator<Item = S>) -> Self {
        self.x_ticks = ticks.into_iter().map(Into::into).collect();
        self
    }

    /// The y axis's categories, bottom to top.
    pub fn y_ticks<S: Into<String>>(mut self, ticks: impl IntoIterator<Item = S>) -> Self {
        self.y_ticks = ticks.into_iter().map(Into::into).collect();
        self
    }

    /// Adds a panel.
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Panels per row of the figure.
    pub fn columns(mut self, columns: usize) -> Self {
        self.columns = columns.max(1);
        self
    }

    /// The ratio (> 1) that gets the full colour.
    pub fn span(mut self, span: f64) -> Self {
        self.span = span;
        self
    }

    /// A line of explanation under the colour bar.
    pub fn legend(mut self, text: impl Into<String>) -> Self {
        self.legend = text.into();
        self
    }

    fn check(&self) -> Result<(), PlotError> {
        if self.panels.is_empty() || self.x_ticks.is_empty() || self.y_ticks.is_empty() {
            return Err(PlotError::Empty(
                "the heat map has no panels or no ticks".into(),
            ));
        }
        if !(self.span.is_finite() && self.span > 1.0) {
            return Err(PlotError::Range {
                axis: "colour",
                low: 1.0 / self.span,
                high: self.span,
            });
        }
        let n = self.x_ticks.len() * self.y_ticks.len();
        for p in &self.panels {
            if p.cells.len() != n {
                return Err(PlotError::Empty(format!(
                    "panel `{}` has {} cells, the axes {n}",
                    p.title,
                    p.cells.len()
                )));
            }
            if let Some(v) = p
                .cells
                .iter()
                .filter_map(|c| c.value)
                .find(|v| v.is_nan() || *v < 0.0)
            {
                return Err(PlotError::NonFinite {
                    series: p.title.clone(),
                    index: 0,
                    axis: "value",
                    value: v,
                });
            }
        }
        Ok(())
    }
}

/// The cell colour of `ratio`: white at 1, blue below, red above, full at `span`.
pub fn ratio_colour(ratio: f64, span: f64) -> RGBColor {
    let t = if ratio <= 0.0 {
        -1.0
    } else {
        (ratio.log10() / span.log10()).clamp(-1.0, 1.0)
    };
    let toward = |(r, g, b): (u8, u8, u8), t: f64| {
        let mix = |c: u8| (255.0 + (f64::from(c) - 255.0) * t).round() as u8;
        RGBColor(mix(r), mix(g), mix(b))
    };
    if t < 0.0 {
        toward((33, 102, 172), -t)
    } else {
        toward((178, 24, 43), t)
    }
}

fn format_value(v: f64) -> String {
    if v.is_infinite() {
        "inf".into()
    } else if v >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

/// Text of `size` centred on its anchor.
fn centred(root: &Area<'_>, size: f64) -> TextStyle<'static> {
    text_style(root, size, HPos::Center, VPos::Center)
}

fn draw(map: &HeatMap, path: &Path) -> Result<(), PlotError> {
    let cols = map.columns.min(map.panels.len());
    let rows = map.panels.len().div_ceil(cols);
    let (pw, ph) = map.panel_px;
    let (width, height) = (pw * cols as u32 + 40, ph * rows as u32 + 150);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    root.draw(&Text::new(
        map.title.clone(),
        (width as i32 / 2, 22),
        centred(&root, 22.0),
    ))
    .map_err(|e| draw_err(&e))?;
    for (k, panel) in map.panels.iter().enumerate() {
        let origin = (
            20 + (k % cols) as i32 * pw as i32,
            50 + (k / cols) as i32 * ph as i32,
        );
        draw_panel(&root, map, panel, origin)?;
    }
    draw_colour_bar(&root, map, (width as i32, height as i32))?;
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

/// One panel, its top left corner at `(ox, oy)`: title, cells, ticks and axis labels.
fn draw_panel(
    root: &Area<'_>,
    map: &HeatMap,
    panel: &Panel,
    (ox, oy): (i32, i32),
) -> Result<(), PlotError> {
    let (pw, ph) = map.panel_px;
    let (nx, ny) = (map.x_ticks.len() as i32, map.y_ticks.len() as i32);
    // The grid's box inside the panel: room for the y ticks on the left, the x ticks and the
    // axis label below, the panel title above.
    let (gx0, gy0) = (ox + 96, oy + 34);
    let (gx1, gy1) = (ox + pw as i32 - 16, oy + ph as i32 - 60);
    let (cw, ch) = ((gx1 - gx0) / nx, (gy1 - gy0) / ny);
    let text = |t: String, at: (i32, i32), size: f64| {
        root.draw(&Text::new(t, at, centred(root, size)))
            .map_err(|e| draw_err(&e))
    };
    text(panel.title.clone(), ((gx0 + gx1) / 2, oy + 16), 17.0)?;
    for (i, cell) in panel.cells.iter().enumerate() {
        let (ix, iy) = (i as i32 % nx, i as i32 / nx);
        let x = gx0 + ix * cw;
        let y = gy0 + (ny - 1 - iy) * ch;
        let fill = cell
            .value
            .map_or(RGBColor(220, 220, 220), |v| ratio_colour(v, map.span));
        root.draw(&Rectangle::new([(x, y), (x + cw, y + ch)], fill.filled()))
            .map_err(|e| draw_err(&e))?;
        let frame = if cell.marked {
            BLACK.stroke_width(4)
        } else {
            RGBColor(160, 160, 160).stroke_width(1)
        };
        let inset = if cell.marked { 2 } else { 0 };
        root.draw(&Rectangle::new(
            [(x + inset, y + inset), (x + cw - inset, y + ch - inset)],
            frame,
        ))
        .map_err(|e| draw_err(&e))?;
        let value = cell.value.map_or("-".into(), format_value);
        let has_note = !cell.note.is_empty();
        let vy = y + ch / 2 - if has_note { 9 } else { 0 };
        text(value, (x + cw / 2, vy), 17.0)?;
        if has_note {
            text(cell.note.clone(), (x + cw / 2, y + ch / 2 + 11), 12.0)?;
        }
    }
    for (ix, t) in map.x_ticks.iter().enumerate() {
        text(t.clone(), (gx0 + ix as i32 * cw + cw / 2, gy1 + 14), 14.0)?;
    }
    text(map.x_label.clone(), ((gx0 + gx1) / 2, gy1 + 38), 15.0)?;
    for (iy, t) in map.y_ticks.iter().enumerate() {
        let y = gy0 + (ny - 1 - iy as i32) * ch + ch / 2;
        text(t.clone(), (gx0 - 26, y), 14.0)?;
    }
    draw_y_label(root, &map.y_label, (ox + 18, (gy0 + gy1) / 2))
}

/// The colour bar under the panels: ratios from 1/span to span on a log scale.
fn draw_colour_bar(
    root: &Area<'_>,
    map: &HeatMap,
    (width, height): (i32, i32),
) -> Result<(), PlotError> {
    let (bx0, bx1, by) = (width / 2 - 200, width / 2 + 200, height - 84);
    let steps = 80;
    for s in 0..steps {
        let t = -1.0 + 2.0 * (f64::from(s) + 0.5) / f64::from(steps);
        let x = bx0 + (bx1 - bx0) * s / steps;
        let x_next = bx0 + (bx1 - bx0) * (s + 1) / steps;
        root.draw(&Rectangle::new(
            [(x, by), (x_next, by + 16)],
            ratio_colour(map.span.powf(t), map.span).filled(),
        ))
        .map_err(|e| draw_err(&e))?;
    }
    for (t, x) in [
        (1.0 / map.span, bx0),
        (1.0, (bx0 + bx1) / 2),
        (map.span, bx1),
    ] {
        root.draw(&Text::new(
            format_value(t)
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string(),
            (x, by + 30),
            centred(root, 14.0),
        ))
        .map_err(|e| draw_err(&e))?;
    }
    root.draw(&Text::new(
        map.legend.clone(),
        (width / 2, by + 54),
        centred(root, 14.0),
    ))
    .map_err(|e| draw_err(&e))?;
    Ok(())
}

/// Renders `map` to a PNG at `path`, atomically. The parent directory must exist.
pub fn write_png(map: &HeatMap, path: &Path) -> Result<(), PlotError> {
    map.check()?;
    register_font()?;
    if path.file_name().is_none() {
        return Err(PlotError::Path(path.to_path_buf()));
    }
    crate::atomic::write_with(path, |tmp| draw(map, tmp))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(v: Option<f64>) -> HeatCell {
        HeatCell {
            value: v,
            note: "1 tripped".into(),
            marked: v.is_none(),
        }
    }

    #[test]
    fn colours_are_white_at_one_and_saturate_at_the_span() {
        assert_eq!(ratio_colour(1.0, 10.0), RGBColor(255, 255, 255));
        assert_eq!(ratio_colour(0.1, 10.0), RGBColor(33, 102, 172));
        assert_eq!(ratio_colour(0.01, 10.0), RGBColor(33, 102, 172));
        assert_eq!(ratio_colour(10.0, 10.0), RGBColor(178, 24, 43));
        assert_eq!(ratio_colour(f64::INFINITY, 10.0), RGBColor(178, 24, 43));
        assert_eq!(ratio_colour(0.0, 10.0), RGBColor(33, 102, 172));
    }

    #[test]
    fn writes_a_png_and_refuses_a_panel_of_the_wrong_size() {
        let dir = std::env::temp_dir().join(format!("sp120-heatmap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("map.png");
        let map = HeatMap::new("t", "x", "y")
            .x_ticks(["a", "b"])
            .y_ticks(["c"])
            .legend("blue: better")
            .columns(2)
            .panel(Panel::new("one", vec![cell(Some(0.3)), cell(None)]))
            .panel(Panel::new(
                "two",
                vec![cell(Some(f64::INFINITY)), cell(Some(1.0))],
            ));
        write_png(&map, &path).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
        let bad = map
            .clone()
            .panel(Panel::new("three", vec![cell(Some(1.0))]));
        assert!(matches!(
            write_png(&bad, &dir.join("bad.png")),
            Err(PlotError::Empty(m)) if m.contains("three")
        ));
        assert!(!dir.join("bad.png").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
