//! Master selection: the most heavily loaded axis, with hysteresis and a minimum dwell.

use crate::kinematics::SliderVector;
use crate::platform::AXES;

/// A master switch event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterSwitch {
    /// Wall-clock time of the switch (s).
    pub t_s: f64,
    /// The previous master (0-based).
    pub from: usize,
    /// The new master (0-based).
    pub to: usize,
    /// The predicted loads that decided it (N).
    pub loads_n: SliderVector,
}

/// Picks the master as `argmax |tau_i| / F_max,i` (Section 3.1). A challenger must exceed the
/// current master's normalised load by `hysteresis`, and a master is kept at least `min_dwell_s`,
/// so that two nearly equal loads do not make the master chatter.
#[derive(Debug, Clone, PartialEq)]
pub struct MasterSelector {
    hysteresis: f64,
    min_dwell_s: f64,
    current: Option<usize>,
    since_s: f64,
}

impl MasterSelector {
    /// A selector with no master yet.
    pub fn new(hysteresis: f64, min_dwell_s: f64) -> Self {
        Self {
            hysteresis,
            min_dwell_s,
            current: None,
            since_s: f64::NEG_INFINITY,
        }
    }

    /// The current master.
    pub fn current(&self) -> Option<usize> {
        self.current
    }

    /// Updates the master from the normalised loads at wall-clock `t_s`. Returns the master and
    /// the switch, if one happened (the first choice is not a switch).
    pub fn update(
        &mut self,
        t_s: f64,
        normalised: &[f64; AXES],
        loads_n: &SliderVector,
    ) -> (usize, Option<MasterSwitch>) {
        let best = (0..AXES)
            .max_by(|&a, &b| normalised[a].total_cmp(&normalised[b]))
            .unwrap_or(0);
        let Some(current) = self.current else {
            self.current = Some(best);
            self.since_s = t_s;
            return (best, None);
        };
        let dwelt = t_s - self.since_s >= self.min_dwell_s;
        if best != current && dwelt && normalised[best] > normalised[current] + self.hysteresis {
            self.current = Some(best);
            self.since_s = t_s;
            let switch = MasterSwitch {
                t_s,
                from: current,
                to: best,
                loads_n: *loads_n,
            };
            return (best, Some(switch));
        }
        (current, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hysteresis_and_dwell_prevent_chatter() {
        let mut s = MasterSelector::new(0.05, 0.1);
        let l = SliderVector::zeros();
        let mut n = [0.1, 0.5, 0.2, 0.2, 0.2, 0.2];
        assert_eq!(s.update(0.0, &n, &l), (1, None));
        // A challenger within the margin does not take over.
        n[3] = 0.54;
        assert_eq!(s.update(0.2, &n, &l).0, 1);
        // Past the margin, but within the dwell of... no switch yet happened, so it switches.
        n[3] = 0.56;
        let (m, sw) = s.update(0.3, &n, &l);
        assert_eq!(m, 3);
        assert_eq!(sw.map(|w| (w.from, w.to)), Some((1, 3)));
        // Within the dwell after a switch, even a clear winner waits.
        n[0] = 0.9;
        assert_eq!(s.update(0.35, &n, &l).0, 3);
        assert_eq!(s.update(0.41, &n, &l).0, 0);
    }
}
