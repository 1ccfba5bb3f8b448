//! The entity-path schema of an sp120 recording: the one place that names every path, its
//! archetype and its unit, so the recorder, the blueprint, the tests and the README agree.
//!
//! Axes and guideways are numbered from 1 in paths, as in the paper. Positions are in the base
//! frame O (z up, metres) unless a path says otherwise; angles are radians; forces newtons.

/// The simulated-time timeline: kT, seconds (a duration).
pub const TIMELINE_SIM_TIME: &str = "sim_time";
/// The control-cycle timeline: k, a sequence.
pub const TIMELINE_CYCLE: &str = "cycle";

/// The frequency axis of the OMCT's and the motion tests' results: a sequence, 100 log10 of
/// the frequency, in rad/s for the OMCT (the standard's twelve are -100, -80, ..., 120) and in
/// Hz for the motion tests, so that the viewer's time-series plot is a Bode plot.
pub const TIMELINE_FREQUENCY: &str = "frequency_centidecades";

/// A frequency's sequence value on [`TIMELINE_FREQUENCY`].
pub fn centidecades(frequency: f64) -> i64 {
    (100.0 * frequency.log10()).round() as i64
}

/// The application id the viewer groups recordings under.
pub const APPLICATION_ID: &str = "sp120";

/// Root of the 3D scene, the base frame O (right-handed, z up, m). Static `ViewCoordinates`.
pub const WORLD: &str = "world";
/// The base frame's axes (static `Arrows3D`, x red, y green, z blue, 0.3 m long).
pub const BASE_FRAME: &str = "world/base_frame";
/// The base link's URDF visuals (static shapes).
pub const BASE: &str = "world/base";
/// The cockpit frame G, actual pose (`Transform3D` per cycle: m, quaternion).
pub const COCKPIT: &str = "world/cockpit";
/// The cockpit's URDF visuals in G (static shapes).
pub const COCKPIT_SHAPE: &str = "world/cockpit/shape";
/// The six upper ball joints `q_k` in G (static `Points3D`, m).
pub const COCKPIT_JOINTS: &str = "world/cockpit/joints";
/// The cockpit frame G, planned pose at the same time: the ghost (`Transform3D` per cycle).
pub const COCKPIT_PLANNED: &str = "world/cockpit_planned";
/// The ghost's shape: the cockpit's box visuals as wireframes (static).
pub const COCKPIT_PLANNED_SHAPE: &str = "world/cockpit_planned/shape";
/// Parent of the six slider entities.
pub const SLIDERS_3D: &str = "world/sliders";
/// Parent of the six link entities.
pub const LINKS_3D: &str = "world/links";
/// Parent of the three guideway entities.
pub const GUIDEWAYS_3D: &str = "world/guideways";

/// Guideway frame S_k, k = 0-based index (static `Transform3D`).
pub fn guideway(k: usize) -> String {
    format!("{GUIDEWAYS_3D}/{}", k + 1)
}

/// The guideway's URDF visuals in S_k (static shapes).
pub fn guideway_shape(k: usize) -> String {
    format!("{}/shape", guideway(k))
}

/// Slider i's URDF link frame, 0-based i (`Transform3D` per cycle, from the measured position).
pub fn slider(i: usize) -> String {
    format!("{SLIDERS_3D}/{}", i + 1)
}

/// Slider i's URDF visuals (static; the box colour changes when the slider becomes or stops
/// being the master).
pub fn slider_shape(i: usize) -> String {
    format!("{}/shape", slider(i))
}

/// Link i's frame: origin at the lower joint, x along the link towards its upper ball joint
/// (`Transform3D` per cycle, from the measured slider and the actual cockpit pose).
pub fn link(i: usize) -> String {
    format!("{LINKS_3D}/{}", i + 1)
}

/// Link i's URDF visuals in its frame (static shapes).
pub fn link_shape(i: usize) -> String {
    format!("{}/shape", link(i))
}

/// A static Markdown table of the platform: strokes, force limits, ratings, the scenario.
pub const PLATFORM_INFO: &str = "platform";

/// Measured slider positions p_i along their rails (`Scalars`, 6 per cycle, m).
pub const SLIDER_POSITION_ACTUAL: &str = "sliders/position/actual";
/// Planned slider positions at kT, the inverse kinematics of the planned pose (`Scalars`, 6, m).
pub const SLIDER_POSITION_PLANNED: &str = "sliders/position/planned";
/// The position setpoints sent for (k+1)T (`Scalars`, 6, m).
pub const SLIDER_POSITION_SETPOINT: &str = "sliders/position/setpoint";

/// Predicted loads tau = J^T F (+ slider inertia) at the upcoming index (`Scalars`, 6, N).
pub const LOADS_PREDICTED: &str = "loads/predicted";
/// Loads read back from the plant or drives: the actuator force along +y_k (`Scalars`, 6, N).
pub const LOADS_MEASURED: &str = "loads/measured";
/// The force limits +F_max and -F_max of the drives (`Scalars`, 2, N; constant lines).
pub const LOADS_LIMIT: &str = "loads/limit";

/// The master axis, 1..=6; 0 when the controller has none (`Scalars`, 1).
pub const MASTER: &str = "master";

/// Actual minus planned roll, pitch, yaw at the same time (`Scalars`, 3, rad).
pub const ERROR_ATTITUDE: &str = "error/attitude";
/// Distance between actual and planned G (`Scalars`, 1, m).
pub const ERROR_TRANSLATION: &str = "error/translation";

/// Lag of the time index behind the setpoints' wall-clock time (k+1)T (`Scalars`, 1, s).
pub const TIME_INDEX_LAG: &str = "time_index/lag";

/// Per-axis force saturation flags, 1 = at the force limit (`Scalars`, 6).
pub const SATURATION_FORCE: &str = "saturation/force";
/// Per-axis command saturation flags, 1 = command input at its range limit (`Scalars`, 6).
pub const SATURATION_COMMAND: &str = "saturation/command";

/// Largest loop-closure separation of the simulated plant (`Scalars`, 1, m; plants with truth).
pub const TRUTH_CLOSURE_ERROR: &str = "truth/closure_error";

/// A live run's specific force asked for and delivered at G, cockpit frame FLU (`Scalars`, 3
/// each, m/s^2), logged when the run is over.
pub const CUES_SPECIFIC_FORCE_DEMANDED: &str = "cues/specific_force/demanded";
/// See [`CUES_SPECIFIC_FORCE_DEMANDED`].
pub const CUES_SPECIFIC_FORCE_DELIVERED: &str = "cues/specific_force/delivered";
/// A live run's rotation rate asked for and delivered, cockpit frame FLU (`Scalars`, 3 each,
/// rad/s).
pub const CUES_OMEGA_DEMANDED: &str = "cues/omega/demanded";
/// See [`CUES_OMEGA_DEMANDED`].
pub const CUES_OMEGA_DELIVERED: &str = "cues/omega/delivered";
/// The aircraft's roll, pitch, yaw as received (`Scalars`, 3, rad).
pub const CUES_AIRCRAFT_ATTITUDE: &str = "cues/aircraft_attitude";
/// The washout's tilt-coordination roll and pitch (`Scalars`, 2, rad).
pub const CUES_TILT: &str = "cues/washout_tilt";
/// The cue pose as it arrived, before the look-ahead delay: x, y, z, roll, pitch, yaw
/// (`Scalars`, 6, m and rad).
pub const CUES_POSE_ARRIVED: &str = "cues/pose_arrived";

/// What the pilot perceives in the aircraft and on the platform (`[perception]`), fx, fy, fz
/// (m/s^2) and p, q, r (rad/s) in head axes (`Scalars`, 6 each), from cycle 1.
pub const CUES_PERCEIVED_AIRCRAFT: &str = "cues/perceived/aircraft";
/// See [`CUES_PERCEIVED_AIRCRAFT`].
pub const CUES_PERCEIVED_PLATFORM: &str = "cues/perceived/platform";

/// The OMCT's results table (static `TextDocument`, Markdown).
pub const OMCT_SUMMARY: &str = "omct/summary";

/// One OMCT test's measured gain and phase (deg), and the washout's own where the test has
/// one (`Scalars` x2 each on [`TIMELINE_FREQUENCY`]).
pub fn omct_response(test: &str) -> String {
    format!("omct/{test}/response")
}

/// See [`omct_response`]: the washout's transfer function at the same frequencies.
pub fn omct_expected(test: &str) -> String {
    format!("omct/{test}/washout")
}

/// One OMCT run's fitted window on `sim_time`: input, output and the fitted sinusoid
/// (`Scalars` x3, the test's input and output units).
pub fn omct_run(test: &str, omega_rad_s: f64) -> String {
    format!("omct/{test}/runs/w{}", path_number(omega_rad_s))
}

/// The motion tests' pass/fail table (static `TextDocument`, Markdown).
pub const MOTION_SUMMARY: &str = "motion/summary";

/// One degree of freedom's amplitude ratio and phase (deg) (`Scalars` x2 on
/// [`TIMELINE_FREQUENCY`]).
pub fn motion_response(dof: &str) -> String {
    format!("motion/frequency_response/{dof}")
}

/// One controller's turn-around trace: planned and actual surge acceleration of G
/// (`Scalars` x2 on `sim_time`, m/s^2).
pub fn motion_turn_around(controller: &str) -> String {
    format!("motion/turn_around/{}", controller.replace(':', "_"))
}

/// The acceleration step: planned and actual heave offset (`Scalars` x2 on `sim_time`, m).
pub const MOTION_STEP: &str = "motion/step";

/// A number as an entity-path part: `0.631` -> `0_631`.
fn path_number(x: f64) -> String {
    format!("{x:.3}").replace(['.', '-'], "_")
}

/// Root of the event logs (`TextLog`).
pub const EVENTS: &str = "events";
/// One entry per master switch: time, from, to, the predicted loads (INFO).
pub const EVENTS_SWITCHES: &str = "events/switches";
/// One entry per time-index fallback (WARN) or several-roots choice (DEBUG).
pub const EVENTS_FALLBACKS: &str = "events/fallbacks";
/// A live run's gate and feed counts, once at its end (INFO).
pub const EVENTS_LIVE: &str = "events/live";
/// Drive faults, limit switches, run errors and early stops (ERROR / WARN).
pub const EVENTS_FAULTS: &str = "events/faults";

/// One row of the schema table (for the README and the tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SchemaEntry {
    /// The entity path (`{i}` stands for 1..=6, `{k}` for 1..=3).
    pub path: &'static str,
    /// The archetype.
    pub archetype: &'static str,
    /// Whether it is static (logged once) or per cycle / per event.
    pub when: &'static str,
    /// The unit.
    pub unit: &'static str,
}

/// The table's achieved acceleration: G's, base frame, x y z (`Scalars` x3 per cycle, m/s^2),
/// the central second difference of its actual position, at each cycle but the first and the
/// last; what [`crate::fidelity`] judges against the target.
pub const TABLE_ACCEL_ACHIEVED: &str = "fidelity/table_acceleration_base/achieved";
/// The target: the same of G's planned position at the same wall-clock time.
pub const TABLE_ACCEL_TARGET: &str = "fidelity/table_acceleration_base/target";

/// Every entity of a recording, for the README table and the tests.
pub const TABLE: &[SchemaEntry] = &[
    e(WORLD, "ViewCoordinates", "static", "m, z up"),
    e(BASE_FRAME, "Arrows3D", "static", "m"),
    e(BASE, "Boxes3D/Cylinders3D", "static", "m"),
    e("world/guideways/{k}", "Transform3D", "static", "m"),
    e(
        "world/guideways/{k}/shape",
        "Boxes3D/Cylinders3D",
        "static",
        "m",
    ),
    e("world/sliders/{i}", "Transform3D", "cycle", "m"),
    e(
        "world/sliders/{i}/shape",
        "Boxes3D",
        "static + at switches",
        "m",
    ),
    e("world/links/{i}", "Transform3D", "cycle", "m"),
    e("world/links/{i}/shape", "Cylinders3D", "static", "m"),
    e(COCKPIT, "Transform3D", "cycle", "m"),
    e(COCKPIT_SHAPE, "Boxes3D/Cylinders3D", "static", "m"),
    e(COCKPIT_JOINTS, "Points3D", "static", "m"),
    e(COCKPIT_PLANNED, "Transform3D", "cycle", "m"),
    e(COCKPIT_PLANNED_SHAPE, "Boxes3D", "static", "m"),
    e(PLATFORM_INFO, "TextDocument", "static", "-"),
    e(SLIDER_POSITION_ACTUAL, "Scalars x6", "cycle", "m"),
    e(SLIDER_POSITION_PLANNED, "Scalars x6", "cycle", "m"),
    e(SLIDER_POSITION_SETPOINT, "Scalars x6", "cycle", "m"),
    e(LOADS_PREDICTED, "Scalars x6", "cycle", "N"),
    e(LOADS_MEASURED, "Scalars x6", "cycle", "N"),
    e(LOADS_LIMIT, "Scalars x2", "cycle", "N"),
    e(MASTER, "Scalars", "cycle", "axis 1..6"),
    e(ERROR_ATTITUDE, "Scalars x3", "cycle", "rad"),
    e(ERROR_TRANSLATION, "Scalars", "cycle", "m"),
    e(TIME_INDEX_LAG, "Scalars", "cycle", "s"),
    e(SATURATION_FORCE, "Scalars x6", "cycle", "0/1"),
    e(SATURATION_COMMAND, "Scalars x6", "cycle", "0/1"),
    e(TRUTH_CLOSURE_ERROR, "Scalars", "cycle (simulators)", "m"),
    e(TABLE_ACCEL_ACHIEVED, "Scalars x3", "cycle", "m/s^2"),
    e(TABLE_ACCEL_TARGET, "Scalars x3", "cycle", "m/s^2"),
    e(
        CUES_SPECIFIC_FORCE_DEMANDED,
        "Scalars x3",
        "live and flight runs",
        "m/s^2",
    ),
    e(
        CUES_SPECIFIC_FORCE_DELIVERED,
        "Scalars x3",
        "live and flight runs",
        "m/s^2",
    ),
    e(
        CUES_OMEGA_DEMANDED,
        "Scalars x3",
        "live and flight runs",
        "rad/s",
    ),
    e(
        CUES_OMEGA_DELIVERED,
        "Scalars x3",
        "live and flight runs",
        "rad/s",
    ),
    e(
        CUES_AIRCRAFT_ATTITUDE,
        "Scalars x3",
        "live and flight runs",
        "rad",
    ),
    e(CUES_TILT, "Scalars x2", "live and flight runs", "rad"),
    e(
        CUES_POSE_ARRIVED,
        "Scalars x6",
        "live and flight runs",
        "m, rad",
    ),
    e(
        CUES_PERCEIVED_AIRCRAFT,
        "Scalars x6",
        "live and flight runs",
        "m/s^2, rad/s",
    ),
    e(
        CUES_PERCEIVED_PLATFORM,
        "Scalars x6",
        "live and flight runs",
        "m/s^2, rad/s",
    ),
    e(EVENTS_SWITCHES, "TextLog", "event", "-"),
    e(EVENTS_FALLBACKS, "TextLog", "event", "-"),
    e(EVENTS_FAULTS, "TextLog", "event", "-"),
    e(EVENTS_LIVE, "TextLog", "live runs", "-"),
    e(OMCT_SUMMARY, "TextDocument", "sp120 omct", "-"),
    e(
        "omct/{test}/response",
        "Scalars x2",
        "sp120 omct, per frequency",
        "gain, deg",
    ),
    e(
        "omct/{test}/washout",
        "Scalars x2",
        "sp120 omct, per frequency",
        "gain, deg",
    ),
    e(
        "omct/{test}/runs/w{w}",
        "Scalars x3",
        "sp120 omct, per cycle",
        "the test's",
    ),
    e(MOTION_SUMMARY, "TextDocument", "sp120 motion-tests", "-"),
    e(
        "motion/frequency_response/{dof}",
        "Scalars x2",
        "sp120 motion-tests, per frequency",
        "ratio, deg",
    ),
    e(
        "motion/turn_around/{controller}",
        "Scalars x2",
        "sp120 motion-tests, per cycle",
        "m/s^2",
    ),
    e(
        MOTION_STEP,
        "Scalars x2",
        "sp120 motion-tests, per cycle",
        "m",
    ),
];

const fn e(
    path: &'static str,
    archetype: &'static str,
    when: &'static str,
    unit: &'static str,
) -> SchemaEntry {
    SchemaEntry {
        path,
        archetype,
        when,
        unit,
    }
}

/// The paths logged once per cycle by every run (the 3D frames for `axes` sliders and links
/// included), in a fixed order.
pub fn per_cycle_paths(axes: usize) -> Vec<String> {
    let mut v: Vec<String> = [
        COCKPIT,
        COCKPIT_PLANNED,
        SLIDER_POSITION_ACTUAL,
        SLIDER_POSITION_PLANNED,
        SLIDER_POSITION_SETPOINT,
        LOADS_PREDICTED,
        LOADS_MEASURED,
        LOADS_LIMIT,
        MASTER,
        ERROR_ATTITUDE,
        ERROR_TRANSLATION,
        TIME_INDEX_LAG,
        SATURATION_FORCE,
        SATURATION_COMMAND,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend((0..axes).map(slider));
    v.extend((0..axes).map(link));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_per_cycle_path_is_in_the_table() {
        let table: Vec<String> = TABLE
            .iter()
            .map(|e| e.path.replace("{i}", "1").replace("{k}", "1"))
            .collect();
        for p in per_cycle_paths(1) {
            assert!(table.contains(&p), "{p} missing from TABLE");
        }
        assert_eq!(slider(0), "world/sliders/1");
        assert_eq!(link_shape(5), "world/links/6/shape");
        assert_eq!(guideway(2), "world/guideways/3");
    }
}
