//! Reports: figures and tables written from computed results. [`plot`] writes PNG line plots,
//! [`heatmap`] PNG heat maps of ratios, [`bars`] PNG grouped bar charts; [`trace`] collects
//! per-cycle series from a run.

pub mod bars;
pub mod heatmap;
pub mod plot;
pub mod trace;
