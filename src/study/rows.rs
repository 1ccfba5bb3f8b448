//! `runs.csv` read back and checked row by row against the study it belongs to: every cell
//! parsed, the point's index within the study, its record, controller and axis values those
//! of that point, each point once, the last line whole. A resume drops and reruns what fails;
//! a merge and a report refuse it, naming the line.

use std::collections::BTreeMap;
use std::path::Path;

use super::manifest::Manifest;
use super::points::Layout;
use super::report::{Reader, Run};
use super::table::split;
use super::StudyError;
use crate::outdir::DirLock;

/// Why a row is not one of the study's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RowProblem {
    /// The file ends inside this line: a writer was stopped mid-row.
    #[error("cut short (no line end)")]
    Cut,
    /// Not as many cells as the header.
    #[error("{found} cells, the header has {expected}")]
    Cells {
        /// Cells in the row.
        found: usize,
        /// Columns in the header.
        expected: usize,
    },
    /// The first cell is not a point index.
    #[error("`{cell}` is not a point index")]
    Index {
        /// The cell.
        cell: String,
    },
    /// An index past the study's points.
    #[error("point {point} is not in the study, which has {points} points")]
    UnknownPoint {
        /// The index.
        point: usize,
        /// The study's points.
        points: usize,
    },
    /// The record, controller or axis values are not those of the point.
    #[error("point {point} is `{expected}` in the study, the row says `{found}`")]
    Key {
        /// The index.
        point: usize,
        /// What the row names.
        found: String,
        /// What the study's point is.
        expected: String,
    },
    /// The point has another row too.
    #[error("point {point} is also on line {other_line}")]
    Duplicate {
        /// The index.
        point: usize,
        /// The line of another of its rows.
        other_line: usize,
    },
    /// A metric cell does not parse or is out of range.
    #[error("{reason}")]
    Value {
        /// What is wrong.
        reason: String,
    },
}

/// One row that belongs.
#[derive(Debug, Clone)]
pub(crate) struct GoodRow {
    /// 1-based line number.
    pub line: usize,
    /// The row as written.
    pub text: String,
    /// It parsed.
    pub run: Run,
}

/// A row that does not.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BadRow {
    /// 1-based line number.
    pub line: usize,
    /// Why.
    pub problem: RowProblem,
}

/// A `runs.csv` checked against a layout.
#[derive(Debug, Clone)]
pub(crate) struct Checked {
    /// The header line.
    pub header: String,
    /// The rows that belong, by point.
    pub rows: BTreeMap<usize, GoodRow>,
    /// The rows that do not, in line order; every row of a point given twice is here.
    pub bad: Vec<BadRow>,
}

/// The first cells of a header for `layout`: `point,record,controller`, the axes.
fn key_columns(layout: &Layout) -> Vec<String> {
    let mut cols = vec!["point".to_string(), "record".into(), "controller".into()];
    cols.extend(layout.axes.iter().map(|(k, _)| k.clone()));
    cols
}

fn one_row(
    reader: &Reader,
    layout: &Layout,
    points: usize,
    line: &str,
) -> Result<(usize, Run), RowProblem> {
    let cells = split(line);
    if cells.len() != reader.width() {
        return Err(RowProblem::Cells {
            found: cells.len(),
            expected: reader.width(),
        });
    }
    let point: usize = cells[0].parse().map_err(|_| RowProblem::Index {
        cell: cells[0].clone(),
    })?;
    let expected = layout
        .key(point)
        .ok_or(RowProblem::UnknownPoint { point, points })?;
    let found = &cells[1..1 + expected.len()];
    if found != expected.as_slice() {
        return Err(RowProblem::Key {
            point,
            found: found.join(","),
            expected: expected.join(","),
        });
    }
    let run = reader
        .run(&cells)
        .map_err(|reason| RowProblem::Value { reason })?;
    Ok((point, run))
}

/// Checks `text` (the contents of `csv`) against `layout`. The header must name the layout's
/// point columns; `exact`, when given, is the whole header it must be.
pub(crate) fn check(
    csv: &Path,
    text: &str,
    layout: &Layout,
    exact: Option<&str>,
) -> Result<Checked, StudyError> {
    let mut lines = text.split_inclusive('\n');
    let header = lines.next().unwrap_or("").trim_end_matches(['\n', '\r']);
    let keys = key_columns(layout);
    let named = header
        .split(',')
        .take(keys.len())
        .eq(keys.iter().map(String::as_str));
    if !named || exact.is_some_and(|e| e != header) {
        return Err(StudyError::Header {
            path: csv.to_path_buf(),
            found: header.to_string(),
            expected: exact.map_or_else(|| format!("{},...", keys.join(",")), String::from),
        });
    }
    let reader = Reader::new(header).map_err(|reason| StudyError::Header {
        path: csv.to_path_buf(),
        found: header.to_string(),
        expected: reason,
    })?;
    let points = layout.len();
    let mut rows: BTreeMap<usize, GoodRow> = BTreeMap::new();
    let mut bad = Vec::new();
    let mut twice = BTreeMap::new();
    for (n, raw) in lines.enumerate() {
        let line = n + 2;
        let Some(body) = raw.strip_suffix('\n') else {
            bad.push(BadRow {
                line,
                problem: RowProblem::Cut,
            });
            continue;
        };
        let body = body.trim_end_matches('\r');
        match one_row(&reader, layout, points, body) {
            Err(problem) => bad.push(BadRow { line, problem }),
            Ok((point, run)) => {
                if let Some(first) = rows.get(&point).map(|r| r.line) {
                    twice.entry(point).or_insert(line);
                    bad.push(BadRow {
                        line,
                        problem: RowProblem::Duplicate {
                            point,
                            other_line: first,
                        },
                    });
                } else {
                    rows.insert(
                        point,
                        GoodRow {
                            line,
                            text: body.to_string(),
                            run,
                        },
                    );
                }
            }
        }
    }
    // A point given twice is given by neither: which of its rows is right is not known.
    for (point, second) in &twice {
        if let Some(first) = rows.remove(point) {
            bad.push(BadRow {
                line: first.line,
                problem: RowProblem::Duplicate {
                    point: *point,
                    other_line: *second,
                },
            });
        }
    }
    bad.sort_by_key(|b| b.line);
    Ok(Checked {
        header: header.to_string(),
        rows,
        bad,
    })
}

/// Reads `csv` whole.
pub(crate) fn read_text(csv: &Path) -> Result<String, StudyError> {
    crate::input::read_regular_to_string(csv).map_err(|source| StudyError::Io {
        what: "reading",
        path: csv.to_path_buf(),
        source,
    })
}

/// The first bad row as the error a merge or a report refuses with.
pub(crate) fn refuse(csv: &Path, checked: &Checked) -> Result<(), StudyError> {
    match checked.bad.first() {
        None => Ok(()),
        Some(b) => Err(StudyError::Row {
            path: csv.to_path_buf(),
            line: b.line,
            problem: b.problem.clone(),
            more: checked.bad.len() - 1,
        }),
    }
}

/// The rows of a study directory as a report reads them: `study.json` must be there, no
/// writer may hold the directory, every row must belong and every point of the shards the
/// directory holds must be there once. In the file's order.
pub(crate) fn read_study(dir: &Path) -> Result<Vec<GoodRow>, StudyError> {
    let _reading = DirLock::shared(dir)?;
    let manifest = Manifest::read(dir)?.ok_or_else(|| StudyError::NotAStudy {
        path: dir.to_path_buf(),
    })?;
    let layout = manifest.layout(dir)?;
    let shards = manifest.shards(dir)?;
    let csv = dir.join("runs.csv");
    let checked = check(&csv, &read_text(&csv)?, &layout, None)?;
    refuse(&csv, &checked)?;
    let missing: Vec<usize> = (0..layout.len())
        .filter(|i| layout.in_shards(*i, shards.as_deref()) && !checked.rows.contains_key(i))
        .collect();
    if !missing.is_empty() {
        return Err(StudyError::Incomplete {
            path: csv,
            missing: missing.len(),
            expected: (0..layout.len())
                .filter(|i| layout.in_shards(*i, shards.as_deref()))
                .count(),
            first: missing.into_iter().take(10).collect(),
            remedy: "finish the study with `sp120 study run SPEC --out DIR --resume`",
        });
    }
    if let Some((point, row)) = checked
        .rows
        .iter()
        .find(|(i, _)| !layout.in_shards(**i, shards.as_deref()))
    {
        return Err(StudyError::Row {
            path: csv,
            line: row.line,
            problem: RowProblem::Value {
                reason: format!(
                    "point {point} is not in the shards this directory holds ({})",
                    manifest.shards.unwrap_or_default().join(", ")
                ),
            },
            more: 0,
        });
    }
    let mut rows: Vec<GoodRow> = checked.rows.into_values().collect();
    rows.sort_by_key(|r| r.line);
    Ok(rows)
}
