//! The regime map: a controller's median ratio over force limit x amplitude fraction, one
//! panel per comparator (rows) and per combination of the other varying axes (columns), the
//! cells where the controller did not complete on some record framed.

use std::cmp::Ordering;
use std::collections::BTreeMap;
use std::path::Path;

use super::figures::{drawing, CellRuns, Stat};
use crate::controller::ControllerKind;
use crate::report::heatmap::{write_png, HeatCell, HeatMap, Panel};
use crate::study::StudyError;

/// The map's x axis, the first of these the study varies: how far the motors fall short.
const X_KEYS: [&str; 2] = ["servo.force_limit_fraction", "servo.force_limit_n"];
/// The map's y axis, likewise: how large the motion is, or how far the axes may fall behind.
const Y_KEYS: [&str; 2] = [
    "motion.ground_motion.scale_fraction",
    "supervisor.following_error_m",
];
/// The comparators drawn, one row of panels each, when the study has them.
const COMPARATORS: [&str; 3] = ["best fixed (oracle)", "leave-one-out fixed", "independent"];

/// Where a cell sits on the map: its force limit, its amplitude and its panel's axis values.
type Place = (String, String, Vec<(String, String)>);

/// Axis values in order: numerically where both parse, else as text.
pub(super) fn by_value(a: &str, b: &str) -> Ordering {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => x.total_cmp(&y),
        _ => a.cmp(b),
    }
}

fn value<'a>(axes: &'a [(String, String)], key: &str) -> Option<&'a str> {
    axes.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

/// The values of the axes other than the map's own, for the axes that vary.
fn others(axes: &[(String, String)], varying: &[String]) -> Vec<(String, String)> {
    axes.iter()
        .filter(|(k, _)| varying.contains(k))
        .cloned()
        .collect()
}

/// Whether `label` is a controller of a family the others are compared against (a fixed
/// master, independent tracking: [`crate::controller::ControllerFamily::comparator`]).
fn is_comparator(label: &str) -> bool {
    ControllerKind::parse(label, 1)
        .ok()
        .and_then(|k| k.family())
        .is_some_and(|f| f.comparator)
}

/// Writes `regime_<controller>.png` for every controller that is not a comparator (neither a
/// fixed master nor independent tracking), when the study varies the force limit and the amplitude fraction.
pub(super) fn write(
    stats: &[Stat],
    cells: &[CellRuns],
    dir: &Path,
) -> Result<Vec<String>, StudyError> {
    let distinct = |key: &str| {
        let mut v: Vec<&str> = cells.iter().filter_map(|c| value(&c.axes, key)).collect();
        v.sort_by(|a, b| by_value(a, b));
        v.dedup();
        v
    };
    let pick = |keys: [&'static str; 2]| {
        keys.into_iter()
            .find(|k| distinct(k).len() > 1)
            .unwrap_or(keys[0])
    };
    let (x_key, y_key) = (pick(X_KEYS), pick(Y_KEYS));
    let (xs, ys) = (distinct(x_key), distinct(y_key));
    if xs.is_empty() || ys.is_empty() || xs.len() * ys.len() < 2 {
        return Ok(Vec::new());
    }
    let varying: Vec<String> = cells
        .first()
        .map(|c| {
            c.axes
                .iter()
                .map(|(k, _)| k.clone())
                .filter(|k| k != x_key && k != y_key && distinct(k).len() > 1)
                .collect()
        })
        .unwrap_or_default();
    let mut combos: Vec<Vec<(String, String)>> =
        cells.iter().map(|c| others(&c.axes, &varying)).collect();
    combos.sort_by(|a, b| {
        a.iter()
            .zip(b)
            .map(|((_, x), (_, y))| by_value(x, y))
            .find(|o| o.is_ne())
            .unwrap_or(Ordering::Equal)
    });
    combos.dedup();
    let mut controllers: Vec<&str> = stats
        .iter()
        .map(|s| s.controller.as_str())
        .filter(|c| !is_comparator(c))
        .collect();
    controllers.sort();
    controllers.dedup();
    let at = |axes: &[(String, String)]| {
        (
            value(axes, x_key).unwrap_or_default().to_string(),
            value(axes, y_key).unwrap_or_default().to_string(),
            others(axes, &varying),
        )
    };
    let mut names = Vec::new();
    for ctl in controllers {
        let mut ratios: BTreeMap<(&str, Place), f64> = BTreeMap::new();
        for s in stats.iter().filter(|s| s.controller == ctl) {
            ratios.insert((s.comparator.as_str(), at(&s.axes)), s.stat.median);
        }
        let mut stopped: BTreeMap<Place, (usize, usize)> = BTreeMap::new();
        for c in cells {
            let n = c.stopped.get(ctl).copied().unwrap_or(0);
            stopped.insert(at(&c.axes), (n, c.records));
        }
        let comparators: Vec<&str> = COMPARATORS
            .iter()
            .copied()
            .filter(|k| ratios.keys().any(|(c, _)| c == k))
            .collect();
        if comparators.is_empty() {
            continue;
        }
        let mut map = HeatMap::new(format!("{ctl} / comparator, attitude"), x_key, y_key)
            .x_ticks(xs.iter().copied())
            .y_ticks(ys.iter().copied())
            .columns(combos.len())
            .legend(format!("median ratio; blue: {ctl} better; framed: trips"));
        for comparator in &comparators {
            for combo in &combos {
                let mut grid = Vec::new();
                for y in &ys {
                    for x in &xs {
                        let key = (x.to_string(), y.to_string(), combo.clone());
                        let (k, n) = stopped.get(&key).copied().unwrap_or((0, 0));
                        grid.push(HeatCell {
                            value: ratios.get(&(*comparator, key)).copied(),
                            note: if k > 0 {
                                format!("{k}/{n} stopped")
                            } else {
                                String::new()
                            },
                            marked: k > 0,
                        });
                    }
                }
                let label: Vec<String> = combo.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                let title = if label.is_empty() {
                    format!("vs {comparator}")
                } else {
                    format!("vs {comparator}, {}", label.join(", "))
                };
                map = map.panel(Panel::new(title, grid));
            }
        }
        let file = format!("regime_{}.png", ctl.replace([':', '/'], "_"));
        write_png(&map, &dir.join(&file)).map_err(drawing(dir, &file))?;
        names.push(file);
    }
    Ok(names)
}
