//! `study.json`: what a study directory holds rows of: the spec, its records (with a digest of
//! their files), the resolved base configuration and the shards run into it. A run, a resume,
//! a merge and a report compare it with what they are given, point by point.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::points::{Layout, Shard};
use super::spec::{SpecError, Study, StudySpec};
use super::table::value_cell;
use super::StudyError;
use crate::controller::ControllerKind;
use crate::outdir::{fnv1a, json_differences, FNV1A_BASIS};

/// One record as the manifest keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct RecordEntry {
    pub name: String,
    pub x: PathBuf,
    pub y: PathBuf,
    /// FNV-1a of both files' bytes, so that a record edited in place is another record;
    /// absent in manifests written before it was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub digest: Option<String>,
}

/// The manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Manifest {
    pub sp120_version: String,
    pub spec_file: String,
    pub spec: StudySpec,
    pub records: Vec<RecordEntry>,
    pub points: usize,
    pub base_config: serde_json::Value,
    /// The shards whose rows the directory holds (`i/n`); absent for the whole study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shards: Option<Vec<String>>,
}

fn digest(x: &Path, y: &Path) -> Result<String, StudyError> {
    let read = |p: &Path| {
        std::fs::read(p).map_err(|source| StudyError::Io {
            what: "reading",
            path: p.to_path_buf(),
            source,
        })
    };
    let hash = fnv1a(read(x)?, FNV1A_BASIS);
    Ok(format!("{:016x}", fnv1a(read(y)?, fnv1a([0xff], hash))))
}

impl Manifest {
    /// The manifest of `study` run as `shard`.
    pub fn of(study: &Study, shard: Option<Shard>) -> Result<Self, StudyError> {
        let base = study
            .sources(&[], None)
            .and_then(|s| s.resolve())
            .map_err(|source| SpecError::Config {
                path: study.path.display().to_string(),
                layer: format!("the base scenario {}", study.scenario.display()),
                source,
            })?;
        let records = study
            .records
            .iter()
            .map(|r| {
                Ok(RecordEntry {
                    name: r.name.clone(),
                    x: r.x.clone(),
                    y: r.y.clone(),
                    digest: Some(digest(&r.x, &r.y)?),
                })
            })
            .collect::<Result<_, StudyError>>()?;
        Ok(Self {
            sp120_version: env!("CARGO_PKG_VERSION").into(),
            spec_file: study.path.display().to_string(),
            spec: study.spec.clone(),
            records,
            points: study.points_len(),
            base_config: serde_json::to_value(&base).unwrap_or(serde_json::Value::Null),
            shards: shard.map(|s| vec![s.to_string()]),
        })
    }

    /// `dir/study.json`, or `None` when there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>, StudyError> {
        let path = dir.join("study.json");
        let text = match crate::input::read_regular_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(StudyError::Io {
                    what: "reading",
                    path,
                    source,
                })
            }
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| StudyError::Manifest {
                path,
                reason: e.to_string(),
            })
    }

    /// Writes `dir/study.json` whole or not at all.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        let path = dir.join("study.json");
        let text = serde_json::to_string_pretty(self).map_err(|e| StudyError::Manifest {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        crate::atomic::write(&path, text.as_bytes()).map_err(|e| StudyError::Io {
            what: "writing",
            path,
            source: e.source,
        })
    }

    /// The shards the directory holds rows of; `None` for all.
    pub fn shards(&self, path: &Path) -> Result<Option<Vec<Shard>>, StudyError> {
        self.shards
            .as_ref()
            .map(|list| {
                list.iter()
                    .map(|s| {
                        s.parse().map_err(|_| StudyError::Manifest {
                            path: path.join("study.json"),
                            reason: format!("shards: `{s}` is not i/n"),
                        })
                    })
                    .collect()
            })
            .transpose()
    }

    /// The shards after `shard` is run into the directory too.
    pub fn with_shard(mut self, shard: Option<Shard>) -> Self {
        self.shards = match (self.shards.take(), shard) {
            (Some(mut list), Some(s)) => {
                if !list.contains(&s.to_string()) {
                    list.push(s.to_string());
                }
                Some(list)
            }
            _ => None,
        };
        self
    }

    /// The layout of the points the manifest describes.
    pub fn layout(&self, dir: &Path) -> Result<Layout, StudyError> {
        let controllers =
            ControllerKind::parse_list(&self.spec.controllers.join(","), 1).map_err(|e| {
                StudyError::Manifest {
                    path: dir.join("study.json"),
                    reason: format!("spec.controllers: {e}"),
                }
            })?;
        let mut axes = Vec::new();
        for (key, values) in &self.spec.axes {
            let toml::Value::Array(values) = values else {
                return Err(StudyError::Manifest {
                    path: dir.join("study.json"),
                    reason: format!("spec.axes.{key} is not a list"),
                });
            };
            axes.push((key.clone(), values.iter().map(value_cell).collect()));
        }
        let layout = Layout {
            records: if self.records.is_empty() {
                vec!["scenario".into()]
            } else {
                self.records.iter().map(|r| r.name.clone()).collect()
            },
            controllers: controllers.iter().map(ControllerKind::label).collect(),
            axes,
        };
        if layout.len() != self.points {
            return Err(StudyError::Manifest {
                path: dir.join("study.json"),
                reason: format!(
                    "points is {}, its spec and records give {}",
                    self.points,
                    layout.len()
                ),
            });
        }
        Ok(layout)
    }

    /// What differs between the study this manifest describes and `given`, in words: the
    /// controllers, each axis, the records (by name and content), the base configuration (by
    /// dotted key) and the scoring. Empty when they are the same study.
    pub fn differences(&self, given: &Self) -> Vec<String> {
        let mut out = Vec::new();
        let (a, b) = (&self.spec, &given.spec);
        if a.controllers != b.controllers {
            out.push(format!(
                "controllers {:?} here, {:?} given",
                a.controllers, b.controllers
            ));
        }
        for key in a
            .axes
            .keys()
            .chain(b.axes.keys().filter(|k| !a.axes.contains_key(*k)))
        {
            match (a.axes.get(key), b.axes.get(key)) {
                (Some(x), Some(y)) if x == y => {}
                (Some(x), Some(y)) => out.push(format!("axis `{key}` is {x} here, {y} given")),
                (Some(_), None) => out.push(format!("axis `{key}` is not in the given spec")),
                (None, _) => out.push(format!("axis `{key}` is not in this directory's spec")),
            }
        }
        let names = |m: &Self| m.records.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
        if names(self) != names(given) {
            out.push(format!(
                "records {} here, {} given",
                names(self).join(" "),
                names(given).join(" ")
            ));
        } else {
            for (x, y) in self.records.iter().zip(&given.records) {
                if let (Some(dx), Some(dy)) = (&x.digest, &y.digest) {
                    if dx != dy {
                        out.push(format!(
                            "record {}: its files' contents differ ({} here, {} given)",
                            x.name, dx, dy
                        ));
                    }
                }
            }
        }
        let mut config = Vec::new();
        json_differences("", &self.base_config, &given.base_config, &mut config);
        let shown = config.len().min(5);
        out.extend(
            config
                .drain(..shown)
                .map(|d| format!("base configuration: {d}")),
        );
        if !config.is_empty() {
            out.push(format!("base configuration: {} more keys", config.len()));
        }
        if a.scoring != b.scoring {
            out.push("[scoring] differs".into());
        }
        out
    }
}
