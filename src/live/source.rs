//! Where a live run's aircraft states come from: UDP packets of a flight model, or a flight log
//! replayed against the run's clock. Every state passes the [`Gate`] before anything else
//! sees it.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Instant;

use crate::cueing::lever::LeverArm;
use crate::cueing::{AircraftState, Gate, Protocol};
use crate::motion::FlightLog;

/// Errors of a source.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The `--source` text is not one this reader knows.
    #[error("source `{text}`: {reason}")]
    Spec {
        /// What was given.
        text: String,
        /// Why it is refused.
        reason: String,
    },
    /// The UDP socket could not be opened or read.
    #[error("UDP source {addr}")]
    Socket {
        /// The address.
        addr: String,
        /// Why.
        source: std::io::Error,
    },
    /// The flight log could not be read.
    #[error(transparent)]
    Log(#[from] crate::motion::MotionError),
}

/// A live source, as `sp120 live --source` names it.
#[derive(Debug, Clone, PartialEq)]
pub enum SourceSpec {
    /// `csv:FILE`: a flight log replayed against the run's clock (`builtin:` names work).
    Csv(String),
    /// `fgnetfdm://HOST:PORT` or `xplane://HOST:PORT`: packets received on that address.
    Udp {
        /// The protocol.
        protocol: Protocol,
        /// The address to bind.
        bind: SocketAddr,
    },
}

impl SourceSpec {
    /// Parses `csv:FILE`, `fgnetfdm://HOST:PORT` or `xplane://HOST:PORT`.
    pub fn parse(text: &str) -> Result<Self, SourceError> {
        let spec = |reason: &str| SourceError::Spec {
            text: text.into(),
            reason: reason.into(),
        };
        if let Some(file) = text.strip_prefix("csv:") {
            if file.is_empty() {
                return Err(spec("csv: needs a file, csv:FILE"));
            }
            return Ok(Self::Csv(file.into()));
        }
        for protocol in [Protocol::FgNetFdm, Protocol::XPlane] {
            if let Some(addr) = text
                .strip_prefix(protocol.scheme())
                .and_then(|r| r.strip_prefix("://"))
            {
                let bind = addr
                    .to_socket_addrs()
                    .map_err(|e| spec(&format!("`{addr}` is not HOST:PORT ({e})")))?
                    .next()
                    .ok_or_else(|| spec(&format!("`{addr}` resolves to no address")))?;
                return Ok(Self::Udp { protocol, bind });
            }
        }
        Err(spec(
            "not csv:FILE, fgnetfdm://HOST:PORT or xplane://HOST:PORT",
        ))
    }

    /// Opens the source: reads the log, or binds the socket (X-Plane's states moved to
    /// `live`'s eyepoint).
    pub fn open(&self, live: &super::LiveSettings) -> Result<Box<dyn AircraftSource>, SourceError> {
        Ok(match self {
            Self::Csv(file) => Box::new(LogReplay::new(FlightLog::from_file(file)?)),
            Self::Udp { protocol, bind } => {
                let source = UdpSource::bind(*protocol, *bind)?;
                Box::new(match protocol {
                    Protocol::XPlane => source.at_eyepoint(live.xplane_eyepoint_frd_m),
                    // `A_*_pilot`: the eyepoint's already.
                    Protocol::FgNetFdm => source,
                })
            }
        })
    }
}

/// What a poll found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poll {
    /// The newest state the gate accepted since the last poll.
    pub latest: Option<AircraftState>,
    /// The source's clock at the poll (s): what its states' times are on.
    pub now_s: f64,
}

/// A source of aircraft states.
pub trait AircraftSource {
    /// Everything that arrived by the run's time `cycle_s` (s since its first cycle), passed
    /// through `gate`.
    fn poll(&mut self, cycle_s: f64, gate: &mut Gate) -> Result<Poll, SourceError>;

    /// Whether the source has nothing more to give (a replayed log at its end; never for a
    /// network source, which ends by falling silent).
    fn finished(&self) -> bool;

    /// What it is, for reports.
    fn describe(&self) -> String;
}

/// A flight log replayed against the run's clock: the samples up to each cycle's time, in
/// order, through the gate. Deterministic: the same log gives the same states every run.
#[derive(Debug, Clone)]
pub struct LogReplay {
    log: FlightLog,
    next: usize,
}

impl LogReplay {
    /// Replays `log` from its first sample.
    pub fn new(log: FlightLog) -> Self {
        Self { log, next: 0 }
    }
}

impl AircraftSource for LogReplay {
    fn poll(&mut self, cycle_s: f64, gate: &mut Gate) -> Result<Poll, SourceError> {
        let mut latest = None;
        while let Some(s) = self.log.samples.get(self.next) {
            // A sample stamped within a microsecond of the cycle belongs to it (the log's
            // times are sums of its period).
            if s.t_s > cycle_s + 1e-6 {
                break;
            }
            if let Some(a) = gate.state(*s) {
                latest = Some(a);
            }
            self.next += 1;
        }
        Ok(Poll {
            latest,
            now_s: cycle_s,
        })
    }

    fn finished(&self) -> bool {
        self.next >= self.log.samples.len()
    }

    fn describe(&self) -> String {
        format!("csv:{}", self.log.source)
    }
}

/// Most datagrams read in one poll: a flood is read over several cycles instead of stalling
/// one (the socket's buffer drops what does not fit, as the kernel does for any receiver).
const MAX_DATAGRAMS_PER_POLL: usize = 256;

/// Packets of one protocol received on a UDP socket, stamped by the receiver's monotonic
/// clock (neither protocol carries a usable time).
#[derive(Debug)]
pub struct UdpSource {
    protocol: Protocol,
    socket: UdpSocket,
    addr: SocketAddr,
    started: Instant,
    buf: Vec<u8>,
    lever: LeverArm,
}

impl UdpSource {
    /// Binds `addr`, non-blocking.
    pub fn bind(protocol: Protocol, addr: SocketAddr) -> Result<Self, SourceError> {
        let err = |source| SourceError::Socket {
            addr: addr.to_string(),
            source,
        };
        let socket = UdpSocket::bind(addr).map_err(err)?;
        socket.set_nonblocking(true).map_err(err)?;
        let addr = socket.local_addr().map_err(err)?;
        Ok(Self {
            protocol,
            socket,
            addr,
            started: Instant::now(),
            // One byte longer than the protocol's longest packet, so that a longer datagram
            // arrives truncated and is refused by its length, not read as a shorter one.
            buf: vec![0; protocol.max_len() + 1],
            lever: LeverArm::new([0.0; 3]),
        })
    }

    /// The same source with every accepted state moved from the centre of gravity to the
    /// eyepoint `r_frd_m` (body frame FRD, m).
    pub fn at_eyepoint(mut self, r_frd_m: [f64; 3]) -> Self {
        self.lever = LeverArm::new(r_frd_m);
        self
    }

    /// The bound address (with the port the system chose for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
}

impl AircraftSource for UdpSource {
    fn poll(&mut self, _cycle_s: f64, gate: &mut Gate) -> Result<Poll, SourceError> {
        let mut latest = None;
        for _ in 0..MAX_DATAGRAMS_PER_POLL {
            match self.socket.recv_from(&mut self.buf) {
                Ok((n, _)) => {
                    let t = self.started.elapsed().as_secs_f64();
                    if let Some(a) = gate.packet(self.protocol, &self.buf[..n], t) {
                        latest = Some(self.lever.at_point(&a));
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                // A refused earlier send (ICMP) surfaces here on some systems: not our data.
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                Err(e) => {
                    return Err(SourceError::Socket {
                        addr: self.addr.to_string(),
                        source: e,
                    })
                }
            }
        }
        Ok(Poll {
            latest,
            now_s: self.started.elapsed().as_secs_f64(),
        })
    }

    fn finished(&self) -> bool {
        false
    }

    fn describe(&self) -> String {
        format!("{}://{}", self.protocol.scheme(), self.addr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cueing::{xplane, GateSettings};

    /// An X-Plane packet of `records` records: the three groups the reader needs, the rest of
    /// groups it skips.
    fn xplane_packet(records: usize) -> Vec<u8> {
        let level = AircraftState {
            t_s: 0.0,
            specific_force_frd_m_s2: [0.0, 0.0, -9.8],
            omega_frd_rad_s: [0.0; 3],
            attitude_rad: [0.0; 3],
        };
        let mut b = Protocol::XPlane.encode(&level);
        for k in 3..records {
            b.extend_from_slice(&(1000 + k as i32).to_le_bytes());
            b.extend_from_slice(&[0u8; xplane::RECORD - 4]);
        }
        b
    }

    #[test]
    fn an_xplane_packet_as_long_as_the_parser_allows_arrives_whole() {
        // 114 records and more used to be cut by a 4 096-byte buffer and counted malformed.
        let mut source =
            UdpSource::bind(Protocol::XPlane, "127.0.0.1:0".parse().unwrap()).expect("bind");
        let to = source.local_addr();
        let send = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut gate = Gate::new(GateSettings {
            max_specific_force_rate_m_s3: 1e3,
            max_omega_rate_rad_s2: 1e3,
            stale_after_s: 10.0,
        });
        for records in [114, 200, 201] {
            let packet = xplane_packet(records);
            assert_eq!(packet.len(), 5 + xplane::RECORD * records);
            send.send_to(&packet, to).unwrap();
            let before = gate.counts;
            let seen = (0..200).any(|_| {
                std::thread::sleep(std::time::Duration::from_millis(5));
                let _ = source.poll(0.0, &mut gate).unwrap();
                gate.counts != before
            });
            assert!(seen, "{records} records: nothing arrived");
        }
        // Two whole ones accepted (the second at a later time), the one past 200 refused.
        assert_eq!(gate.counts.accepted, 2, "{:?}", gate.counts);
        assert_eq!(gate.counts.malformed, 1, "{:?}", gate.counts);
    }

    /// Polls `source` until the gate has accepted one more state, and returns it.
    fn next_state(source: &mut dyn AircraftSource, gate: &mut Gate) -> AircraftState {
        for _ in 0..400 {
            std::thread::sleep(std::time::Duration::from_millis(5));
            if let Some(s) = source.poll(0.0, gate).unwrap().latest {
                return s;
            }
        }
        panic!("nothing arrived");
    }

    #[test]
    fn xplane_states_are_moved_to_the_eyepoint_and_fgnetfdm_ones_are_not() {
        // A steady turn at 0.5 rad/s of yaw rate: the pilot 3 m ahead of the centre of gravity
        // feels the centripetal 0.75 m/s^2 towards it (-x), which X-Plane's CG g-loads lack.
        let mut live = crate::config::Config::shipped().unwrap().live;
        live.xplane_eyepoint_frd_m = [3.0, 0.0, 0.0];
        let turning = AircraftState {
            t_s: 0.0,
            specific_force_frd_m_s2: [0.0, 0.0, -9.8],
            omega_frd_rad_s: [0.0, 0.0, 0.5],
            attitude_rad: [0.0; 3],
        };
        let send = UdpSocket::bind("127.0.0.1:0").unwrap();
        for protocol in [Protocol::XPlane, Protocol::FgNetFdm] {
            let spec = SourceSpec::Udp {
                protocol,
                bind: "127.0.0.1:0".parse().unwrap(),
            };
            let mut source = spec.open(&live).unwrap();
            // Port 0 is chosen at bind: the source names the address it got.
            let to: std::net::SocketAddr = source
                .describe()
                .split("://")
                .nth(1)
                .and_then(|a| a.parse().ok())
                .unwrap();
            let mut gate = Gate::new(live.gate());
            send.send_to(&protocol.encode(&turning), to).unwrap();
            let s = next_state(source.as_mut(), &mut gate);
            let expected = match protocol {
                Protocol::XPlane => -0.5 * 0.5 * 3.0,
                Protocol::FgNetFdm => 0.0,
            };
            assert!(
                (s.specific_force_frd_m_s2[0] - expected).abs() < 1e-6,
                "{protocol:?}: {:?}",
                s.specific_force_frd_m_s2
            );
        }
    }
}
