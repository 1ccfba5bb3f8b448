//! Setpoint ramps the supervisor generates itself: soft start, controlled stop and park.
//!
//! Both are sampled from profiles with bounded velocity and acceleration, so their first and
//! second differences over the period stay within the same bounds and pass the supervisor's own
//! checks (a function with |f''| <= a has second differences <= a T^2).

use crate::platform::AXES;

/// A finite sequence of setpoints, one per control period.
#[derive(Debug, Clone, PartialEq)]
pub struct Ramp {
    kind: Kind,
    period_s: f64,
    k: usize,
    n: usize,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    /// A straight line from `from` to `to` along a trapezoid of the largest distance.
    Line {
        from: [f64; AXES],
        to: [f64; AXES],
        distance_m: f64,
        v_m_s: f64,
        a_m_s2: f64,
        t_acc_s: f64,
        total_s: f64,
    },
    /// Constant deceleration from `velocity` to rest, all axes stopping together.
    Stop {
        from: [f64; AXES],
        velocity_m_s: [f64; AXES],
        total_s: f64,
    },
}

impl Ramp {
    /// A straight line in slider space from `from` to `to`, with the largest axis moving under
    /// `v_max` and `a_max` (so every axis does), sampled at `period_s`.
    pub fn line(from: [f64; AXES], to: [f64; AXES], v_max: f64, a_max: f64, period_s: f64) -> Self {
        let distance_m = (0..AXES)
            .map(|i| (to[i] - from[i]).abs())
            .fold(0.0, f64::max);
        let (v, t_acc, total) = if distance_m <= 0.0 {
            (v_max, 0.0, 0.0)
        } else if distance_m < v_max * v_max / a_max {
            let t_a = (distance_m / a_max).sqrt();
            (a_max * t_a, t_a, 2.0 * t_a)
        } else {
            let t_a = v_max / a_max;
            (v_max, t_a, 2.0 * t_a + (distance_m - v_max * t_a) / v_max)
        };
        let n = (total / period_s - 1e-9).ceil().max(0.0) as usize;
        Self {
            kind: Kind::Line {
                from,
                to,
                distance_m,
                v_m_s: v,
                a_m_s2: a_max,
                t_acc_s: t_acc,
                total_s: total,
            },
            period_s,
            k: 0,
            n,
        }
    }

    /// A controlled stop from `from` moving at `velocity_m_s`: every axis decelerates
    /// uniformly so all come to rest together, the fastest at `a_max`.
    pub fn stop(from: [f64; AXES], velocity_m_s: [f64; AXES], a_max: f64, period_s: f64) -> Self {
        let v = velocity_m_s.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let total_s = v / a_max;
        Self {
            kind: Kind::Stop {
                from,
                velocity_m_s,
                total_s,
            },
            period_s,
            k: 0,
            n: (total_s / period_s - 1e-9).ceil().max(0.0) as usize,
        }
    }

    /// Setpoints still to come.
    pub fn remaining(&self) -> usize {
        self.n - self.k
    }

    /// The position the ramp ends at.
    pub fn end(&self) -> [f64; AXES] {
        self.at(f64::INFINITY)
    }

    fn at(&self, t: f64) -> [f64; AXES] {
        match &self.kind {
            Kind::Line {
                from,
                to,
                distance_m,
                v_m_s,
                a_m_s2,
                t_acc_s,
                total_s,
            } => {
                if *distance_m <= 0.0 || t >= *total_s {
                    return *to;
                }
                let s = if t < *t_acc_s {
                    0.5 * a_m_s2 * t * t
                } else if t <= total_s - t_acc_s {
                    0.5 * a_m_s2 * t_acc_s * t_acc_s + v_m_s * (t - t_acc_s)
                } else {
                    let r = total_s - t;
                    distance_m - 0.5 * a_m_s2 * r * r
                };
                let f = (s / distance_m).clamp(0.0, 1.0);
                std::array::from_fn(|i| from[i] + (to[i] - from[i]) * f)
            }
            Kind::Stop {
                from,
                velocity_m_s,
                total_s,
            } => {
                let t = t.min(*total_s);
                std::array::from_fn(|i| {
                    if *total_s <= 0.0 {
                        from[i]
                    } else {
                        let v = velocity_m_s[i];
                        from[i] + v * t - 0.5 * (v / total_s) * t * t
                    }
                })
            }
        }
    }
}

impl Iterator for Ramp {
    type Item = [f64; AXES];

    fn next(&mut self) -> Option<[f64; AXES]> {
        if self.k >= self.n {
            return None;
        }
        self.k += 1;
        Some(self.at(self.k as f64 * self.period_s))
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    fn diffs(from: [f64; AXES], r: Ramp, t: f64) -> (f64, f64, [f64; AXES]) {
        let mut pts = vec![from, from];
        pts.extend(r);
        let (mut v, mut a) = (0.0f64, 0.0f64);
        for w in pts.windows(3) {
            for i in 0..AXES {
                v = v.max(((w[2][i] - w[1][i]) / t).abs());
                a = a.max(((w[2][i] - 2.0 * w[1][i] + w[0][i]) / (t * t)).abs());
            }
        }
        (v, a, *pts.last().unwrap())
    }

    #[test]
    fn line_respects_limits_and_ends_on_target() {
        let from = [0.0; AXES];
        let to = [0.3, -0.1, 0.0, 0.05, 0.2, -0.3];
        let r = Ramp::line(from, to, 0.15, 0.5, 0.01);
        // trapezoid: t_a = 0.3 s, cruise (0.3 - 0.045) / 0.15 = 1.7 s, total 2.3 s = 230 cycles.
        assert_eq!(r.remaining(), 230);
        let (v, a, end) = diffs(from, r, 0.01);
        assert!(v <= 0.15 + 1e-12, "{v}");
        assert!(a <= 0.5 + 1e-9, "{a}");
        assert_eq!(end, to);
    }

    #[test]
    fn stop_decelerates_to_rest_together() {
        let from = [0.0; AXES];
        let vel = [0.5, -0.25, 0.0, 0.1, 0.0, 0.0];
        let r = Ramp::stop(from, vel, 2.0, 0.01);
        assert_eq!(r.remaining(), 25); // 0.5 / 2.0 = 0.25 s
        let end = r.end();
        // distance v^2 / 2a over the common stop time v_max / a: 0.5 * 0.25 / 2 = 0.0625 m.
        assert!((end[0] - 0.0625).abs() < 1e-12);
        assert!((end[1] + 0.03125).abs() < 1e-12);
    }
}
