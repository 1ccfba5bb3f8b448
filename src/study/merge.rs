//! `study merge`: the parts of a sharded study joined into one `runs.csv`, every point once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::StudyError;

/// One part's manifest and rows.
struct Part {
    dir: PathBuf,
    manifest: serde_json::Value,
    header: String,
    rows: Vec<(usize, String)>,
}

fn read_part(dir: &Path) -> Result<Part, StudyError> {
    let io =
        |what: &'static str, path: PathBuf| move |source| StudyError::Io { what, path, source };
    let mpath = dir.join("study.json");
    let text = std::fs::read_to_string(&mpath).map_err(io("reading", mpath.clone()))?;
    let manifest: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| StudyError::Mismatch {
            path: mpath.display().to_string(),
            reason: format!("it is not a study manifest: {e}"),
        })?;
    let csv = dir.join("runs.csv");
    let text = std::fs::read_to_string(&csv).map_err(io("reading", csv.clone()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("").to_string();
    let rows = lines
        .map(|l| {
            let point = l
                .split(',')
                .next()
                .and_then(|c| c.parse().ok())
                .ok_or_else(|| StudyError::Mismatch {
                    path: csv.display().to_string(),
                    reason: format!("row `{l}` has no point index"),
                })?;
            Ok((point, l.to_string()))
        })
        .collect::<Result<_, StudyError>>()?;
    Ok(Part {
        dir: dir.to_path_buf(),
        manifest,
        header,
        rows,
    })
}

/// Joins the parts in `dirs` into `out` (`study.json` and `runs.csv`, rows by point), after
/// checking that they are parts of one study and hold every point exactly once.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize, StudyError> {
    let parts = dirs
        .iter()
        .map(|d| read_part(d))
        .collect::<Result<Vec<_>, _>>()?;
    let Some(first) = parts.first() else {
        return Err(StudyError::Mismatch {
            path: out.display().to_string(),
            reason: "no parts to merge".into(),
        });
    };
    let same = |p: &Part, key: &str| p.manifest[key] == first.manifest[key];
    let mut rows: BTreeMap<usize, (String, &Path)> = BTreeMap::new();
    for p in &parts {
        if p.header != first.header || !same(p, "spec") || !same(p, "points") {
            return Err(StudyError::Mismatch {
                path: p.dir.display().to_string(),
                reason: format!("not a part of the study in {}", first.dir.display()),
            });
        }
        for (point, line) in &p.rows {
            if let Some((_, other)) = rows.insert(*point, (line.clone(), &p.dir)) {
                return Err(StudyError::Mismatch {
                    path: p.dir.display().to_string(),
                    reason: format!("point {point} is also in {}", other.display()),
                });
            }
        }
    }
    let total = first.manifest["points"].as_u64().unwrap_or(0) as usize;
    let missing: Vec<String> = (0..total)
        .filter(|i| !rows.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        let shown = missing
            .iter()
            .take(20)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        return Err(StudyError::Mismatch {
            path: out.display().to_string(),
            reason: format!(
                "{} of {total} points are missing from the parts: {shown}{}",
                missing.len(),
                if missing.len() > 20 { ", ..." } else { "" }
            ),
        });
    }
    let mut csv = first.header.clone();
    csv.push('\n');
    for (line, _) in rows.values() {
        csv.push_str(line);
        csv.push('\n');
    }
    let write = |path: PathBuf, bytes: &[u8]| {
        crate::atomic::write(&path, bytes).map_err(|e| StudyError::Io {
            what: "writing",
            path,
            source: e.source,
        })
    };
    let manifest = serde_json::to_string_pretty(&first.manifest).unwrap_or_default();
    write(out.join("study.json"), manifest.as_bytes())?;
    write(out.join("runs.csv"), csv.as_bytes())?;
    Ok(rows.len())
}
