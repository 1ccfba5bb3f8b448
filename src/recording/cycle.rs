//! The per-cycle recorder: a [`RunObserver`] that logs every control cycle on the `sim_time`
//! and `cycle` timelines, and the events (master switches, fallbacks, faults) as text logs.
//!
//! Cycles are buffered in columns and sent with `send_columns` every
//! [`RecorderOptions::batch_cycles`] cycles: one chunk per entity and batch instead of one
//! `log` call per entity and cycle, which is what keeps the recording's cost a small part of a
//! run. Events are rare and logged as they happen.

use nalgebra::{UnitQuaternion, Vector3};
use rerun::{RecordingStream, TimeColumn};

use super::scene::{f32x3, quat, rgba, Scene, MASTER_COLOR};
use super::schema as path;
use super::RecordingError;
use crate::axis::AxisFlags;
use crate::cam::SolveOutcome;
use crate::kinematics::Pose;
use crate::platform::{Platform, AXES};
use crate::run::{CycleFrame, RunObserver};

/// Recorder settings.
///
/// Cycles are sent in batches: when `batch_cycles` are buffered or `max_latency_s` of wall
/// time has passed since the last batch, whichever comes first. A run faster than real time
/// (a simulation) then sends large batches, which keeps the file small and the recording cheap
/// (every batch costs a chunk header per entity: 50 cycles per batch give about 10 MB per
/// simulated minute at 100 Hz, 1000 about 5 MB), while a real-time run reaches a live viewer
/// within `max_latency_s`. Chunk boundaries depend on wall time; the data never does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecorderOptions {
    /// Largest number of cycles per batch (default 1000).
    pub batch_cycles: usize,
    /// Longest wall time a cycle waits before it is sent (default 1 s).
    pub max_latency_s: f64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            batch_cycles: 1000,
            max_latency_s: 1.0,
        }
    }
}

/// How a run ended, for the last event of the recording.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEnd {
    /// The whole plan ran.
    Completed,
    /// A stop request (Ctrl-C, SIGTERM) ended it early.
    Stopped,
    /// The run failed with this error.
    Failed(String),
}

/// Logs a run into a recording stream.
pub struct Recorder {
    rec: RecordingStream,
    platform: Platform,
    scene: Scene,
    force_limits_n: [f64; AXES],
    options: RecorderOptions,
    last_flush: std::time::Instant,
    cols: Columns,
    master: Option<usize>,
    flags: [AxisFlags; AXES],
    last: Option<(usize, f64)>,
    /// G's actual and planned positions at the last two cycles, newest first, for the
    /// table's acceleration.
    positions: [Option<([f64; 3], [f64; 3])>; 2],
    cycles: usize,
    switches: usize,
    fallbacks: usize,
}

#[derive(Default)]
struct Columns {
    cycle: Vec<i64>,
    time_s: Vec<f64>,
    cockpit: Vec<([f32; 3], [f32; 4])>,
    planned: Vec<([f32; 3], [f32; 4])>,
    sliders: [Vec<([f32; 3], [f32; 4])>; AXES],
    links: [Vec<([f32; 3], [f32; 4])>; AXES],
    scalars: Scalars,
    accel: Accelerations,
}

/// The table's acceleration, achieved and target, at the cycle before each buffered one (the
/// central second difference needs the cycle after it), on timelines of their own.
#[derive(Default)]
struct Accelerations {
    cycle: Vec<i64>,
    time_s: Vec<f64>,
    achieved_m_s2: Vec<f64>,
    target_m_s2: Vec<f64>,
}

/// The scalar series of the buffered cycles, each flat: `width` values per cycle.
#[derive(Default)]
struct Scalars {
    slider_actual_m: Vec<f64>,
    slider_planned_m: Vec<f64>,
    slider_setpoint_m: Vec<f64>,
    loads_predicted_n: Vec<f64>,
    loads_measured_n: Vec<f64>,
    loads_limit_n: Vec<f64>,
    master: Vec<f64>,
    attitude_error_rad: Vec<f64>,
    translation_error_m: Vec<f64>,
    time_index_lag_s: Vec<f64>,
    force_saturated: Vec<f64>,
    command_saturated: Vec<f64>,
    /// Only from a plant with ground truth; logged when every buffered cycle has it.
    closure_error_m: Vec<f64>,
}

impl Scalars {
    /// Each series with its entity and width, in the schema's order.
    fn series(&self) -> [(&'static str, usize, &[f64]); 13] {
        [
            (path::SLIDER_POSITION_ACTUAL, AXES, &self.slider_actual_m),
            (path::SLIDER_POSITION_PLANNED, AXES, &self.slider_planned_m),
            (
                path::SLIDER_POSITION_SETPOINT,
                AXES,
                &self.slider_setpoint_m,
            ),
            (path::LOADS_PREDICTED, AXES, &self.loads_predicted_n),
            (path::LOADS_MEASURED, AXES, &self.loads_measured_n),
            (path::LOADS_LIMIT, 2, &self.loads_limit_n),
            (path::MASTER, 1, &self.master),
            (path::ERROR_ATTITUDE, 3, &self.attitude_error_rad),
            (path::ERROR_TRANSLATION, 1, &self.translation_error_m),
            (path::TIME_INDEX_LAG, 1, &self.time_index_lag_s),
            (path::SATURATION_FORCE, AXES, &self.force_saturated),
            (path::SATURATION_COMMAND, AXES, &self.command_saturated),
            (path::TRUTH_CLOSURE_ERROR, 1, &self.closure_error_m),
        ]
    }
}

/// Axis colours shared by every six-series plot (RGB).
pub const AXIS_COLORS: [[u8; 3]; AXES] = [
    [230, 25, 75],
    [60, 180, 75],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 200, 200],
];

impl Recorder {
    /// A recorder on `rec` for `platform`; `force_limits_n` are the drives' limits F_max,i,
    /// Logs the series styles (names, colours) statically; the scene is logged separately
    /// with [`Scene::log`].
    pub fn new(
        rec: RecordingStream,
        platform: &Platform,
        scene: Scene,
        force_limits_n: [f64; AXES],
        options: RecorderOptions,
    ) -> Result<Self, RecordingError> {
        let r = Self {
            rec,
            platform: platform.clone(),
            scene,
            force_limits_n,
            options: RecorderOptions {
                batch_cycles: options.batch_cycles.max(1),
                max_latency_s: options.max_latency_s,
            },
            last_flush: std::time::Instant::now(),
            cols: Columns::default(),
            master: None,
            flags: [AxisFlags::default(); AXES],
            last: None,
            positions: [None; 2],
            cycles: 0,
            switches: 0,
            fallbacks: 0,
        };
        r.log_styles()?;
        Ok(r)
    }

    /// The stream being recorded to.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Cycles, master switches and fallback events recorded so far.
    pub fn counts(&self) -> (usize, usize, usize) {
        (self.cycles, self.switches, self.fallbacks)
    }

    fn log_styles(&self) -> Result<(), RecordingError> {
        let axes =
            |prefix: &str| -> Vec<String> { (1..=AXES).map(|i| format!("{prefix}{i}")).collect() };
        // Measured and actual lines in each axis's colour; planned, setpoint and predicted ones
        // in a paler version of it, so the two can be told apart in one plot.
        let six = |names: Vec<String>, width: f32, pale: bool| {
            let colors = AXIS_COLORS.map(|c| {
                if pale {
                    c.map(|v| ((u16::from(v) + 255) / 2) as u8)
                } else {
                    c
                }
            });
            rerun::SeriesLines::new()
                .with_names(names)
                .with_colors(colors)
                .with_widths([width; AXES])
        };
        self.rec
            .log_static(path::SLIDER_POSITION_ACTUAL, &six(axes("p"), 2.0, false))?;
        self.rec.log_static(
            path::SLIDER_POSITION_PLANNED,
            &six(axes("p planned "), 1.0, true),
        )?;
        self.rec.log_static(
            path::SLIDER_POSITION_SETPOINT,
            &six(axes("p setpoint "), 1.0, true),
        )?;
        self.rec
            .log_static(path::LOADS_PREDICTED, &six(axes("predicted "), 1.0, true))?;
        self.rec
            .log_static(path::LOADS_MEASURED, &six(axes("measured "), 2.0, false))?;
        // The limits in black, a colour no axis has.
        self.rec.log_static(
            path::LOADS_LIMIT,
            &rerun::SeriesLines::new()
                .with_names(["+F_max", "-F_max"])
                .with_colors([[0, 0, 0], [0, 0, 0]])
                .with_widths([1.5, 1.5]),
        )?;
        self.rec.log_static(
            path::MASTER,
            &rerun::SeriesLines::new()
                .with_names(["master axis"])
                .with_colors([MASTER_COLOR[..3].try_into().unwrap_or([255, 0, 255])])
                .with_widths([2.0]),
        )?;
        self.rec.log_static(
            path::ERROR_ATTITUDE,
            &rerun::SeriesLines::new()
                .with_names(["roll", "pitch", "yaw"])
                .with_colors([[230, 40, 40], [40, 200, 40], [40, 80, 230]]),
        )?;
        self.rec.log_static(
            path::SATURATION_FORCE,
            &six(axes("force sat. "), 1.0, false),
        )?;
        self.rec.log_static(
            path::SATURATION_COMMAND,
            &six(axes("command sat. "), 1.0, true),
        )?;
        Ok(())
    }

    fn set_time(&self, cycle: usize, t_s: f64) {
        self.rec
            .set_time_sequence(path::TIMELINE_CYCLE, cycle as i64);
        self.rec.set_duration_secs(path::TIMELINE_SIM_TIME, t_s);
    }

    fn event(&self, entity: &str, level: &str, text: String) -> Result<(), RecordingError> {
        self.rec.log(
            entity,
            &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::from(level)),
        )?;
        Ok(())
    }

    fn record(&mut self, f: &CycleFrame<'_>) -> Result<(), RecordingError> {
        let p = &self.platform;
        let s = f.states;
        self.cols.cycle.push(f.cycle as i64);
        self.cols.time_s.push(f.t_s);
        self.cols.cockpit.push(pose_tq(f.actual));
        self.cols.planned.push(pose_tq(f.planned));

        // Slider and link frames from the measured sliders and the actual pose, so hardware
        // runs (actual pose = forward kinematics) are drawn the same way.
        let r_cockpit = f.actual.angles.rotation();
        for (i, (sl, state)) in p.sliders.iter().zip(s.iter()).enumerate() {
            let g = p.guideway_of(i);
            let p_i = state.position_m;
            let slider_base = g.origin_base.coords + g.rotation_base * (Vector3::y() * p_i);
            let q_slider = UnitQuaternion::from_rotation_matrix(&g.rotation_base)
                * self.scene.slider_rotation_guideway[i];
            self.cols.sliders[i].push((f32x3(&slider_base), quat(&q_slider)));
            let lower_base = g.origin_base.coords
                + g.rotation_base * (sl.lower_joint_guideway + Vector3::y() * p_i);
            let upper_base =
                f.actual.position_base + r_cockpit * p.upper_joints_cockpit[sl.upper_joint].coords;
            let q_link =
                UnitQuaternion::rotation_between(&Vector3::x(), &(upper_base - lower_base))
                    .unwrap_or_else(UnitQuaternion::identity);
            self.cols.links[i].push((f32x3(&lower_base), quat(&q_link)));
        }

        let sc = &mut self.cols.scalars;
        sc.slider_actual_m.extend(s.iter().map(|a| a.position_m));
        sc.slider_planned_m.extend(f.planned_sliders_m);
        sc.slider_setpoint_m
            .extend(f.commands.iter().map(|c| c.position_m));
        sc.loads_predicted_n
            .extend(f.report.predicted_loads_n.iter().copied());
        sc.loads_measured_n.extend(s.iter().map(|a| a.force_n));
        let fmax = self.force_limits_n.iter().cloned().fold(0.0, f64::max);
        sc.loads_limit_n.extend([fmax, -fmax]);
        sc.master
            .push(f.report.master.map_or(0.0, |m| (m + 1) as f64));
        sc.attitude_error_rad.extend(f.errors.attitude_rad);
        sc.translation_error_m
            .push(f.errors.translation_base_m.norm());
        sc.time_index_lag_s.push(f.errors.time_index_lag_s);
        sc.force_saturated.extend(
            s.iter()
                .map(|a| f64::from(u8::from(a.flags.force_saturated))),
        );
        sc.command_saturated.extend(
            s.iter()
                .map(|a| f64::from(u8::from(a.flags.command_saturated))),
        );
        if let Some(t) = f.truth {
            sc.closure_error_m.push(t.max_closure_error_m);
        }
        let now = (
            f.actual.position_base.into(),
            f.planned.position_base.into(),
        );
        if let ([Some(p1), Some(p2)], Some((cycle, t_s))) = (self.positions, self.last) {
            let t2 = (f.t_s - t_s).powi(2);
            let d2 = |x: [f64; 3], y: [f64; 3], z: [f64; 3]| {
                (0..3).map(move |c| (x[c] - 2.0 * y[c] + z[c]) / t2)
            };
            let a = &mut self.cols.accel;
            a.cycle.push(cycle as i64);
            a.time_s.push(t_s);
            a.achieved_m_s2.extend(d2(now.0, p1.0, p2.0));
            a.target_m_s2.extend(d2(now.1, p1.1, p2.1));
        }
        self.positions = [Some(now), self.positions[0]];

        self.events(f)?;
        self.last = Some((f.cycle, f.t_s));
        self.cycles += 1;
        if self.cols.cycle.len() >= self.options.batch_cycles
            || self.last_flush.elapsed().as_secs_f64() >= self.options.max_latency_s
        {
            self.flush()?;
        }
        Ok(())
    }

    fn events(&mut self, f: &CycleFrame<'_>) -> Result<(), RecordingError> {
        let mut timed = false;
        let mut at = |me: &Self| {
            if !timed {
                me.set_time(f.cycle, f.t_s);
                timed = true;
            }
        };
        if f.report.master != self.master {
            at(self);
            if let Some(old) = self.master {
                self.color_slider(old, None)?;
            }
            if let Some(new) = f.report.master {
                self.color_slider(new, Some(MASTER_COLOR))?;
            }
            self.master = f.report.master;
        }
        if let Some(sw) = f.report.switch {
            at(self);
            let loads: Vec<String> = sw.loads_n.iter().map(|l| format!("{l:.1}")).collect();
            self.event(
                path::EVENTS_SWITCHES,
                rerun::TextLogLevel::INFO,
                format!(
                    "t = {:.3} s: master switch {} -> {}; predicted loads [{}] N",
                    sw.t_s,
                    sw.from + 1,
                    sw.to + 1,
                    loads.join(", ")
                ),
            )?;
            self.switches += 1;
        }
        let fallback = match f.report.outcome {
            Some(SolveOutcome::NoRoot {
                wrong_sign_roots,
                master_ahead,
                applied,
                // Only a master past a reversal is worth a warning; the other two are the designed
                // behaviour on most cycles of a run and would bury it.
            }) => Some(if master_ahead {
                (
                    rerun::TextLogLevel::DEBUG,
                    format!("no root: the master is ahead of the plan; applied {applied:?}"),
                )
            } else {
                (
                    rerun::TextLogLevel::WARN,
                    format!("no root with the right slope sign ({wrong_sign_roots} of the wrong sign); applied {applied:?}"),
                )
            }),
            Some(SolveOutcome::Flat { applied }) => Some((
                rerun::TextLogLevel::DEBUG,
                format!("the master was nearly still; applied {applied:?}"),
            )),
            Some(SolveOutcome::Chosen { candidates }) => Some((
                rerun::TextLogLevel::DEBUG,
                format!("{candidates} roots with the right slope sign; took the earliest"),
            )),
            _ => None,
        };
        if let Some((level, text)) = fallback {
            at(self);
            self.event(
                path::EVENTS_FALLBACKS,
                level,
                format!(
                    "t = {:.3} s: time index {:.4} s: {text}",
                    f.t_s, f.report.time_index_s
                ),
            )?;
            self.fallbacks += 1;
        }
        for (i, state) in f.states.iter().enumerate() {
            let now = state.flags;
            let was = self.flags[i];
            if now.fault && !was.fault {
                at(self);
                self.event(
                    path::EVENTS_FAULTS,
                    rerun::TextLogLevel::ERROR,
                    format!("t = {:.3} s: axis {} reports a drive fault", f.t_s, i + 1),
                )?;
            }
            if now.at_limit && !was.at_limit {
                at(self);
                self.event(
                    path::EVENTS_FAULTS,
                    rerun::TextLogLevel::WARN,
                    format!(
                        "t = {:.3} s: axis {} at a limit switch ({:.4} m)",
                        f.t_s,
                        i + 1,
                        state.position_m
                    ),
                )?;
            }
            self.flags[i] = now;
        }
        Ok(())
    }

    fn color_slider(&self, i: usize, color: Option<[u8; 4]>) -> Result<(), RecordingError> {
        let colors = match color {
            Some(c) => vec![c; self.scene.sliders[i].boxes.len()],
            None => self.scene.slider_colors(i),
        };
        if colors.is_empty() {
            return Ok(());
        }
        self.rec.log(
            path::slider_shape(i),
            &rerun::Boxes3D::update_fields().with_colors(colors.into_iter().map(rgba)),
        )?;
        Ok(())
    }

    /// Sends the buffered cycles.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.last_flush = std::time::Instant::now();
        let n = self.cols.cycle.len();
        if n == 0 {
            return Ok(());
        }
        let cols = std::mem::take(&mut self.cols);
        let times = || {
            [
                TimeColumn::new_sequence(path::TIMELINE_CYCLE, cols.cycle.clone()),
                TimeColumn::new_duration_secs(path::TIMELINE_SIM_TIME, cols.time_s.clone()),
            ]
        };
        let transforms =
            |entity: String, rows: &[([f32; 3], [f32; 4])]| -> Result<(), RecordingError> {
                let t = rerun::Transform3D::update_fields()
                    .with_many_translation(rows.iter().map(|r| r.0))
                    .with_many_quaternion(rows.iter().map(|r| rerun::Quaternion::from_xyzw(r.1)))
                    .columns_of_unit_batches()?;
                self.rec.send_columns(entity, times(), t)?;
                Ok(())
            };
        transforms(path::COCKPIT.into(), &cols.cockpit)?;
        transforms(path::COCKPIT_PLANNED.into(), &cols.planned)?;
        for i in 0..AXES {
            transforms(path::slider(i), &cols.sliders[i])?;
            transforms(path::link(i), &cols.links[i])?;
        }
        for (entity, width, values) in cols.scalars.series() {
            if values.len() != n * width {
                // The closure error of a plant without ground truth.
                continue;
            }
            let c = rerun::Scalars::new(values.iter().copied())
                .columns(std::iter::repeat_n(width, n))?;
            self.rec.send_columns(entity, times(), c)?;
        }
        let a = &cols.accel;
        let m = a.cycle.len();
        if m > 0 {
            for (entity, values) in [
                (path::TABLE_ACCEL_ACHIEVED, &a.achieved_m_s2),
                (path::TABLE_ACCEL_TARGET, &a.target_m_s2),
            ] {
                let times = [
                    TimeColumn::new_sequence(path::TIMELINE_CYCLE, a.cycle.clone()),
                    TimeColumn::new_duration_secs(path::TIMELINE_SIM_TIME, a.time_s.clone()),
                ];
                let c = rerun::Scalars::new(values.iter().copied())
                    .columns(std::iter::repeat_n(3, m))?;
                self.rec.send_columns(entity, times, c)?;
            }
        }
        Ok(())
    }

    /// Sends what is buffered and logs how the run ended.
    pub fn finish(&mut self, end: &RunEnd) -> Result<(), RecordingError> {
        self.flush()?;
        let (cycle, t_s) = self.last.unwrap_or((0, 0.0));
        self.set_time(cycle, t_s);
        match end {
            RunEnd::Completed => {}
            RunEnd::Stopped => self.event(
                path::EVENTS_FAULTS,
                rerun::TextLogLevel::WARN,
                format!(
                    "t = {t_s:.3} s: run stopped early on request after {} cycles",
                    self.cycles
                ),
            )?,
            RunEnd::Failed(why) => self.event(
                path::EVENTS_FAULTS,
                rerun::TextLogLevel::ERROR,
                format!("t = {t_s:.3} s: run failed: {why}"),
            )?,
        }
        Ok(())
    }
}

fn pose_tq(pose: &Pose) -> ([f32; 3], [f32; 4]) {
    let iso = pose.to_isometry();
    (f32x3(&iso.translation.vector), quat(&iso.rotation))
}

impl RunObserver for Recorder {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), crate::run::ObserverError> {
        self.record(frame).map_err(crate::run::ObserverError::new)
    }
}
