//! Reports: figures and tables written from computed results. [`plot`] writes PNG line plots.

pub mod plot;
