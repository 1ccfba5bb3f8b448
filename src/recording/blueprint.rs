//! The layout sent with every recording, so that a first-time viewer sees the story at once:
//! the platform in 3D on the left; on the right the attitude error, the loads against their
//! limits, the master axis and the events, top to bottom, every plot over the whole run.
//!
//! Written archetype by archetype rather than with the SDK's `Blueprint` builder: in rerun 0.36
//! the builder keeps its view ids private and has no setter for a time series view's axes or a
//! text log's levels, and the viewer's defaults open a plot on a window that follows the time
//! cursor (the last tens of seconds of a finished run), the events at DEBUG, and a 1..6 master
//! axis with ticks between the axes. The entity paths and archetypes are the ones the builder
//! writes (`viewport`, `container/<uuid>`, `view/<uuid>` and a view's properties under it).

use rerun::blueprint::components::{
    ColumnShare, ContainerKind, Corner2D, IncludedContent, LinkAxis, LockRangeDuringZoom,
    PanelState, QueryExpression, RootContainer, RowShare, TextLogColumn, TimeRange, TimelineName,
    ViewClass,
};
use rerun::blueprint::datatypes::{self as bpd, TextLogColumnKind};
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes as bp;
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, SerializedComponentBatch};

use super::schema as path;
use super::RecordingError;

/// One node of the layout: a container of nodes, or a view.
#[derive(Debug)]
pub enum Node {
    /// A horizontal, vertical or tabs container, with its children's shares (empty: equal).
    Container {
        /// Horizontal, vertical or tabs.
        kind: ContainerKind,
        /// The children, in order.
        children: Vec<Node>,
        /// Column (horizontal) or row (vertical) shares; empty for equal shares or tabs.
        shares: Vec<f32>,
    },
    /// A view.
    View(View),
}

/// A view: its class, title, origin and the properties it opens with.
#[derive(Debug)]
pub struct View {
    /// The viewer's class identifier ("3D", "TimeSeries", "TextLog", "TextDocument").
    pub class: &'static str,
    /// The title shown on its tab.
    pub name: &'static str,
    /// The entity its contents are relative to.
    pub origin: &'static str,
    /// The entities it shows: query expressions (`$origin/**`, `+ loads/limit/**`).
    pub contents: Vec<String>,
    /// View properties: the archetype's short name (the entity under the view) and its data.
    pub properties: Vec<(&'static str, Vec<SerializedComponentBatch>)>,
}

impl View {
    fn new(class: &'static str, name: &'static str, origin: &'static str) -> Self {
        Self {
            class,
            name,
            origin,
            contents: vec!["$origin/**".into()],
            properties: Vec::new(),
        }
    }

    fn showing(mut self, contents: &[&str]) -> Self {
        self.contents = contents.iter().map(|c| (*c).to_owned()).collect();
        self
    }

    /// A time series over the whole run: an x axis of its own (a linked one ignores its range)
    /// spanning every time the recording holds, whatever the time cursor.
    fn series(name: &'static str, origin: &'static str) -> Self {
        Self::new("TimeSeries", name, origin).with(
            "TimeAxis",
            &bp::TimeAxis::new()
                .with_link(LinkAxis::Independent)
                .with_view_range(TimeRange(rerun::datatypes::TimeRange::EVERYTHING))
                .with_zoom_lock(LockRangeDuringZoom(false.into())),
        )
    }

    fn with(mut self, name: &'static str, archetype: &dyn AsComponents) -> Self {
        self.properties
            .push((name, archetype.as_serialized_batches()));
        self
    }
}

/// The sp120 layout.
pub fn layout() -> Node {
    use ContainerKind::{Horizontal, Tabs, Vertical};
    let container = |kind, shares: &[f32], children| Node::Container {
        kind,
        children,
        shares: shares.to_vec(),
    };
    let view = Node::View;
    let legend = |corner| bp::PlotLegend::new().with_corner(corner).with_visible(true);
    // Twelve lines and two limits: a legend that tall hides the data and is cut at this
    // height; a line's name is in its tooltip.
    let loads = View::series("Loads (N): measured per axis, limits in black", "loads")
        .showing(&[
            &format!("+ {}/**", path::LOADS_MEASURED),
            &format!("+ {}/**", path::LOADS_LIMIT),
        ])
        .with("PlotLegend", &bp::PlotLegend::new().with_visible(false));
    // The master is one of 1..6: pinned a half-axis beyond each end, so each value sits on a
    // grid line of its own, not between ticks.
    let master = View::series("Master axis (1..6)", path::MASTER)
        .with("ScalarAxis", &bp::ScalarAxis::new().with_range([0.5, 6.5]))
        .with("PlotLegend", &bp::PlotLegend::new().with_visible(false));
    // The events from INFO up: a switch is INFO, a fallback of concern WARN, a fault ERROR;
    // the benign per-cycle notes (a master a hair ahead of its plan) are DEBUG. The entity
    // column goes, so that the text has the width.
    let column = |kind, visible: bool| {
        TextLogColumn(bpd::TextLogColumn {
            visible: visible.into(),
            kind,
        })
    };
    let events = View::new("TextLog", "Events", path::EVENTS)
        .with(
            "TextLogRows",
            &bp::TextLogRows::new().with_filter_by_log_level(["CRITICAL", "ERROR", "WARN", "INFO"]),
        )
        .with(
            "TextLogColumns",
            &bp::TextLogColumns::new().with_text_log_columns([
                column(TextLogColumnKind::LogLevel, true),
                column(TextLogColumnKind::Body, true),
                column(TextLogColumnKind::EntityPath, false),
            ]),
        );
    container(
        Horizontal,
        &[1.1, 1.0],
        vec![
            view(View::new("3D", "Platform (base frame, m)", path::WORLD)),
            container(
                Vertical,
                &[1.0, 1.2, 0.9, 1.0],
                vec![
                    view(
                        View::series("Attitude error (rad)", path::ERROR_ATTITUDE)
                            .with("PlotLegend", &legend(Corner2D::LeftTop)),
                    ),
                    view(loads),
                    view(master),
                    container(
                        Tabs,
                        &[],
                        vec![
                            view(events),
                            view(View::series("Predicted loads", path::LOADS_PREDICTED)),
                            view(View::series("Sliders (m)", "sliders")),
                            view(View::series("Lag (s)", path::TIME_INDEX_LAG)),
                            view(View::series(
                                "Table acceleration, achieved and target (m/s^2)",
                                "fidelity",
                            )),
                            view(View::series("Saturation", "saturation")),
                            view(View::new("TextDocument", "Platform", path::PLATFORM_INFO)),
                        ],
                    ),
                ],
            ),
        ],
    )
}

/// Sends the layout on `rec`, active and as the default for the application.
pub fn send(rec: &RecordingStream) -> Result<(), RecordingError> {
    let app = rec
        .store_info()
        .map(|info| info.application_id().clone())
        .unwrap_or_else(|| path::APPLICATION_ID.into());
    let (bp_rec, storage) = RecordingStreamBuilder::new(app)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    // The viewer reads a blueprint on this timeline.
    bp_rec.set_time_sequence("blueprint", 0);
    let mut ids = 0u128;
    let root = log_node(&bp_rec, &layout(), &mut ids)?;
    bp_rec.log(
        "viewport",
        &bp::ViewportBlueprint::new()
            .with_root_container(RootContainer(root.to_be_bytes().into()))
            .with_auto_layout(false)
            .with_auto_views(false),
    )?;
    // The side panels collapsed, so the views have the width; the time panel on simulated
    // time.
    for panel in ["blueprint_panel", "selection_panel"] {
        bp_rec.log(
            panel,
            &bp::PanelBlueprint::new().with_state(PanelState::Collapsed),
        )?;
    }
    bp_rec.log(
        "time_panel",
        &bp::TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(TimelineName(path::TIMELINE_SIM_TIME.into())),
    )?;
    let msgs = storage.take();
    let blueprint_id = match msgs.first() {
        Some(LogMsg::SetStoreInfo(info)) => info.info.store_id.clone(),
        _ => {
            return Err(RecordingError::Flush(
                "the blueprint stream produced no store info".into(),
            ))
        }
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}

/// Ids are numbered in the order the nodes are logged, so a layout always has the same ids.
fn next_id(ids: &mut u128) -> u128 {
    *ids += 1;
    // A fixed prefix keeps them apart from the viewer's own random (version 4) ids.
    (0x5312_0000_0000_4000_8000_0000_0000_0000u128) | *ids
}

/// The hyphenated form the viewer parses from `container/<uuid>` and `view/<uuid>`.
fn uuid_text(id: u128) -> String {
    let h = format!("{id:032x}");
    format!(
        "{}-{}-{}-{}-{}",
        &h[..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..]
    )
}

/// Logs `node` and everything under it; returns its id.
fn log_node(rec: &RecordingStream, node: &Node, ids: &mut u128) -> Result<u128, RecordingError> {
    let id = next_id(ids);
    match node {
        Node::View(v) => {
            let entity = format!("view/{}", uuid_text(id));
            rec.log(
                format!("{entity}/ViewContents"),
                &bp::ViewContents::new(
                    v.contents
                        .iter()
                        .map(|q| QueryExpression(q.as_str().into())),
                ),
            )?;
            rec.log(
                entity.as_str(),
                &bp::ViewBlueprint::new(ViewClass(v.class.into()))
                    .with_display_name(v.name)
                    .with_space_origin(v.origin),
            )?;
            for (name, batches) in &v.properties {
                rec.log_serialized_batches(format!("{entity}/{name}"), false, batches.clone())?;
            }
        }
        Node::Container {
            kind,
            children,
            shares,
        } => {
            let mut contents = Vec::with_capacity(children.len());
            for child in children {
                let child_id = log_node(rec, child, ids)?;
                let prefix = match child {
                    Node::View(_) => "view",
                    Node::Container { .. } => "container",
                };
                contents.push(IncludedContent(
                    format!("{prefix}/{}", uuid_text(child_id)).into(),
                ));
            }
            let mut arch = bp::ContainerBlueprint::new(*kind).with_contents(contents);
            match kind {
                ContainerKind::Horizontal if !shares.is_empty() => {
                    arch = arch.with_col_shares(shares.iter().map(|&s| ColumnShare(s.into())));
                }
                ContainerKind::Vertical if !shares.is_empty() => {
                    arch = arch.with_row_shares(shares.iter().map(|&s| RowShare(s.into())));
                }
                _ => {}
            }
            rec.log(format!("container/{}", uuid_text(id)), &arch)?;
        }
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uuid_text_is_the_hyphenated_form() {
        assert_eq!(
            uuid_text(0x0123_4567_89ab_cdef_0123_4567_89ab_cdefu128),
            "01234567-89ab-cdef-0123-456789abcdef"
        );
    }
}
