//! The aircraft's motion moved from where a source measures it to the pilot's eyepoint.
//!
//! X-Plane's g-loads are the centre of gravity's, while what the pilot feels is the specific
//! force at the eyepoint. On a rigid body, a point `r` from the centre of gravity (body frame)
//! has the specific force `f + w' x r + w x (w x r)`: the angular acceleration's tangential
//! term and the centripetal term, gravity being the same at both points. The body rates and
//! the attitude are the same everywhere on the body. `w'` comes from consecutive states, which
//! the gate has already bounded in their rate of change.

use super::AircraftState;

/// Moves states from the centre of gravity to a point fixed in the body.
#[derive(Debug, Clone, PartialEq)]
pub struct LeverArm {
    r_frd_m: [f64; 3],
    previous: Option<(f64, [f64; 3])>,
    omega_dot_frd_rad_s2: [f64; 3],
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl LeverArm {
    /// The point `r_frd_m` from the centre of gravity, body frame FRD (m).
    pub fn new(r_frd_m: [f64; 3]) -> Self {
        Self {
            r_frd_m,
            previous: None,
            omega_dot_frd_rad_s2: [0.0; 3],
        }
    }

    /// Whether the point is the centre of gravity itself (nothing to move).
    pub fn is_zero(&self) -> bool {
        self.r_frd_m == [0.0; 3]
    }

    /// `state`, measured at the centre of gravity, at the point. The angular acceleration is
    /// the difference of this state's rates and the last one's over their times; the first
    /// state (and one not later than the last) keeps the last estimate, zero at the start.
    pub fn at_point(&mut self, state: &AircraftState) -> AircraftState {
        if self.is_zero() {
            return *state;
        }
        let w = state.omega_frd_rad_s;
        if let Some((t, w0)) = self.previous {
            let dt = state.t_s - t;
            if dt > 0.0 {
                self.omega_dot_frd_rad_s2 = std::array::from_fn(|i| (w[i] - w0[i]) / dt);
            }
        }
        self.previous = Some((state.t_s, w));
        let r = self.r_frd_m;
        let tangential = cross(self.omega_dot_frd_rad_s2, r);
        let centripetal = cross(w, cross(w, r));
        let f = state.specific_force_frd_m_s2;
        AircraftState {
            specific_force_frd_m_s2: std::array::from_fn(|i| f[i] + tangential[i] + centripetal[i]),
            ..*state
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cueing::G;

    fn state(t_s: f64, omega: [f64; 3]) -> AircraftState {
        AircraftState {
            t_s,
            specific_force_frd_m_s2: [0.0, 0.0, -G],
            omega_frd_rad_s: omega,
            attitude_rad: [0.0; 3],
        }
    }

    #[test]
    fn a_yaw_spin_up_gives_the_eyepoint_ahead_its_sideways_and_inward_acceleration() {
        // Yaw accelerating at 0.5 rad/s^2 about the centre of gravity; the pilot 3 m ahead.
        // Independently: the eyepoint moves on a circle of radius 3 m, so its acceleration is
        // alpha * 3 sideways (right, +y, for a positive yaw acceleration) and -omega^2 * 3
        // along x (towards the centre), and the specific force adds it to the CG's.
        let (alpha, x) = (0.5, 3.0);
        let mut lever = LeverArm::new([x, 0.0, 0.0]);
        let dt = 0.02;
        let mut last = None;
        for k in 0..50 {
            let t = k as f64 * dt;
            last = Some((t, lever.at_point(&state(t, [0.0, 0.0, alpha * t]))));
        }
        let (t, s) = last.unwrap();
        let w = alpha * t;
        let f = s.specific_force_frd_m_s2;
        assert!((f[0] + w * w * x).abs() < 1e-12, "{f:?}");
        assert!((f[1] - alpha * x).abs() < 1e-9, "{f:?}");
        assert!((f[2] + G).abs() < 1e-12, "{f:?}");
        assert_eq!(s.omega_frd_rad_s, [0.0, 0.0, w]);
    }

    #[test]
    fn a_pitch_up_onset_pushes_the_pilot_ahead_of_the_centre_of_gravity_down() {
        // Pitch rate rising at 1 rad/s^2: the nose rises, the eyepoint 4 m ahead accelerates
        // up (-z in FRD), so the seat presses harder: the specific force goes more negative.
        let mut lever = LeverArm::new([4.0, 0.0, 0.0]);
        lever.at_point(&state(0.0, [0.0, 0.0, 0.0]));
        let s = lever.at_point(&state(0.01, [0.0, 0.01, 0.0]));
        let f = s.specific_force_frd_m_s2;
        // w' x r = (0, 1, 0) x (4, 0, 0) = (0, 0, -4); w x (w x r) = -q^2 r.
        assert!((f[2] - (-G - 4.0)).abs() < 1e-9, "{f:?}");
        assert!((f[0] + 0.01 * 0.01 * 4.0).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn at_the_centre_of_gravity_nothing_moves() {
        let mut lever = LeverArm::new([0.0; 3]);
        let s = state(1.0, [0.3, -0.2, 0.1]);
        assert_eq!(lever.at_point(&s), s);
    }
}
