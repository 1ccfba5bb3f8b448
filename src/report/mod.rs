//! Reports: figures and tables written from computed results. [`plot`] writes PNG line plots;
//! [`trace`] collects per-cycle series from a run.

pub mod plot;
pub mod trace;
