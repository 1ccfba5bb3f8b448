//! The presets of a comparison, each resolved into the configuration its runs use: the base
//! with the preset's `[cueing]` (a named preset replaces it; a file lays its table over it, as
//! `--cueing FILE` does), the controller and the duration.

use std::path::Path;

use super::{CompareError, CompareRequest};
use crate::config::{Config, ConfigSources};
use crate::controller::ControllerKind;
use crate::cueing::{CueingSettings, PRESETS};
use crate::platform::Platform;

/// One preset, ready to run.
pub(super) struct Preset {
    /// Its label in the tables: the name, or the file's stem.
    pub label: String,
    /// Where it came from: the name or the file, as given.
    pub source: String,
    /// The configuration of its runs.
    pub config: Config,
    /// The platform.
    pub platform: Platform,
}

/// Refuses a label that cannot be a CSV cell or a Markdown table cell as written.
pub(super) fn check_label(what: &'static str, label: &str) -> Result<(), CompareError> {
    let bad = |reason: &str| CompareError::Label {
        what,
        label: crate::input::escape_controls(label),
        reason: reason.into(),
    };
    if label.is_empty() {
        return Err(bad("an empty name"));
    }
    if label.contains([',', '"', '|']) || crate::input::first_control(label).is_some() {
        return Err(bad(
            "a name may not hold a comma, a quote, a `|` or a control character",
        ));
    }
    Ok(())
}

/// The layer of preset `name`: a named preset, or a `.toml` file holding only `[cueing]`.
fn layer(base: ConfigSources, name: &str) -> Result<(String, ConfigSources), CompareError> {
    if let Some(preset) = CueingSettings::preset(name) {
        let value = toml::Value::try_from(&preset).map_err(|e| CompareError::PresetContent {
            path: name.into(),
            message: e.to_string(),
        })?;
        return Ok((name.to_string(), base.flag("--presets", "cueing", value)));
    }
    if !name.ends_with(".toml") {
        return Err(CompareError::UnknownPreset {
            name: crate::input::escape_controls(name),
            known: PRESETS.join(", "),
        });
    }
    let path = Path::new(name);
    let text =
        crate::input::read_regular_to_string(path).map_err(|source| CompareError::PresetRead {
            path: name.into(),
            source,
        })?;
    let content = |message: String| CompareError::PresetContent {
        path: name.into(),
        message,
    };
    let table: toml::Table = toml::from_str(&text).map_err(|e| content(e.message().into()))?;
    if let Some(other) = table.keys().find(|k| *k != "cueing") {
        return Err(content(format!(
            "holds `{other}`: a preset holds only a [cueing] table, so that the presets differ \
             in their cueing alone"
        )));
    }
    if !table.get("cueing").is_some_and(toml::Value::is_table) {
        return Err(content("holds no [cueing] table".into()));
    }
    let label = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let sources = base
        .overlay_text(name, &text)
        .map_err(|source| CompareError::Config {
            preset: label.clone(),
            source,
        })?;
    Ok((label, sources))
}

/// The presets of `request`, resolved and checked, in its order.
pub(super) fn resolve(request: &CompareRequest) -> Result<Vec<Preset>, CompareError> {
    if request.presets.is_empty() {
        return Err(CompareError::Empty("no presets to compare"));
    }
    if let Some(d) = request.duration_s.filter(|d| !(d.is_finite() && *d > 0.0)) {
        return Err(CompareError::Duration { value: d });
    }
    let mut out: Vec<Preset> = Vec::new();
    for name in &request.presets {
        let (label, mut sources) = layer(request.base.clone(), name.trim())?;
        check_label("preset", &label)?;
        if out.iter().any(|p| p.label == label) {
            return Err(CompareError::Label {
                what: "preset",
                label,
                reason: "named twice (a file's label is its stem)".into(),
            });
        }
        if let Some(c) = &request.controller {
            let value = toml::Value::String(c.clone());
            sources = sources.flag("--controller", "controller.kind", value);
        }
        if let Some(d) = request.duration_s {
            sources = sources.flag("--duration", "run.duration_s", toml::Value::Float(d));
        }
        let config = sources.resolve().map_err(|source| CompareError::Config {
            preset: label.clone(),
            source,
        })?;
        ControllerKind::parse(&config.controller.kind, config.controller.fixed_master).map_err(
            |source| CompareError::Controller {
                preset: label.clone(),
                source,
            },
        )?;
        let platform = Platform::shipped(&config.platform).map_err(CompareError::Platform)?;
        out.push(Preset {
            label,
            source: name.trim().to_string(),
            config,
            platform,
        });
    }
    Ok(out)
}

/// `presets.toml`: each preset's source and the `[cueing]` its runs used.
pub(super) fn presets_toml(presets: &[Preset]) -> String {
    let mut text = String::from(
        "# The presets of this comparison: where each came from and the [cueing] its runs used\n\
         # (sp120 cueing-compare).\n",
    );
    for p in presets {
        let mut table = toml::Table::new();
        table.insert("source".into(), toml::Value::String(p.source.clone()));
        if let Ok(toml::Value::Table(c)) = toml::Value::try_from(&p.config.cueing) {
            table.insert("cueing".into(), toml::Value::Table(c));
        }
        let mut outer = toml::Table::new();
        outer.insert(p.label.clone(), toml::Value::Table(table));
        text.push('\n');
        text.push_str(&toml::to_string(&outer).unwrap_or_default());
    }
    text
}
