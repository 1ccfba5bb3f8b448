//! `study merge`: the parts of a sharded study joined into one `runs.csv`, every point once.
//! Every row of every part is checked against the study (as a report would), the parts must
//! be parts of one study, and none may be being written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::manifest::Manifest;
use super::rows::{self, Checked};
use super::StudyError;
use crate::outdir::DirLock;

/// One part's manifest and checked rows.
struct Part {
    dir: PathBuf,
    manifest: Manifest,
    checked: Checked,
    _reading: Option<DirLock>,
}

fn read_part(dir: &Path) -> Result<Part, StudyError> {
    let reading = DirLock::shared(dir)?;
    let manifest = Manifest::read(dir)?.ok_or_else(|| StudyError::NotAStudy {
        path: dir.to_path_buf(),
    })?;
    let layout = manifest.layout(dir)?;
    let csv = dir.join("runs.csv");
    let checked = rows::check(&csv, &rows::read_text(&csv)?, &layout, None)?;
    rows::refuse(&csv, &checked)?;
    Ok(Part {
        dir: dir.to_path_buf(),
        manifest,
        checked,
        _reading: reading,
    })
}

/// Joins the parts in `dirs` into `out` (`study.json` and `runs.csv`, rows by point), after
/// checking that they are parts of one study and hold every point exactly once. `out` may
/// hold the same study already (a merge run again), not another.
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
    let mut rows: BTreeMap<usize, (&str, &Path)> = BTreeMap::new();
    for p in &parts {
        let differences = first.manifest.differences(&p.manifest);
        if p.checked.header != first.checked.header || !differences.is_empty() {
            return Err(StudyError::OtherStudy {
                path: p.dir.clone(),
                differences: if differences.is_empty() {
                    vec![format!(
                        "its runs.csv header is not that of {}",
                        first.dir.display()
                    )]
                } else {
                    differences
                },
            });
        }
        for (point, row) in &p.checked.rows {
            if let Some((_, other)) = rows.insert(*point, (&row.text, &p.dir)) {
                return Err(StudyError::Mismatch {
                    path: p.dir.display().to_string(),
                    reason: format!("point {point} is also in {}", other.display()),
                });
            }
        }
    }
    let total = first.manifest.points;
    let missing: Vec<usize> = (0..total).filter(|i| !rows.contains_key(i)).collect();
    if !missing.is_empty() {
        return Err(StudyError::Incomplete {
            path: out.to_path_buf(),
            missing: missing.len(),
            expected: total,
            first: missing.into_iter().take(20).collect(),
            remedy: "merge every part of the study",
        });
    }
    std::fs::create_dir_all(out).map_err(|source| StudyError::Io {
        what: "creating",
        path: out.to_path_buf(),
        source,
    })?;
    let _writing = DirLock::exclusive(out)?;
    let merged = Manifest {
        shards: None,
        ..first.manifest.clone()
    };
    if let Some(there) = Manifest::read(out)? {
        let differences = there.differences(&merged);
        if !differences.is_empty() {
            return Err(StudyError::OtherStudy {
                path: out.to_path_buf(),
                differences,
            });
        }
    }
    let mut csv = first.checked.header.clone();
    csv.push('\n');
    for (line, _) in rows.values() {
        csv.push_str(line);
        csv.push('\n');
    }
    // The rows first: a merge stopped between the two leaves the old manifest, whose points
    // the new rows are (it was checked to be this study).
    let path = out.join("runs.csv");
    crate::atomic::write(&path, csv.as_bytes()).map_err(|e| StudyError::Io {
        what: "writing",
        path,
        source: e.source,
    })?;
    merged.write(out)?;
    Ok(rows.len())
}
