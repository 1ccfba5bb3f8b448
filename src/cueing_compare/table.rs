//! The rows of a comparison and their CSV files: `comparison.csv`, one row per preset and
//! flight, and `omct.csv`, one per preset, test and frequency. Numbers are written in Rust's
//! shortest round-trip form, so a file read back holds exactly the numbers written; an empty
//! cell is a value the run did not have (a classical run's MPC counts, a tripped run's
//! attitude error).

use std::path::Path;

use super::CompareError;
use crate::cueing::perception::CHANNEL_NAMES;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// It ran the whole flight (or OMCT window).
    Completed,
    /// The safety supervisor stopped it.
    Tripped,
}

impl Outcome {
    fn name(self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Tripped => "tripped",
        }
    }

    fn parse(text: &str) -> Option<Self> {
        match text {
            "completed" => Some(Self::Completed),
            "tripped" => Some(Self::Tripped),
            _ => None,
        }
    }
}

/// What the pilot perceived, per channel (fx fy fz p q r), over the cycles a run ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perceived {
    /// Samples compared.
    pub samples: usize,
    /// RMS of the platform's percept minus the aircraft's.
    pub rms_error: [f64; 6],
    /// Their correlation (`None`: one is constant).
    pub correlation: [Option<f64>; 6],
    /// False cues: samples ...
    pub false_cues: [usize; 6],
    /// ... and their share.
    pub false_cue_share: [f64; 6],
}

/// One preset on one flight.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightRow {
    /// The preset's label.
    pub preset: String,
    /// The flight's file name without `.csv`.
    pub flight: String,
    /// `training`, `held-out` or `other`.
    pub set: String,
    /// The plant (or backend) the run drove.
    pub plant: String,
    /// The controller.
    pub controller: String,
    /// The length of the flight as run (s).
    pub flight_s: f64,
    /// How it ended.
    pub outcome: Outcome,
    /// When it tripped (s; the supervised cycle times the period).
    pub trip_time_s: Option<f64>,
    /// What tripped it (the supervisor's kind) ...
    pub trip_kind: Option<String>,
    /// ... on which axis (1-based).
    pub trip_axis: Option<usize>,
    /// What the pilot perceived (over the cycles run, for a tripped run).
    pub perceived: Option<Perceived>,
    /// The largest share of any slider's stroke swept.
    pub workspace_use: Option<f64>,
    /// The transport delay (s).
    pub transport_delay_s: Option<f64>,
    /// The ECAM's RMS attitude error against its plan: roll, pitch, yaw (rad).
    pub rms_attitude_rad: Option<[f64; 3]>,
    /// The largest setpoint acceleration (m/s^2).
    pub max_setpoint_acceleration_m_s2: Option<f64>,
    /// Cycles whose cue the workspace limiter scaled down.
    pub workspace_limited: Option<u64>,
    /// The MPC's periods solved, fallbacks to the washout, and periods that needed slack.
    pub mpc: Option<[u64; 3]>,
}

impl FlightRow {
    /// Whether the run flew the whole flight.
    pub fn completed(&self) -> bool {
        self.outcome == Outcome::Completed
    }

    /// The root mean square of the three attitude errors (rad).
    pub fn attitude_rms_rad(&self) -> Option<f64> {
        self.rms_attitude_rad
            .map(|a| (a.iter().map(|x| x * x).sum::<f64>() / 3.0).sqrt())
    }
}

/// One preset's OMCT point.
#[derive(Debug, Clone, PartialEq)]
pub struct OmctRow {
    /// The preset's label.
    pub preset: String,
    /// The test's name.
    pub test: String,
    /// The frequency (rad/s).
    pub omega_rad_s: f64,
    /// How the run ended.
    pub outcome: Outcome,
    /// Gain, phase (deg) and fit residual, for a completed run.
    pub fit: Option<[f64; 3]>,
}

fn header() -> String {
    let mut cols: Vec<String> = [
        "preset",
        "flight",
        "set",
        "plant",
        "controller",
        "flight_s",
        "outcome",
        "trip_time_s",
        "trip_kind",
        "trip_axis",
        "perceived_samples",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for prefix in [
        "perceived_rms_",
        "perceived_correlation_",
        "false_cues_",
        "false_cue_share_",
    ] {
        cols.extend(CHANNEL_NAMES.iter().map(|c| format!("{prefix}{c}")));
    }
    cols.extend(
        [
            "workspace_use",
            "transport_delay_s",
            "rms_roll_rad",
            "rms_pitch_rad",
            "rms_yaw_rad",
            "max_setpoint_acceleration_m_s2",
            "workspace_limited_cycles",
            "mpc_solves",
            "mpc_fallbacks",
            "mpc_slack_used",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    cols.join(",")
}

const OMCT_HEADER: &str = "preset,test,omega_rad_s,outcome,gain,phase_deg,residual";

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map_or_else(String::new, |x| x.to_string())
}

fn cells(r: &FlightRow) -> Vec<String> {
    let mut c = vec![
        r.preset.clone(),
        r.flight.clone(),
        r.set.clone(),
        r.plant.clone(),
        r.controller.clone(),
        r.flight_s.to_string(),
        r.outcome.name().into(),
        opt(r.trip_time_s),
        opt(r.trip_kind.clone()),
        opt(r.trip_axis),
        opt(r.perceived.map(|p| p.samples)),
    ];
    let per = |f: &dyn Fn(&Perceived, usize) -> String| -> Vec<String> {
        (0..6)
            .map(|i| r.perceived.as_ref().map_or_else(String::new, |p| f(p, i)))
            .collect()
    };
    c.extend(per(&|p, i| p.rms_error[i].to_string()));
    c.extend(per(&|p, i| opt(p.correlation[i])));
    c.extend(per(&|p, i| p.false_cues[i].to_string()));
    c.extend(per(&|p, i| p.false_cue_share[i].to_string()));
    c.push(opt(r.workspace_use));
    c.push(opt(r.transport_delay_s));
    for i in 0..3 {
        c.push(opt(r.rms_attitude_rad.map(|a| a[i])));
    }
    c.push(opt(r.max_setpoint_acceleration_m_s2));
    c.push(opt(r.workspace_limited));
    for i in 0..3 {
        c.push(opt(r.mpc.map(|m| m[i])));
    }
    c
}

/// `comparison.csv`'s text.
pub(super) fn flights_csv(rows: &[FlightRow]) -> String {
    let mut s = header();
    s.push('\n');
    for r in rows {
        s.push_str(&cells(r).join(","));
        s.push('\n');
    }
    s
}

/// `omct.csv`'s text.
pub(super) fn omct_csv(rows: &[OmctRow]) -> String {
    let mut s = format!("{OMCT_HEADER}\n");
    for r in rows {
        let fit = |i: usize| opt(r.fit.map(|f| f[i]));
        s.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            r.preset,
            r.test,
            r.omega_rad_s,
            r.outcome.name(),
            fit(0),
            fit(1),
            fit(2)
        ));
    }
    s
}

/// The cells of one line, read by position with errors that name the line and column.
struct Line<'a> {
    path: &'a Path,
    line: usize,
    cells: Vec<&'a str>,
    next: usize,
    names: Vec<&'a str>,
}

impl<'a> Line<'a> {
    fn err(&self, message: String) -> CompareError {
        CompareError::Csv {
            path: self.path.to_path_buf(),
            line: self.line,
            message,
        }
    }

    fn text(&mut self) -> Result<&'a str, CompareError> {
        let i = self.next;
        self.next += 1;
        self.cells
            .get(i)
            .copied()
            .ok_or_else(|| self.err(format!("no cell for `{}`", self.names[i])))
    }

    fn opt<T: std::str::FromStr>(&mut self) -> Result<Option<T>, CompareError> {
        let i = self.next;
        let t = self.text()?;
        if t.is_empty() {
            return Ok(None);
        }
        t.parse()
            .map(Some)
            .map_err(|_| self.err(format!("`{}` = `{t}` is not a number", self.names[i])))
    }

    fn req<T: std::str::FromStr>(&mut self) -> Result<T, CompareError> {
        let i = self.next;
        self.opt()?
            .ok_or_else(|| self.err(format!("`{}` is empty", self.names[i])))
    }

    fn outcome(&mut self) -> Result<Outcome, CompareError> {
        let t = self.text()?;
        Outcome::parse(t).ok_or_else(|| self.err(format!("outcome `{t}` is not one")))
    }
}

/// The data lines of `text` after checking its header is `expected`.
fn lines<'a>(
    text: &'a str,
    path: &'a Path,
    expected: &'a str,
) -> Result<Vec<Line<'a>>, CompareError> {
    let mut it = text.lines();
    let head = it.next().unwrap_or("");
    if head != expected {
        return Err(CompareError::Csv {
            path: path.to_path_buf(),
            line: 1,
            message: "not the header this command writes (rerun it, or regenerate)".into(),
        });
    }
    let names: Vec<&str> = expected.split(',').collect();
    let mut out = Vec::new();
    for (i, l) in it.enumerate() {
        let cells: Vec<&str> = l.split(',').collect();
        let line = Line {
            path,
            line: i + 2,
            next: 0,
            names: names.clone(),
            cells,
        };
        if line.cells.len() != names.len() {
            return Err(line.err(format!(
                "{} cells, the header has {}",
                line.cells.len(),
                names.len()
            )));
        }
        out.push(line);
    }
    Ok(out)
}

fn six<T>(
    l: &mut Line<'_>,
    f: impl Fn(&mut Line<'_>) -> Result<T, CompareError>,
) -> Result<[T; 6], CompareError>
where
    T: Copy + Default,
{
    let mut v = [T::default(); 6];
    for x in &mut v {
        *x = f(l)?;
    }
    Ok(v)
}

fn flight_row(l: &mut Line<'_>) -> Result<FlightRow, CompareError> {
    let (preset, flight, set, plant, controller) = (
        l.text()?.to_string(),
        l.text()?.to_string(),
        l.text()?.to_string(),
        l.text()?.to_string(),
        l.text()?.to_string(),
    );
    let flight_s = l.req()?;
    let outcome = l.outcome()?;
    let (trip_time_s, trip_kind, trip_axis) = (l.opt()?, l.opt()?, l.opt()?);
    let samples: Option<usize> = l.opt()?;
    let rms = six(l, |l| l.opt::<f64>())?;
    let correlation = six(l, |l| l.opt::<f64>())?;
    let false_cues = six(l, |l| l.opt::<usize>())?;
    let share = six(l, |l| l.opt::<f64>())?;
    let perceived = match samples {
        None => None,
        Some(samples) => {
            let all = |v: [Option<f64>; 6]| {
                v.iter()
                    .all(Option::is_some)
                    .then(|| v.map(|x| x.unwrap_or(0.0)))
            };
            match (all(rms), false_cues.iter().all(Option::is_some), all(share)) {
                (Some(rms_error), true, Some(false_cue_share)) => Some(Perceived {
                    samples,
                    rms_error,
                    correlation,
                    false_cues: false_cues.map(|x| x.unwrap_or(0)),
                    false_cue_share,
                }),
                _ => {
                    return Err(l.err("a perceived metric is empty where samples are given".into()))
                }
            }
        }
    };
    let (workspace_use, transport_delay_s) = (l.opt()?, l.opt()?);
    let att: [Option<f64>; 3] = [l.opt()?, l.opt()?, l.opt()?];
    let rms_attitude_rad = att
        .iter()
        .all(Option::is_some)
        .then(|| att.map(|x| x.unwrap_or(0.0)));
    let (max_setpoint_acceleration_m_s2, workspace_limited) = (l.opt()?, l.opt()?);
    let mpc: [Option<u64>; 3] = [l.opt()?, l.opt()?, l.opt()?];
    let mpc = mpc
        .iter()
        .all(Option::is_some)
        .then(|| mpc.map(|x| x.unwrap_or(0)));
    Ok(FlightRow {
        preset,
        flight,
        set,
        plant,
        controller,
        flight_s,
        outcome,
        trip_time_s,
        trip_kind,
        trip_axis,
        perceived,
        workspace_use,
        transport_delay_s,
        rms_attitude_rad,
        max_setpoint_acceleration_m_s2,
        workspace_limited,
        mpc,
    })
}

/// Reads `comparison.csv`'s text; `path` names it in errors.
pub(super) fn parse_flights(text: &str, path: &Path) -> Result<Vec<FlightRow>, CompareError> {
    let head = header();
    lines(text, path, &head)?
        .iter_mut()
        .map(flight_row)
        .collect()
}

/// Reads `omct.csv`'s text; `path` names it in errors.
pub(super) fn parse_omct(text: &str, path: &Path) -> Result<Vec<OmctRow>, CompareError> {
    lines(text, path, OMCT_HEADER)?
        .iter_mut()
        .map(|l| {
            let (preset, test) = (l.text()?.to_string(), l.text()?.to_string());
            let omega_rad_s = l.req()?;
            let outcome = l.outcome()?;
            let fit: [Option<f64>; 3] = [l.opt()?, l.opt()?, l.opt()?];
            let fit = fit
                .iter()
                .all(Option::is_some)
                .then(|| fit.map(|x| x.unwrap_or(0.0)));
            if (outcome == Outcome::Completed) != fit.is_some() {
                return Err(l.err("a completed point needs its gain, phase and residual".into()));
            }
            Ok(OmctRow {
                preset,
                test,
                omega_rad_s,
                outcome,
                fit,
            })
        })
        .collect()
}
