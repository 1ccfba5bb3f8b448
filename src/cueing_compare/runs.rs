//! The runs of a comparison: every preset on every flight, live on the backend as fast as
//! the machine goes, and every preset's OMCT point by point, all as one list of jobs on
//! [`crate::par::map_ordered`]; the longest start first, and each result goes back to its
//! place, so the rows come out in preset-major order whatever the threads did.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use super::presets::{self, Preset};
use super::table::{FlightRow, OmctRow, Outcome, Perceived};
use super::{CompareError, CompareRequest, Progress};
use crate::cueing::CueingKind;
use crate::live::SourceSpec;
use crate::motion::FlightLog;
use crate::omct::{self, OmctError, OmctOptions, OmctTest};
use crate::scenario::BackendChoice;
use crate::session::{self, LiveFacts, LiveOptions, SessionError};
use crate::settings::{check_frequency, FrequencyUnit};

/// A flight of the comparison.
struct Flight {
    /// As given (`builtin:...` or a path).
    spec: String,
    /// Its file name without `.csv`.
    label: String,
    /// Its set.
    set: &'static str,
    /// Its length as run (s).
    length_s: f64,
}

/// One job.
#[derive(Debug, Clone, Copy)]
enum Job {
    Flight {
        preset: usize,
        flight: usize,
    },
    Omct {
        preset: usize,
        test: OmctTest,
        w: f64,
    },
}

enum Done {
    Flight(Box<FlightRow>),
    Omct(OmctRow),
}

/// Everything a comparison runs, checked.
pub(super) struct Plan {
    presets: Vec<Preset>,
    flights: Vec<Flight>,
    tests: Vec<OmctTest>,
    frequencies: Vec<f64>,
    backend: BackendChoice,
    backend_label: String,
}

fn backend(name: &str) -> Result<BackendChoice, CompareError> {
    use crate::backend::BackendKind;
    let refused = || CompareError::Backend {
        name: crate::input::escape_controls(name),
    };
    Ok(match BackendKind::parse(name).ok_or_else(refused)? {
        BackendKind::Plant => BackendChoice::Plant,
        BackendKind::Ideal => BackendChoice::Ideal,
        BackendKind::Emulated => BackendChoice::Emulated(
            crate::backend::drives::DriveDescription::shipped().map_err(CompareError::Drives)?,
        ),
        BackendKind::Ethercat => return Err(refused()),
    })
}

fn flights(request: &CompareRequest) -> Result<Vec<Flight>, CompareError> {
    if request.flights.is_empty() {
        return Err(CompareError::Empty("no flights to run"));
    }
    let mut out: Vec<Flight> = Vec::new();
    for spec in &request.flights {
        let spec = spec.trim().to_string();
        let log = FlightLog::from_file(&spec).map_err(|source| CompareError::Flight {
            flight: crate::input::escape_controls(&spec),
            source,
        })?;
        let file = spec.rsplit('/').next().unwrap_or(&spec).to_string();
        let label = file.strip_suffix(".csv").unwrap_or(&file).to_string();
        super::presets::check_label("flight", &label)?;
        if out.iter().any(|f| f.label == label) {
            return Err(CompareError::Label {
                what: "flight",
                label,
                reason: "named twice (a flight's label is its file name)".into(),
            });
        }
        let whole = log.samples.last().map_or(0.0, |s| s.t_s);
        out.push(Flight {
            spec,
            label,
            set: super::flight_set(&file),
            length_s: request.duration_s.map_or(whole, |d| d.min(whole)),
        });
    }
    Ok(out)
}

impl Plan {
    /// Checks `request` and resolves its presets and flights; runs nothing.
    pub fn new(request: &CompareRequest) -> Result<Self, CompareError> {
        let presets = presets::resolve(request)?;
        let flights = flights(request)?;
        let backend = backend(&request.backend)?;
        if request.omct_tests.is_empty() || request.omct_frequencies_rad_s.is_empty() {
            return Err(CompareError::Empty(
                "no OMCT tests or no OMCT frequencies to run",
            ));
        }
        for p in &presets {
            for &w in &request.omct_frequencies_rad_s {
                let period = p.config.run.control_period_s;
                check_frequency("OMCT frequency", w, FrequencyUnit::RadPerS, period)?;
                let length = omct::run::settle_s(&p.config) + omct::run::measure_s(w);
                p.config
                    .run
                    .check_cycles(length, "the settling and measuring")
                    .map_err(|source| CompareError::Cycles {
                        preset: p.label.clone(),
                        omega_rad_s: w,
                        source,
                    })?;
            }
        }
        let backend_label = match &backend {
            BackendChoice::Plant => match presets[0].config.plant.kind {
                crate::plant::PlantKind::Model => "model".into(),
                crate::plant::PlantKind::Rapier => "rapier".into(),
            },
            BackendChoice::Ideal => "ideal".into(),
            _ => "emulated".into(),
        };
        Ok(Self {
            presets,
            flights,
            tests: request.omct_tests.clone(),
            frequencies: request.omct_frequencies_rad_s.clone(),
            backend,
            backend_label,
        })
    }

    /// The presets' labels and sources.
    pub fn labels(&self) -> Vec<(String, String)> {
        self.presets
            .iter()
            .map(|p| (p.label.clone(), p.source.clone()))
            .collect()
    }

    /// `presets.toml`.
    pub fn presets_toml(&self) -> String {
        presets::presets_toml(&self.presets)
    }

    /// The jobs in report order.
    fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for preset in 0..self.presets.len() {
            jobs.extend((0..self.flights.len()).map(|flight| Job::Flight { preset, flight }));
        }
        for preset in 0..self.presets.len() {
            for &test in &self.tests {
                jobs.extend(
                    self.frequencies
                        .iter()
                        .map(|&w| Job::Omct { preset, test, w }),
                );
            }
        }
        jobs
    }

    /// A job's rough cost: simulated seconds, four times for the MPC.
    fn cost(&self, job: &Job) -> f64 {
        let (preset, seconds) = match *job {
            Job::Flight { preset, flight } => (preset, self.flights[flight].length_s),
            Job::Omct { preset, w, .. } => {
                let c = &self.presets[preset].config;
                (preset, omct::run::settle_s(c) + omct::run::measure_s(w))
            }
        };
        let mpc = self.presets[preset].config.cueing.kind == CueingKind::Mpc;
        seconds * if mpc { 4.0 } else { 1.0 }
    }

    /// Runs every job on `jobs` threads: the rows of the flights and of the OMCT, in report
    /// order.
    pub fn run(
        &self,
        jobs: usize,
        progress: &(dyn Fn(Progress<'_>) + Sync),
        stop: &AtomicBool,
    ) -> Result<(Vec<FlightRow>, Vec<OmctRow>), CompareError> {
        let all = self.jobs();
        let mut order: Vec<usize> = (0..all.len()).collect();
        order.sort_by(|a, b| self.cost(&all[*b]).total_cmp(&self.cost(&all[*a])));
        let total = all.len();
        let done = AtomicUsize::new(0);
        progress(Progress {
            done: 0,
            total,
            what: "",
        });
        let results = crate::par::map_ordered(&order, jobs.max(1), |&i| {
            if stop.load(Ordering::Relaxed) {
                return Err(CompareError::Stopped);
            }
            let (out, what) = self.one(all[i], stop)?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(Progress {
                done: n,
                total,
                what: &what,
            });
            Ok((i, out))
        });
        let mut placed: Vec<Option<Done>> = (0..total).map(|_| None).collect();
        for r in results {
            let (i, out) = r?;
            placed[i] = Some(out);
        }
        if stop.load(Ordering::Relaxed) {
            return Err(CompareError::Stopped);
        }
        let (mut rows, mut omct) = (Vec::new(), Vec::new());
        for d in placed.into_iter().flatten() {
            match d {
                Done::Flight(r) => rows.push(*r),
                Done::Omct(r) => omct.push(r),
            }
        }
        Ok((rows, omct))
    }

    fn one(&self, job: Job, stop: &AtomicBool) -> Result<(Done, String), CompareError> {
        match job {
            Job::Flight { preset, flight } => {
                let (p, f) = (&self.presets[preset], &self.flights[flight]);
                let row = self.flight(p, f, stop)?;
                Ok((
                    Done::Flight(Box::new(row)),
                    format!("{} {}", p.label, f.label),
                ))
            }
            Job::Omct { preset, test, w } => {
                let p = &self.presets[preset];
                let row = self.omct(p, test, w, stop)?;
                Ok((
                    Done::Omct(row),
                    format!("{} omct {} {w}", p.label, test.name()),
                ))
            }
        }
    }

    fn flight(&self, p: &Preset, f: &Flight, stop: &AtomicBool) -> Result<FlightRow, CompareError> {
        let options = LiveOptions {
            controller: None,
            backend: self.backend.clone(),
            realtime: false,
        };
        let out = session::live(
            p.config.clone(),
            p.platform.clone(),
            &SourceSpec::Csv(f.spec.clone()),
            &options,
            None,
            &mut crate::run::NoObserver,
            &mut |_| {},
            stop,
        );
        let failed = |e: SessionError| CompareError::Run {
            preset: p.label.clone(),
            flight: f.label.clone(),
            source: Box::new(e),
        };
        let out = out.map_err(failed)?;
        let mut row = FlightRow {
            preset: p.label.clone(),
            flight: f.label.clone(),
            set: f.set.to_string(),
            plant: self.backend_label.clone(),
            controller: p.config.controller.kind.clone(),
            flight_s: f.length_s,
            outcome: Outcome::Completed,
            trip_time_s: None,
            trip_kind: None,
            trip_axis: None,
            perceived: None,
            workspace_use: None,
            transport_delay_s: None,
            rms_attitude_rad: None,
            max_setpoint_acceleration_m_s2: None,
            workspace_limited: None,
            mpc: None,
        };
        let facts = match out.report {
            Ok(r) => {
                let s = &r.run.summary;
                let a = &s.rms_attitude_error_rad;
                row.rms_attitude_rad = Some([a.roll, a.pitch, a.yaw]);
                row.max_setpoint_acceleration_m_s2 = Some(s.max_setpoint_acceleration_m_s2);
                r.live
            }
            Err(SessionError::Tripped { trip, .. }) => {
                row.outcome = Outcome::Tripped;
                row.trip_time_s = Some(trip.cycle as f64 * p.config.run.control_period_s);
                row.trip_kind = Some(format!("{:?}", trip.kind));
                row.trip_axis = trip.axis;
                match out.facts_until_trip {
                    Some(facts) => facts,
                    None => return Ok(row),
                }
            }
            Err(e) => return Err(failed(e)),
        };
        fill(&mut row, &facts);
        Ok(row)
    }

    fn omct(
        &self,
        p: &Preset,
        test: OmctTest,
        w: f64,
        stop: &AtomicBool,
    ) -> Result<OmctRow, CompareError> {
        let options = OmctOptions {
            tests: vec![test],
            frequencies_rad_s: vec![w],
            controller: None,
            backend: self.backend.clone(),
            jobs: 1,
        };
        let mut row = OmctRow {
            preset: p.label.clone(),
            test: test.name().into(),
            omega_rad_s: w,
            outcome: Outcome::Completed,
            fit: None,
        };
        match omct::run_omct(&p.config, &p.platform, &options, &|_| {}, stop) {
            Ok(points) => {
                row.fit = points.first().map(|q| [q.gain, q.phase_deg, q.residual]);
                Ok(row)
            }
            Err(OmctError::Run { source, .. })
                if matches!(*source, SessionError::Tripped { .. }) =>
            {
                row.outcome = Outcome::Tripped;
                Ok(row)
            }
            Err(e) => Err(CompareError::Omct {
                preset: p.label.clone(),
                source: Box::new(e),
            }),
        }
    }
}

/// The live facts of a run in its row.
fn fill(row: &mut FlightRow, facts: &LiveFacts) {
    row.perceived = facts.perceived.as_ref().map(|m| Perceived {
        samples: m.samples,
        rms_error: m.rms_error,
        correlation: m.correlation,
        false_cues: m.false_cue_count,
        false_cue_share: m.false_cue_share,
    });
    row.workspace_use = Some(facts.workspace_use);
    row.transport_delay_s = Some(facts.demanded_vs_delivered.transport_delay_s);
    row.workspace_limited = Some(facts.feed.workspace_limited);
    row.mpc = facts
        .mpc
        .as_ref()
        .map(|m| [m.solves, m.fallbacks, m.slack_used]);
}
