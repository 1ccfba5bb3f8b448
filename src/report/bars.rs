//! PNG grouped bar charts: panels of categories (the groups along x), one bar per series in
//! each group, on a linear axis from zero, with a legend; a missing value is written as a
//! note in its bar's place instead of a bar.
//!
//! ```no_run
//! use sp120::report::bars::{write_png, BarPanel, BarSeries};
//!
//! let panel = BarPanel::new("specific force", "RMS error [m/s^2]", ["fx", "fy", "fz"])
//!     .series(BarSeries::new("classical", vec![Some(0.48), Some(0.06), Some(0.62)]))
//!     .series(BarSeries::new("mpc", vec![Some(0.30), None, Some(0.61)]));
//! write_png("perceived error", &[panel], 1, std::path::Path::new("bars.png"))?;
//! # Ok::<(), sp120::report::plot::PlotError>(())
//! ```
//!
//! Written like [`super::plot`]: the embedded font, the same palette, atomically.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::plot::{draw_y_label, register_font, Area, PlotError, COLOURS, FONT_FAMILY};

/// One series: a value per group (`None`: no bar, the panel's note instead).
#[derive(Debug, Clone, PartialEq)]
pub struct BarSeries {
    /// Legend text.
    pub name: String,
    /// One per group.
    pub values: Vec<Option<f64>>,
    /// The colour; `None` takes the palette's colour for the series' position.
    pub color: Option<(u8, u8, u8)>,
}

impl BarSeries {
    /// A series in the palette's colour for its position.
    pub fn new(name: impl Into<String>, values: Vec<Option<f64>>) -> Self {
        Self {
            name: name.into(),
            values,
            color: None,
        }
    }
}

/// One panel: its groups, the series, and what a missing value is written as.
#[derive(Debug, Clone, PartialEq)]
pub struct BarPanel {
    /// Drawn above the panel.
    pub title: String,
    /// The value axis's label, with its unit.
    pub y_label: String,
    /// The groups, left to right.
    pub groups: Vec<String>,
    /// The series, bars left to right within each group.
    pub series: Vec<BarSeries>,
    /// Written in a missing bar's place.
    pub missing_note: String,
}

impl BarPanel {
    /// A panel without series; a missing value is written as `-`.
    pub fn new<S: Into<String>>(
        title: impl Into<String>,
        y_label: impl Into<String>,
        groups: impl IntoIterator<Item = S>,
    ) -> Self {
        Self {
            title: title.into(),
            y_label: y_label.into(),
            groups: groups.into_iter().map(Into::into).collect(),
            series: Vec::new(),
            missing_note: "-".into(),
        }
    }

    /// Appends a series.
    pub fn series(mut self, series: BarSeries) -> Self {
        self.series.push(series);
        self
    }

    /// What a missing value is written as.
    pub fn missing(mut self, note: impl Into<String>) -> Self {
        self.missing_note = note.into();
        self
    }

    fn check(&self) -> Result<(), PlotError> {
        if self.groups.is_empty() || self.series.is_empty() {
            return Err(PlotError::Empty(format!(
                "bar panel `{}` has no groups or no series",
                self.title
            )));
        }
        for s in &self.series {
            if s.values.len() != self.groups.len() {
                return Err(PlotError::Empty(format!(
                    "series `{}` has {} values, the panel {} groups",
                    s.name,
                    s.values.len(),
                    self.groups.len()
                )));
            }
            for (index, v) in s.values.iter().enumerate() {
                if let Some(value) = v.filter(|v| !v.is_finite() || *v < 0.0) {
                    return Err(PlotError::NonFinite {
                        series: s.name.clone(),
                        index,
                        axis: "y",
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    /// The top of the value axis: a round number above the largest value.
    fn top(&self) -> f64 {
        let max = self
            .series
            .iter()
            .flat_map(|s| s.values.iter().flatten())
            .fold(0.0f64, |a, b| a.max(*b));
        if max <= 0.0 {
            return 1.0;
        }
        let step = nice_step(max / 4.0);
        (max / step).floor() * step + step
    }
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let decade = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * decade)
}

fn tick(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() {
        "0".into()
    } else {
        s.into()
    }
}

const PANEL_PX: (i32, i32) = (620, 380);

fn draw_panel(root: &Area<'_>, panel: &BarPanel, origin: (i32, i32)) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Draw(e.to_string());
    let style = |size: f64, h: HPos, v: VPos| {
        (FONT_FAMILY, size)
            .into_font()
            .into_text_style(root)
            .pos(Pos::new(h, v))
    };
    let (ox, oy) = origin;
    let (gx0, gy0) = (ox + 90, oy + 34);
    let (gx1, gy1) = (ox + PANEL_PX.0 - 16, oy + PANEL_PX.1 - 70);
    let text = |t: &str, at: (i32, i32), s| root.draw(&Text::new(t.to_string(), at, s));
    text(
        &panel.title,
        ((gx0 + gx1) / 2, oy + 14),
        style(17.0, HPos::Center, VPos::Center),
    )
    .map_err(|e| err(&e))?;
    let top = panel.top();
    let y_of = |v: f64| gy1 - ((gy1 - gy0) as f64 * (v / top).min(1.0)).round() as i32;
    let step = nice_step(top / 5.0);
    let mut v = 0.0;
    while v <= top * (1.0 + 1e-9) {
        let y = y_of(v);
        root.draw(&PathElement::new(
            vec![(gx0, y), (gx1, y)],
            RGBColor(225, 225, 225).stroke_width(1),
        ))
        .map_err(|e| err(&e))?;
        text(
            &tick(v),
            (gx0 - 6, y),
            style(13.0, HPos::Right, VPos::Center),
        )
        .map_err(|e| err(&e))?;
        v += step;
    }
    let (ng, ns) = (panel.groups.len() as i32, panel.series.len() as i32);
    let gw = (gx1 - gx0) / ng;
    let bw = ((gw - 16) / ns).max(1);
    for (g, name) in panel.groups.iter().enumerate() {
        let x0 = gx0 + g as i32 * gw + (gw - bw * ns) / 2;
        for (s, series) in panel.series.iter().enumerate() {
            let (r, gr, b) = series.color.unwrap_or(COLOURS[s % COLOURS.len()]);
            let x = x0 + s as i32 * bw;
            match series.values[g] {
                Some(value) => root.draw(&Rectangle::new(
                    [(x + 1, y_of(value)), (x + bw - 1, gy1)],
                    RGBColor(r, gr, b).filled(),
                )),
                None => root.draw(&Text::new(
                    panel.missing_note.clone(),
                    (x + bw / 2, gy1 - 4),
                    style(11.0, HPos::Center, VPos::Bottom)
                        .transform(FontTransform::Rotate270)
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                )),
            }
            .map_err(|e| err(&e))?;
        }
        text(
            name,
            (gx0 + g as i32 * gw + gw / 2, gy1 + 14),
            style(14.0, HPos::Center, VPos::Center),
        )
        .map_err(|e| err(&e))?;
    }
    root.draw(&PathElement::new(
        vec![(gx0, gy0), (gx0, gy1), (gx1, gy1)],
        BLACK.stroke_width(1),
    ))
    .map_err(|e| err(&e))?;
    draw_y_label(root, &panel.y_label, (ox + 16, (gy0 + gy1) / 2))?;
    // The legend, one entry per series, under the groups.
    let entry = (gx1 - gx0) / ns;
    for (s, series) in panel.series.iter().enumerate() {
        let (r, g, b) = series.color.unwrap_or(COLOURS[s % COLOURS.len()]);
        let x = gx0 + s as i32 * entry;
        let y = gy1 + 42;
        root.draw(&Rectangle::new(
            [(x, y - 6), (x + 14, y + 6)],
            RGBColor(r, g, b).filled(),
        ))
        .map_err(|e| err(&e))?;
        text(
            &series.name,
            (x + 20, y),
            style(13.0, HPos::Left, VPos::Center),
        )
        .map_err(|e| err(&e))?;
    }
    Ok(())
}

/// Renders `panels` under `title`, `columns` panels a row, to a PNG at `path`, atomically.
/// The parent directory must exist.
pub fn write_png(
    title: &str,
    panels: &[BarPanel],
    columns: usize,
    path: &Path,
) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Empty("no bar panels to draw".into()));
    }
    for p in panels {
        p.check()?;
    }
    register_font()?;
    if path.file_name().is_none() {
        return Err(PlotError::Path(path.to_path_buf()));
    }
    let cols = columns.clamp(1, panels.len());
    let rows = panels.len().div_ceil(cols);
    let width = PANEL_PX.0 as u32 * cols as u32 + 40;
    let height = PANEL_PX.1 as u32 * rows as u32 + 50;
    crate::atomic::write_with(path, |tmp| {
        let err = |e: &dyn std::fmt::Display| PlotError::Draw(e.to_string());
        let root = BitMapBackend::new(tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let centred = (FONT_FAMILY, 22.0)
            .into_font()
            .into_text_style(&root)
            .pos(Pos::new(HPos::Center, VPos::Center));
        root.draw(&Text::new(
            title.to_string(),
            (width as i32 / 2, 22),
            centred,
        ))
        .map_err(|e| err(&e))?;
        for (k, panel) in panels.iter().enumerate() {
            let origin = (
                20 + (k % cols) as i32 * PANEL_PX.0,
                44 + (k / cols) as i32 * PANEL_PX.1,
            );
            draw_panel(&root, panel, origin)?;
        }
        root.present().map_err(|e| err(&e))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_and_ticks() {
        assert_eq!(nice_step(0.13), 0.2);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(0.001), 0.001);
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(0.0), "0");
        let p = BarPanel::new("t", "y", ["a"]).series(BarSeries::new("s", vec![Some(0.62)]));
        assert!((p.top() - 0.8).abs() < 1e-12, "{}", p.top());
    }

    #[test]
    fn writes_a_png_and_refuses_bad_panels() {
        let dir = std::env::temp_dir().join(format!("sp120-bars-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bars.png");
        let panel = BarPanel::new("one", "RMS [m/s^2]", ["fx", "fy"])
            .missing("tripped")
            .series(BarSeries::new("a", vec![Some(0.4), None]))
            .series(BarSeries::new("b", vec![Some(0.2), Some(0.1)]));
        write_png("title", &[panel.clone(), panel.clone()], 2, &path).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
        let bad = panel
            .clone()
            .series(BarSeries::new("c", vec![Some(f64::NAN), Some(1.0)]));
        assert!(matches!(
            write_png("t", &[bad], 1, &dir.join("bad.png")),
            Err(PlotError::NonFinite { .. })
        ));
        let short = panel.series(BarSeries::new("d", vec![Some(1.0)]));
        assert!(matches!(
            write_png("t", &[short], 1, &dir.join("bad.png")),
            Err(PlotError::Empty(m)) if m.contains('d')
        ));
        assert!(!dir.join("bad.png").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
