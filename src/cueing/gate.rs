//! The gate every live aircraft state passes before the washout: bad packets, duplicates and
//! late arrivals counted and dropped, a spike bounded in its rate of change, silence noticed.
//! Nothing that fails here reaches the planner.

use super::packet::{PacketError, Protocol};
use super::AircraftState;

/// The gate's bounds (the `[live]` section's, see [`crate::live::LiveSettings`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateSettings {
    /// Most rate of change of the specific force passed on (m/s^3).
    pub max_specific_force_rate_m_s3: f64,
    /// Most rate of change of a body rate passed on (rad/s^2).
    pub max_omega_rate_rad_s2: f64,
    /// No accepted state for this long is silence (s).
    pub stale_after_s: f64,
}

/// What the gate has seen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct GateCounts {
    /// Passed on.
    pub accepted: u64,
    /// Wrong length, version or header, or a group missing.
    pub malformed: u64,
    /// A NaN or infinite field.
    pub non_finite: u64,
    /// A field beyond any aircraft.
    pub implausible: u64,
    /// The same packet as the last one accepted.
    pub duplicate: u64,
    /// Not later than the last one accepted.
    pub late: u64,
    /// Passed on with a rate of change bounded.
    pub spike_limited: u64,
}

/// The gate's state.
#[derive(Debug, Clone)]
pub struct Gate {
    settings: GateSettings,
    last: Option<AircraftState>,
    last_packet: Option<Vec<u8>>,
    /// What it has seen.
    pub counts: GateCounts,
}

impl Gate {
    /// A gate that has seen nothing.
    pub fn new(settings: GateSettings) -> Self {
        Self {
            settings,
            last: None,
            last_packet: None,
            counts: GateCounts::default(),
        }
    }

    /// A packet of `protocol` received at `t_s`: the state to pass on, or `None`.
    pub fn packet(&mut self, protocol: Protocol, bytes: &[u8], t_s: f64) -> Option<AircraftState> {
        if self.last_packet.as_deref() == Some(bytes) {
            self.counts.duplicate += 1;
            return None;
        }
        match protocol.parse(bytes, t_s) {
            Ok(s) => {
                let out = self.state(s);
                if out.is_some() {
                    self.last_packet = Some(bytes.to_vec());
                }
                out
            }
            Err(
                PacketError::Length { .. }
                | PacketError::Version(_)
                | PacketError::Header(_)
                | PacketError::Missing(_),
            ) => {
                self.counts.malformed += 1;
                None
            }
            Err(PacketError::NonFinite(_)) => {
                self.counts.non_finite += 1;
                None
            }
            Err(PacketError::Implausible { .. }) => {
                self.counts.implausible += 1;
                None
            }
        }
    }

    /// A parsed state: dropped when late, its change bounded when it jumps.
    pub fn state(&mut self, mut s: AircraftState) -> Option<AircraftState> {
        if let Some(last) = &self.last {
            let dt = s.t_s - last.t_s;
            if dt <= 0.0 || !dt.is_finite() {
                self.counts.late += 1;
                return None;
            }
            let mut limited = false;
            let mut bound = |x: &mut [f64; 3], prev: &[f64; 3], rate: f64| {
                for (v, p) in x.iter_mut().zip(prev) {
                    let step = (*v - p).clamp(-rate * dt, rate * dt);
                    if p + step != *v {
                        limited = true;
                        *v = p + step;
                    }
                }
            };
            bound(
                &mut s.specific_force_frd_m_s2,
                &last.specific_force_frd_m_s2,
                self.settings.max_specific_force_rate_m_s3,
            );
            bound(
                &mut s.omega_frd_rad_s,
                &last.omega_frd_rad_s,
                self.settings.max_omega_rate_rad_s2,
            );
            if limited {
                self.counts.spike_limited += 1;
            }
        }
        self.counts.accepted += 1;
        self.last = Some(s);
        Some(s)
    }

    /// Whether nothing has been accepted for longer than the stale time at `now_s` (never
    /// before the first state).
    pub fn is_stale(&self, now_s: f64) -> bool {
        self.last
            .is_some_and(|l| now_s - l.t_s > self.settings.stale_after_s)
    }
}

#[cfg(test)]
mod tests {
    use super::super::fgnetfdm;
    use super::*;

    const SETTINGS: GateSettings = GateSettings {
        max_specific_force_rate_m_s3: 980.665,
        max_omega_rate_rad_s2: 50.0,
        stale_after_s: 0.5,
    };

    fn level(t_s: f64) -> AircraftState {
        AircraftState {
            t_s,
            specific_force_frd_m_s2: [0.0, 0.0, -super::super::G],
            omega_frd_rad_s: [0.0; 3],
            attitude_rad: [0.0; 3],
        }
    }

    #[test]
    fn a_hostile_stream_is_counted_and_only_good_states_pass() {
        let mut g = Gate::new(SETTINGS);
        let good = fgnetfdm::encode(&level(0.0));
        assert!(g.packet(Protocol::FgNetFdm, &good, 0.00).is_some());
        assert!(
            g.packet(Protocol::FgNetFdm, &good, 0.01).is_none(),
            "the same packet again"
        );
        assert!(g.packet(Protocol::FgNetFdm, &good[..100], 0.02).is_none());
        assert!(
            g.packet(Protocol::FgNetFdm, &[0xAB; 408], 0.03).is_none(),
            "random bytes: wrong version"
        );
        let mut nan = fgnetfdm::encode(&level(0.0));
        nan[36..40].copy_from_slice(&f32::NAN.to_be_bytes());
        assert!(g.packet(Protocol::FgNetFdm, &nan, 0.04).is_none());
        // An 8 g jump 50 ms after the last accepted state passes bounded at 100 g/s: 5 g.
        let mut jump = level(0.05);
        jump.specific_force_frd_m_s2[0] = 8.0 * super::super::G;
        let out = g
            .packet(Protocol::FgNetFdm, &fgnetfdm::encode(&jump), 0.05)
            .unwrap();
        assert!((out.specific_force_frd_m_s2[0] - 0.05 * 980.665).abs() < 1e-6);
        // Late: not after the last accepted.
        assert!(g.state(level(0.01)).is_none());
        assert_eq!(
            g.counts,
            GateCounts {
                accepted: 2,
                malformed: 2,
                non_finite: 1,
                implausible: 0,
                duplicate: 1,
                late: 1,
                spike_limited: 1,
            }
        );
        assert!(!g.is_stale(0.5));
        assert!(g.is_stale(0.6));
    }
}
