//! The tuning's directory: `tune.json` (what it is a tuning of) and `evaluations.csv` (one row
//! per candidate, a generation at a time), made ready for a fresh run, a `--force` or a
//! `--resume`, and read back.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::spec::{TuneSpec, Tuning};
use super::{OutMode, TuneError};
use crate::cueing::perception::CHANNEL_NAMES;
use crate::outdir::{quote, split};

/// The files `sp120 tune` writes, which `--force` removes (and nothing else).
pub(super) const OWN_FILES: &[&str] = &[
    "tune.json",
    "evaluations.csv",
    "best.toml",
    "scores.md",
    "scores.csv",
    "convergence.png",
];

/// A parameter as `tune.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct ParamEntry {
    key: String,
    lo: f64,
    hi: f64,
    start: f64,
    integer: bool,
}

/// A flight as `tune.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct FlightEntry {
    name: String,
    set: String,
    source: String,
    digest: String,
}

/// The optimiser, as `tune.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Optimiser {
    #[serde(rename = "crate")]
    krate: String,
    version: String,
    seed: u64,
    population: usize,
    sigma0: f64,
    coordinates: String,
}

/// `tune.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Manifest {
    sp120_version: String,
    spec_file: String,
    spec: TuneSpec,
    optimiser: Optimiser,
    parameters: Vec<ParamEntry>,
    flights: Vec<FlightEntry>,
    base_cueing: serde_json::Value,
    objective: String,
}

impl Manifest {
    pub(super) fn of(t: &Tuning) -> Self {
        let flights = [("training", &t.training), ("held_out", &t.held_out)]
            .into_iter()
            .flat_map(|(set, list)| {
                list.iter().map(move |f| FlightEntry {
                    name: f.name.clone(),
                    set: set.into(),
                    source: f.source.clone(),
                    digest: f.digest.clone(),
                })
            })
            .collect();
        Self {
            sp120_version: env!("CARGO_PKG_VERSION").into(),
            spec_file: t.path.display().to_string(),
            spec: t.spec.clone(),
            optimiser: Optimiser {
                krate: super::search::CRATE.into(),
                version: super::search::VERSION.into(),
                seed: t.spec.seed,
                population: t.spec.population,
                sigma0: t.spec.sigma0,
                coordinates:
                    "each parameter's range mapped to [0, 1]; candidates clamped into it, \
                              the optimiser told the squared distance beyond it"
                        .into(),
            },
            parameters: t
                .params
                .iter()
                .map(|p| ParamEntry {
                    key: p.key.clone(),
                    lo: p.lo,
                    hi: p.hi,
                    start: p.start,
                    integer: p.integer,
                })
                .collect(),
            flights,
            base_cueing: serde_json::to_value(&t.base_cueing).unwrap_or(serde_json::Value::Null),
            objective: "weighted mean over training flights and channels of the RMS perceived \
                        error over the larger of a still platform's and the perception threshold; \
                        infeasible: 1000 (1 + share of flights infeasible)"
                .into(),
        }
    }

    /// What differs from `given`, the spec file's name and the number of generations aside:
    /// the search's state does not depend on how many generations follow, so a resume may
    /// extend a tuning.
    fn differences(&self, given: &Self) -> Vec<String> {
        let json = |m: &Self| {
            let mut v = serde_json::to_value(m).unwrap_or(serde_json::Value::Null);
            if let Some(o) = v.as_object_mut() {
                o.remove("spec_file");
                if let Some(spec) = o.get_mut("spec").and_then(|s| s.as_object_mut()) {
                    spec.remove("generations");
                }
            }
            v
        };
        let mut out = Vec::new();
        crate::outdir::json_differences("", &json(self), &json(given), &mut out);
        out
    }
}

/// One row of `evaluations.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// 0 for the base preset, then the search's generations from 1.
    pub generation: usize,
    /// The candidate's index in its generation.
    pub index: usize,
    /// The parameters' values, in the spec's order.
    pub values: Vec<f64>,
    /// `J`, or the penalty.
    pub objective: f64,
    /// What the optimiser was told.
    pub fitness: f64,
    /// Every training flight counted.
    pub feasible: bool,
    /// Why not.
    pub why: String,
    /// Per training flight, the RMS perceived error per channel, when the run got that far.
    pub rms: Vec<Option<[f64; 6]>>,
}

/// `evaluations.csv`'s header.
pub(super) fn header(t: &Tuning) -> String {
    let mut cells: Vec<String> = vec!["generation".into(), "index".into()];
    cells.extend(t.params.iter().map(|p| p.key.clone()));
    cells.extend(["objective", "fitness", "feasible", "why"].map(String::from));
    for f in &t.training {
        cells.extend(CHANNEL_NAMES.iter().map(|c| format!("{}.{c}", f.name)));
    }
    cells.join(",")
}

impl Evaluation {
    /// The row: numbers as Rust prints them, the shortest text that reads back to the same
    /// bits, so that a resume replays exactly what was told.
    pub(super) fn line(&self) -> String {
        let mut cells = vec![self.generation.to_string(), self.index.to_string()];
        cells.extend(self.values.iter().map(f64::to_string));
        cells.extend([
            self.objective.to_string(),
            self.fitness.to_string(),
            self.feasible.to_string(),
            quote(&self.why),
        ]);
        for r in &self.rms {
            match r {
                Some(a) => cells.extend(a.iter().map(f64::to_string)),
                None => cells.extend(std::iter::repeat_n(String::new(), 6)),
            }
        }
        cells.join(",")
    }

    /// A row back, or why not.
    fn parse(line: &str, params: usize, flights: usize) -> Option<Self> {
        let cells = split(line);
        if cells.len() != 2 + params + 4 + 6 * flights {
            return None;
        }
        let num = |s: &String| s.parse::<f64>().ok().filter(|v| v.is_finite());
        let values = cells[2..2 + params]
            .iter()
            .map(num)
            .collect::<Option<Vec<_>>>()?;
        let at = 2 + params;
        let rms = cells[at + 4..]
            .chunks(6)
            .map(|c| {
                if c.iter().all(String::is_empty) {
                    Some(None)
                } else {
                    let v = c.iter().map(num).collect::<Option<Vec<_>>>()?;
                    Some(Some(std::array::from_fn(|i| v[i])))
                }
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            generation: cells[0].parse().ok()?,
            index: cells[1].parse().ok()?,
            values,
            objective: num(&cells[at])?,
            fitness: num(&cells[at + 1])?,
            feasible: cells[at + 2].parse().ok()?,
            why: cells[at + 3].clone(),
            rms,
        })
    }
}

/// The whole generations of `text` (generation 0 alone, then `population` rows each, indices
/// in order) up to the spec's last, and how many rows after them were dropped (an unfinished
/// generation, to run again, or generations past the spec's last).
fn whole_generations(text: &str, t: &Tuning) -> (Vec<Evaluation>, usize) {
    let rows: Vec<&str> = text.lines().skip(1).filter(|l| !l.is_empty()).collect();
    let mut kept = Vec::new();
    let mut at = 0;
    let mut generation = 0;
    while at < rows.len() && generation <= t.spec.generations {
        let size = if generation == 0 {
            1
        } else {
            t.spec.population
        };
        let Some(chunk) = rows.get(at..at + size) else {
            break;
        };
        let parsed: Option<Vec<Evaluation>> = chunk
            .iter()
            .enumerate()
            .map(|(i, l)| {
                Evaluation::parse(l, t.params.len(), t.training.len())
                    .filter(|e| e.generation == generation && e.index == i)
            })
            .collect();
        let Some(parsed) = parsed else {
            break;
        };
        kept.extend(parsed);
        at += size;
        generation += 1;
    }
    (kept, rows.len() - at)
}

/// Writes `evaluations.csv` whole (a generation's rows are added by rewriting it, through a
/// temporary file and a rename, so a reader or a kill never sees half a row).
pub(super) fn write_rows(out: &Path, t: &Tuning, rows: &[Evaluation]) -> Result<(), TuneError> {
    let mut text = header(t);
    text.push('\n');
    for r in rows {
        text.push_str(&r.line());
        text.push('\n');
    }
    write(&out.join("evaluations.csv"), text.as_bytes())
}

/// `bytes` to `path`, atomically.
pub(super) fn write(path: &Path, bytes: &[u8]) -> Result<(), TuneError> {
    crate::atomic::write(path, bytes).map_err(|e| TuneError::Io {
        what: "writing",
        path: path.to_path_buf(),
        source: e.source,
    })
}

/// Makes `out` (locked) ready for `t` in `mode`: `tune.json` written, and the rows of whole
/// generations a resume keeps (with the count of rows dropped).
pub(super) fn prepare(
    t: &Tuning,
    out: &Path,
    mode: OutMode,
) -> Result<(Vec<Evaluation>, usize), TuneError> {
    let names = crate::outdir::entries(out)?;
    let given = Manifest::of(t);
    let mut kept = (Vec::new(), 0);
    match mode {
        OutMode::Fresh if !names.is_empty() => {
            return Err(TuneError::NotEmpty {
                path: out.to_path_buf(),
                entries: names.into_iter().take(5).collect(),
            })
        }
        OutMode::Fresh => {}
        OutMode::Force => crate::outdir::clear(out, &names, |n| OWN_FILES.contains(&n))?,
        OutMode::Resume => {
            let path = out.join("tune.json");
            match crate::input::read_regular_to_string(&path) {
                Ok(text) => {
                    let found: Manifest =
                        serde_json::from_str(&text).map_err(|e| TuneError::Manifest {
                            path: path.clone(),
                            reason: e.to_string(),
                        })?;
                    let differences = found.differences(&given);
                    if !differences.is_empty() {
                        return Err(TuneError::OtherTuning {
                            path: out.to_path_buf(),
                            differences,
                        });
                    }
                    let csv = out.join("evaluations.csv");
                    let text = match crate::input::read_regular_to_string(&csv) {
                        Ok(text) => text,
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
                        Err(source) => {
                            return Err(TuneError::Io {
                                what: "reading",
                                path: csv,
                                source,
                            })
                        }
                    };
                    let head = text.lines().next().unwrap_or_default();
                    if !text.is_empty() && head != header(t) {
                        return Err(TuneError::Header {
                            path: csv,
                            found: head.to_string(),
                            expected: header(t),
                        });
                    }
                    kept = whole_generations(&text, t);
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound && names.is_empty() => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    return Err(TuneError::NotATuning {
                        path: out.to_path_buf(),
                    })
                }
                Err(source) => {
                    return Err(TuneError::Io {
                        what: "reading",
                        path,
                        source,
                    })
                }
            }
        }
    }
    let json = serde_json::to_string_pretty(&given).map_err(|e| TuneError::Manifest {
        path: out.join("tune.json"),
        reason: e.to_string(),
    })?;
    write(&out.join("tune.json"), json.as_bytes())?;
    write_rows(out, t, &kept.0)?;
    Ok(kept)
}
