//! Where the master's frames go: a raw socket on a network interface (a real bus, or one end
//! of a veth pair), or a [`Wire`] in the same process (the SubDevice emulator of
//! [`crate::ecat_sim`]), through ethercrab's own `PduTx`/`PduRx` pair, with no privileges.

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use ethercrab::{PduRx, PduTx};

use crate::rawsock::RawSocket;

/// A bus in the same process.
pub trait Wire: Send {
    /// Takes a frame as the master sent it and makes it the frame as it comes back; false when
    /// it is lost.
    fn transfer(&mut self, frame: &mut [u8]) -> bool;
    /// How long the frame is held before it comes back.
    fn delay(&self) -> Duration {
        Duration::ZERO
    }
}

impl Wire for crate::ecat_sim::Chain {
    fn transfer(&mut self, frame: &mut [u8]) -> bool {
        self.process(frame)
    }

    fn delay(&self) -> Duration {
        self.faults.delay
    }
}

/// A raw socket on an interface as a [`Wire`]: a frame is sent, and the reply taken is the
/// first frame back with the same first datagram index within `timeout` (the master's PDU
/// timeout). A reply to an earlier frame that arrives after the master gave up on it is
/// dropped here: ethercrab's own socket task ends on one, which took the whole bus down with
/// a single late frame.
pub(super) struct RawWire {
    socket: RawSocket,
    timeout: Duration,
    buf: Vec<u8>,
}

/// Ethernet (14) and EtherCAT (2) headers, then the first datagram's command: its index.
const FIRST_INDEX: usize = 17;
/// Where the Ethernet source address lies.
const SOURCE_MAC: std::ops::Range<usize> = 6..12;

impl RawWire {
    /// A raw socket on `interface`, giving each frame `timeout` to come back.
    pub(super) fn open(interface: &str, timeout: Duration) -> std::io::Result<Self> {
        Ok(Self {
            socket: RawSocket::open(interface, None)?,
            timeout,
            buf: vec![0; 2048],
        })
    }
}

impl Wire for RawWire {
    fn transfer(&mut self, frame: &mut [u8]) -> bool {
        let Some(&index) = frame.get(FIRST_INDEX) else {
            return false;
        };
        // A link that is down refuses the send: the frame is lost.
        if self.socket.send(frame).is_err() {
            return false;
        }
        let deadline = Instant::now() + self.timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            let r = match self.socket.recv(&mut self.buf, left) {
                Ok(Some(r)) => r,
                Ok(None) | Err(_) => return false,
            };
            let back = &self.buf[..r.len];
            // The frame itself going out (a packet socket sees both ways; the first SubDevice
            // sets the locally administered bit of the source address on the way back), and
            // late replies to frames already given up on, are skipped.
            let ours = !r.outgoing
                && back.len() >= frame.len()
                && back[FIRST_INDEX] == index
                && back[SOURCE_MAC] != frame[SOURCE_MAC];
            if ours {
                frame.copy_from_slice(&back[..frame.len()]);
                return true;
            }
        }
    }
}

/// The way to the bus.
#[derive(Clone)]
pub enum Link {
    /// A raw socket on this network interface (root or `CAP_NET_RAW`).
    Interface(String),
    /// A bus in this process, under a name for messages.
    InProcess {
        /// What to call it.
        name: String,
        /// The bus.
        wire: Arc<Mutex<dyn Wire>>,
    },
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Interface(i) => write!(f, "Interface({i})"),
            Self::InProcess { name, .. } => write!(f, "InProcess({name})"),
        }
    }
}

impl Link {
    /// The interface's name, or the in-process bus's.
    pub fn name(&self) -> &str {
        match self {
            Self::Interface(i) => i,
            Self::InProcess { name, .. } => name,
        }
    }

    /// A link to `wire`, called `name`.
    pub fn in_process(name: &str, wire: Arc<Mutex<dyn Wire>>) -> Self {
        Self::InProcess {
            name: name.to_string(),
            wire,
        }
    }
}

/// The TX/RX task of a [`Wire`]: every frame the master queues goes through the wire at once
/// and its answer is received before the next one is taken.
pub(super) struct WireTask {
    pub(super) tx: PduTx<'static>,
    pub(super) rx: PduRx<'static>,
    pub(super) wire: Arc<Mutex<dyn Wire>>,
}

impl Future for WireTask {
    type Output = Result<(), String>;

    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        self.tx.replace_waker(cx.waker());
        if self.tx.should_exit() {
            return Poll::Ready(Ok(()));
        }
        while let Some(frame) = self.tx.next_sendable_frame() {
            let mut back: Option<(Vec<u8>, Duration)> = None;
            let wire = self.wire.clone();
            let sent = frame.send_blocking(|bytes| {
                let mut buf = bytes.to_vec();
                let mut w = wire
                    .lock()
                    .map_err(|_| ethercrab::error::Error::SendFrame)?;
                if w.transfer(&mut buf) {
                    back = Some((buf, w.delay()));
                }
                Ok(bytes.len())
            });
            if let Err(e) = sent {
                return Poll::Ready(Err(format!("send: {e}")));
            }
            if let Some((reply, delay)) = back {
                if !delay.is_zero() {
                    std::thread::sleep(delay);
                }
                // A reply for a frame that timed out meanwhile is refused, and the task goes
                // on: the frame counts as lost.
                let _ = self.rx.receive_frame(&reply);
            }
        }
        Poll::Pending
    }
}
