//! The output directory made ready for a run, under its lock: empty for a fresh study,
//! emptied of a study with `--force`, or checked to hold this study's rows for a resume, the
//! bad and failed ones dropped so that they run again.

use std::collections::BTreeSet;
use std::path::Path;

use super::manifest::Manifest;
use super::points::{Layout, Shard};
use super::rows::{self, Checked};
use super::{OutMode, Study, StudyError};

/// What is done and what is to be told.
pub(super) struct Prepared {
    /// Points whose rows are in `runs.csv` and stay.
    pub done: BTreeSet<usize>,
    /// Rows dropped to run again: point (or line) and why.
    pub dropped: Vec<(usize, String)>,
}

/// The files and directories a study writes into its directory, which `--force` removes.
fn is_study_output(name: &str) -> bool {
    matches!(
        name,
        "runs.csv" | "study.json" | "report.md" | "ties.csv" | "recordings"
    ) || name.ends_with(".png")
}

/// Removes what a study wrote into `dir`, and nothing else.
fn clear(dir: &Path, names: &[String]) -> Result<(), StudyError> {
    Ok(crate::outdir::clear(dir, names, is_study_output)?)
}

/// Makes `out` ready for `study` (its `shard`) in `mode`, and writes the manifest and the
/// rows that stay. Must be called with the directory's lock held.
pub(super) fn prepare(
    study: &Study,
    out: &Path,
    mode: OutMode,
    shard: Option<Shard>,
) -> Result<Prepared, StudyError> {
    let names = crate::outdir::entries(out)?;
    let given = Manifest::of(study, shard)?;
    let csv = out.join("runs.csv");
    let header = super::header(&study.axes);
    let mut prepared = Prepared {
        done: BTreeSet::new(),
        dropped: Vec::new(),
    };
    let existing = match mode {
        OutMode::Fresh if !names.is_empty() => {
            return Err(StudyError::NotEmpty {
                path: out.to_path_buf(),
                entries: names.into_iter().take(5).collect(),
            })
        }
        OutMode::Force => {
            clear(out, &names)?;
            None
        }
        OutMode::Fresh => None,
        OutMode::Resume => match Manifest::read(out)? {
            Some(m) => Some(m),
            None if names.iter().any(|n| n == "runs.csv") => {
                return Err(StudyError::NotAStudy {
                    path: out.to_path_buf(),
                })
            }
            None if !names.is_empty() => {
                return Err(StudyError::NotEmpty {
                    path: out.to_path_buf(),
                    entries: names.into_iter().take(5).collect(),
                })
            }
            None => None,
        },
    };
    let manifest = match existing {
        None => given,
        Some(m) => {
            let differences = m.differences(&given);
            if !differences.is_empty() {
                return Err(StudyError::OtherStudy {
                    path: out.to_path_buf(),
                    differences,
                });
            }
            let shards = m.with_shard(shard).shards;
            if csv.exists() {
                let checked = rows::check(
                    &csv,
                    &rows::read_text(&csv)?,
                    &Layout::of(study),
                    Some(&header),
                )?;
                keep(&csv, &header, checked, &mut prepared)?;
            }
            Manifest { shards, ..given }
        }
    };
    manifest.write(out)?;
    if prepared.done.is_empty() && prepared.dropped.is_empty() {
        write_rows(&csv, &header, std::iter::empty())?;
    }
    Ok(prepared)
}

/// Keeps the rows that belong and did not fail; rewrites `csv` without the others.
fn keep(
    csv: &Path,
    header: &str,
    checked: Checked,
    prepared: &mut Prepared,
) -> Result<(), StudyError> {
    for b in &checked.bad {
        prepared
            .dropped
            .push((b.line, format!("line {}: {}", b.line, b.problem)));
    }
    let mut kept: Vec<(usize, String)> = Vec::new();
    for (point, row) in checked.rows {
        if row.run.outcome == "failed" {
            prepared
                .dropped
                .push((row.line, format!("line {}: point {point} failed", row.line)));
        } else {
            prepared.done.insert(point);
            kept.push((row.line, row.text));
        }
    }
    prepared.dropped.sort();
    if !prepared.dropped.is_empty() {
        kept.sort();
        write_rows(csv, header, kept.iter().map(|(_, t)| t.as_str()))?;
    }
    Ok(())
}

/// `csv` with `header` and `rows`, whole or not at all.
fn write_rows<'a>(
    csv: &Path,
    header: &str,
    rows: impl Iterator<Item = &'a str>,
) -> Result<(), StudyError> {
    let mut text = format!("{header}\n");
    for r in rows {
        text.push_str(r);
        text.push('\n');
    }
    crate::atomic::write(csv, text.as_bytes()).map_err(|e| StudyError::Io {
        what: "writing",
        path: csv.to_path_buf(),
        source: e.source,
    })
}
