//! The layout sent with every recording, so that a first-time viewer sees the story at once:
//! the platform in 3D on the left; on the right the attitude error, the loads against their
//! limits, the master axis and the events, top to bottom.

use rerun::blueprint::{
    Blueprint, BlueprintActivation, Horizontal, Spatial3DView, Tabs, TextDocumentView, TextLogView,
    TimeSeriesView, Vertical,
};
use rerun::RecordingStream;

use super::schema as path;
use super::RecordingError;

/// The sp120 layout.
pub fn layout() -> Blueprint {
    let scene = Spatial3DView::new("Platform (base frame, m)").with_origin(path::WORLD);
    let attitude = TimeSeriesView::new("Attitude error (rad)").with_origin(path::ERROR_ATTITUDE);
    let loads = TimeSeriesView::new("Loads: predicted, measured, limits (N)").with_origin("loads");
    let master = TimeSeriesView::new("Master axis").with_origin(path::MASTER);
    let sliders = TimeSeriesView::new("Slider positions (m)").with_origin("sliders");
    let lag = TimeSeriesView::new("Time-index lag (s)").with_origin(path::TIME_INDEX_LAG);
    let saturation = TimeSeriesView::new("Saturation flags").with_origin("saturation");
    let events = TextLogView::new("Events").with_origin(path::EVENTS);
    let info = TextDocumentView::new("Platform").with_origin(path::PLATFORM_INFO);
    Blueprint::new(
        Horizontal::new([
            scene.into(),
            Vertical::new([
                attitude.into(),
                loads.into(),
                master.into(),
                Tabs::new([
                    events.into(),
                    sliders.into(),
                    lag.into(),
                    saturation.into(),
                    info.into(),
                ])
                .into(),
            ])
            .with_row_shares([1.0, 1.2, 0.6, 1.0])
            .into(),
        ])
        .with_column_shares([1.2, 1.0]),
    )
    .with_auto_views(false)
}

/// Sends the layout on `rec`, active and as the default for the application.
pub fn send(rec: &RecordingStream) -> Result<(), RecordingError> {
    layout().send(rec, BlueprintActivation::default())?;
    Ok(())
}
