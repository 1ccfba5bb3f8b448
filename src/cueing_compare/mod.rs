//! Cueing algorithms compared side by side (`sp120 cueing-compare`): every preset on every
//! flight, live on the simulated plant through the controller, and the OMCT of every preset,
//! with what a pilot would judge them by, paired per flight against the first preset.
//!
//! Per preset and flight (`comparison.csv`, one row each): the perceived error per channel
//! (the aircraft's and the platform's motion through the vestibular model of `[perception]`:
//! RMS error, correlation, false cues), the workspace use, the transport delay, whether and
//! when the supervisor tripped, the attitude error of the ECAM against its plan, the MPC's
//! fallbacks. Per preset, test and frequency (`omct.csv`): the OMCT's gain and phase.
//! `comparison.md` is computed from those two files alone ([`report_markdown`]), so it can be
//! regenerated and checked without running anything again:
//!
//! 1. per preset, the median over the flights of each set (training, held out) of the
//!    perceived RMS error and false-cue share per channel, the workspace use and the
//!    transport delay, and the trips;
//! 2. each preset against the first, paired per flight: the wins, losses and ties of the
//!    perceived RMS error per channel (and of the attitude error), with the exact two-sided
//!    sign test; the trips as a paired table with McNemar's exact test. A run that tripped
//!    loses to one that did not, on every channel, and is never a tie; two that both
//!    tripped are a tie (neither flew the flight);
//! 3. the OMCT gain and phase per test and frequency, the presets side by side.
//!
//! Every run is deterministic (a flight log runs as fast as the machine goes, the MPC's time
//! budget is then counted, not enforced) and the jobs go through [`crate::par::map_ordered`],
//! so the same inputs give the same files whatever the number of threads.

mod figures;
mod markdown;
mod presets;
mod runs;
mod table;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

pub use markdown::markdown;
pub use table::{FlightRow, OmctRow, Outcome};

use crate::config::ConfigSources;
use crate::omct::OmctTest;

/// The presets compared when none are named: those of this list the build has (see
/// [`default_presets`]).
pub const WANTED_PRESETS: [&str; 4] = ["classical", "classical-tuned", "mpc", "mpc-tuned"];

/// The flights tuned on (`assets/flights/README.md`, "Training and held-out flights").
pub const TRAINING: [&str; 3] = [
    "c172_takeoff_climb.csv",
    "c172_elevator_aileron_doublets.csv",
    "f16_takeoff_to_inverted.csv",
];

/// The flights held out of the tuning.
pub const HELD_OUT: [&str; 3] = [
    "c172_climbing_turn.csv",
    "c172_crosswind_at_rest.csv",
    "b747_takeoff_run.csv",
];

/// The OMCT frequencies run when none are named (rad/s): every other one of the standard's
/// twelve, from 0.158 to 15.85, which halves the OMCT's cost and keeps both ends.
pub const DEFAULT_OMCT_FREQUENCIES_RAD_S: [f64; 6] = [0.158, 0.398, 1.0, 2.512, 6.31, 15.85];

/// The file names the command writes into its directory (and, with `--force`, replaces):
/// these and the `.png` figures.
pub const OUTPUTS: [&str; 4] = [
    "comparison.csv",
    "omct.csv",
    "comparison.md",
    "presets.toml",
];

/// The presets of [`WANTED_PRESETS`] there are: those [`crate::cueing::CueingSettings::preset`]
/// knows by name, and the others as `assets/cueing/NAME.toml` where that file exists (from the
/// working directory, as a path on the command line is).
pub fn default_presets() -> Vec<String> {
    WANTED_PRESETS
        .iter()
        .filter_map(|p| {
            if crate::cueing::CueingSettings::preset(p).is_some() {
                return Some(p.to_string());
            }
            let file = format!("assets/cueing/{p}.toml");
            Path::new(&file).is_file().then_some(file)
        })
        .collect()
}

/// The shipped flights, the training ones first, as `builtin:` names.
pub fn default_flights() -> Vec<String> {
    TRAINING
        .iter()
        .chain(&HELD_OUT)
        .map(|f| format!("builtin:assets/flights/{f}"))
        .collect()
}

/// Which set a flight (its file name) belongs to.
pub fn flight_set(file_name: &str) -> &'static str {
    if TRAINING.contains(&file_name) {
        "training"
    } else if HELD_OUT.contains(&file_name) {
        "held-out"
    } else {
        "other"
    }
}

/// What to compare.
#[derive(Debug, Clone)]
pub struct CompareRequest {
    /// The configuration every preset starts from: the shipped defaults, `--config`, `--set`.
    pub base: ConfigSources,
    /// Preset names or `.toml` files holding only a `[cueing]` table; the first is the one
    /// the others are paired against.
    pub presets: Vec<String>,
    /// Flight logs (`builtin:assets/flights/NAME.csv` or a path).
    pub flights: Vec<String>,
    /// Cut every flight to this many seconds.
    pub duration_s: Option<f64>,
    /// The OMCT tests.
    pub omct_tests: Vec<OmctTest>,
    /// The OMCT frequencies (rad/s).
    pub omct_frequencies_rad_s: Vec<f64>,
    /// The controller (default: the configuration's).
    pub controller: Option<String>,
    /// `plant` (the configuration's `[plant]`), `emulated` or `ideal`.
    pub backend: String,
    /// Threads.
    pub jobs: usize,
    /// The output directory: refused when it holds anything, unless `force`.
    pub out: PathBuf,
    /// Replace what an earlier comparison wrote into `out`.
    pub force: bool,
}

/// One finished run, for a progress bar.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Runs finished ...
    pub done: usize,
    /// ... of this many.
    pub total: usize,
    /// The run that finished (empty for the first call, before any run).
    pub what: &'a str,
}

/// What a comparison wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The files, in the order written.
    pub files: Vec<PathBuf>,
    /// `comparison.md`'s text.
    pub markdown: String,
    /// The presets run, by label, with where each came from.
    pub presets: Vec<(String, String)>,
}

/// Errors of a comparison.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A preset that is neither a known name nor a `.toml` file.
    #[error("preset `{name}` is not one of {known} nor a .toml file holding a [cueing] table")]
    UnknownPreset {
        /// As given.
        name: String,
        /// The names known.
        known: String,
    },
    /// A preset file that could not be read.
    #[error("preset file {path}")]
    PresetRead {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A preset file that holds more than a `[cueing]` table.
    #[error("preset file {path}: {message}")]
    PresetContent {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A preset whose configuration does not resolve.
    #[error("preset `{preset}`")]
    Config {
        /// The preset.
        preset: String,
        /// Why.
        #[source]
        source: crate::config::ConfigError,
    },
    /// The controller named is not one.
    #[error("preset `{preset}`: the controller")]
    Controller {
        /// The preset.
        preset: String,
        /// Why.
        #[source]
        source: crate::settings::InvalidSetting,
    },
    /// Two presets or two flights with the same label, or a label that cannot go in a CSV
    /// cell or a Markdown table.
    #[error("{what} `{label}`: {reason}")]
    Label {
        /// `preset` or `flight`.
        what: &'static str,
        /// The label.
        label: String,
        /// Why it is refused.
        reason: String,
    },
    /// A flight log that could not be read.
    #[error("flight {flight}")]
    Flight {
        /// As given.
        flight: String,
        /// Why.
        #[source]
        source: crate::motion::MotionError,
    },
    /// Nothing to compare.
    #[error("{0}")]
    Empty(&'static str),
    /// A duration that is not a positive number of seconds.
    #[error("--duration {value}: must be a positive number of seconds")]
    Duration {
        /// As given.
        value: f64,
    },
    /// An OMCT frequency the loop cannot carry.
    #[error(transparent)]
    Frequency(#[from] crate::settings::FrequencyError),
    /// An OMCT frequency whose run is longer than `run.max_cycles`.
    #[error("OMCT at {omega_rad_s} rad/s (preset `{preset}`)")]
    Cycles {
        /// The preset.
        preset: String,
        /// The frequency.
        omega_rad_s: f64,
        /// The bound.
        #[source]
        source: crate::settings::InvalidSetting,
    },
    /// A backend that is not a rerunnable one ([`crate::backend::BackendKind::rerunnable`]).
    #[error("backend `{name}` is not one of {}", crate::backend::BackendKind::rerunnable_names().join(", "))]
    Backend {
        /// As given.
        name: String,
    },
    /// The shipped drive description (for the emulated backend).
    #[error("the emulated drives")]
    Drives(#[source] crate::backend::drives::DriveFileError),
    /// The platform model.
    #[error("the platform model")]
    Platform(#[source] crate::platform::UrdfError),
    /// The output directory holds something and `force` was not given.
    #[error("{} is not empty (--force replaces what a comparison wrote there)", dir.display())]
    NotEmpty {
        /// The directory.
        dir: PathBuf,
    },
    /// The output directory could not be locked, listed or cleared.
    #[error(transparent)]
    OutDir(#[from] crate::outdir::OutDirError),
    /// The output directory could not be created, or a file of it read.
    #[error("{what} {}", path.display())]
    Io {
        /// What was being done.
        what: &'static str,
        /// Where.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A run failed other than by a trip.
    #[error("preset `{preset}` on {flight}")]
    Run {
        /// The preset.
        preset: String,
        /// The flight.
        flight: String,
        /// Why.
        #[source]
        source: Box<crate::session::SessionError>,
    },
    /// An OMCT run failed other than by a trip.
    #[error("preset `{preset}`")]
    Omct {
        /// The preset.
        preset: String,
        /// Why.
        #[source]
        source: Box<crate::omct::OmctError>,
    },
    /// A signal stopped the runs; nothing was written.
    #[error("stopped before the runs finished; nothing written")]
    Stopped,
    /// A CSV line that is not what this command writes.
    #[error("{}, line {line}: {message}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] crate::atomic::AtomicWriteError),
    /// A figure could not be drawn.
    #[error("figure {file}")]
    Plot {
        /// Its file name.
        file: String,
        /// Why.
        #[source]
        source: crate::report::plot::PlotError,
    },
}

/// Runs the comparison `request` asks for and writes its files; `progress` is called once
/// before the runs and after each, from the thread that ran it. Everything the request names
/// is checked before anything runs, and nothing but the directory and its lock
/// ([`crate::outdir::DirLock`]) is written unless every run finished.
pub fn compare(
    request: &CompareRequest,
    progress: &(dyn Fn(Progress<'_>) + Sync),
    stop: &AtomicBool,
) -> Result<Written, CompareError> {
    let plan = runs::Plan::new(request)?;
    check_out(&request.out, request.force)?;
    std::fs::create_dir_all(&request.out).map_err(|source| CompareError::Io {
        what: "creating",
        path: request.out.clone(),
        source,
    })?;
    // One writer at a time; checked again under the lock.
    let _lock = crate::outdir::DirLock::exclusive(&request.out)?;
    check_out(&request.out, request.force)?;
    let (rows, omct) = plan.run(request.jobs, progress, stop)?;
    let csv = table::flights_csv(&rows);
    let omct_csv = table::omct_csv(&omct);
    // What is reported is what the files say: the report is computed from them, as a
    // regeneration computes it.
    let rows = table::parse_flights(&csv, Path::new("comparison.csv"))?;
    let omct = table::parse_omct(&omct_csv, Path::new("omct.csv"))?;
    if request.force {
        let names = crate::outdir::entries(&request.out)?;
        crate::outdir::clear(&request.out, &names, is_output)?;
    }
    let out = &request.out;
    let mut files = Vec::new();
    let mut write = |name: &str, bytes: &[u8]| -> Result<(), CompareError> {
        let path = out.join(name);
        crate::atomic::write(&path, bytes)?;
        files.push(path);
        Ok(())
    };
    write("comparison.csv", csv.as_bytes())?;
    write("omct.csv", omct_csv.as_bytes())?;
    write("presets.toml", plan.presets_toml().as_bytes())?;
    let markdown = markdown(&rows, &omct);
    write("comparison.md", markdown.as_bytes())?;
    files.extend(figures::write(&rows, &omct, out)?);
    Ok(Written {
        files,
        markdown,
        presets: plan.labels(),
    })
}

/// `comparison.md` of the comparison in `dir`, from its `comparison.csv` and `omct.csv`
/// alone.
pub fn report_markdown(dir: &Path) -> Result<String, CompareError> {
    let _lock = crate::outdir::DirLock::shared(dir)?;
    let (rows, omct) = read_dir(dir)?;
    Ok(markdown(&rows, &omct))
}

/// Writes `comparison.md` and the figures of the comparison in `dir` again from its
/// `comparison.csv` and `omct.csv`, without running anything.
pub fn regenerate(dir: &Path) -> Result<Written, CompareError> {
    let (rows, omct) = read_dir(dir)?;
    let _lock = crate::outdir::DirLock::exclusive(dir)?;
    let markdown = markdown(&rows, &omct);
    let path = dir.join("comparison.md");
    crate::atomic::write(&path, markdown.as_bytes())?;
    let mut files = vec![path];
    files.extend(figures::write(&rows, &omct, dir)?);
    let mut presets: Vec<(String, String)> = Vec::new();
    for r in &rows {
        if !presets.iter().any(|(p, _)| *p == r.preset) {
            presets.push((r.preset.clone(), "comparison.csv".into()));
        }
    }
    Ok(Written {
        files,
        markdown,
        presets,
    })
}

fn read_dir(dir: &Path) -> Result<(Vec<FlightRow>, Vec<OmctRow>), CompareError> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path)
            .map(|t| (t, path.clone()))
            .map_err(|source| CompareError::Io {
                what: "reading",
                path,
                source,
            })
    };
    let (csv, csv_path) = read("comparison.csv")?;
    let (omct, omct_path) = read("omct.csv")?;
    Ok((
        table::parse_flights(&csv, &csv_path)?,
        table::parse_omct(&omct, &omct_path)?,
    ))
}

fn is_output(name: &str) -> bool {
    OUTPUTS.contains(&name) || name.ends_with(".png")
}

/// Refuses an output directory that holds anything, unless `force`; nothing is created.
fn check_out(dir: &Path, force: bool) -> Result<(), CompareError> {
    if !dir.exists() {
        return Ok(());
    }
    if !crate::outdir::entries(dir)?.is_empty() && !force {
        return Err(CompareError::NotEmpty {
            dir: dir.to_path_buf(),
        });
    }
    Ok(())
}
