//! Reports: figures and tables written from computed results. [`plot`] writes PNG line plots,
//! [`heatmap`] PNG heat maps of ratios; [`trace`] collects per-cycle series from a run.

pub mod heatmap;
pub mod plot;
pub mod trace;
