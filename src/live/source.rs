//! Where a live run's aircraft states come from: UDP packets of a flight model, or a flight log
//! replayed against the run's clock. Every state passes the [`Gate`] before anything else
//! sees it.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Instant;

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

    /// Opens the source: reads the log, or binds the socket.
    pub fn open(&self) -> Result<Box<dyn AircraftSource>, SourceError> {
        Ok(match self {
            Self::Csv(file) => Box::new(LogReplay::new(FlightLog::from_file(file)?)),
            Self::Udp { protocol, bind } => Box::new(UdpSource::bind(*protocol, *bind)?),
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
            // Larger than any packet of either protocol, so that a longer datagram arrives
            // truncated and is refused by its length, not read as a shorter one.
            buf: vec![0; 4096],
        })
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
                        latest = Some(a);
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
