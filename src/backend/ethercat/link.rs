//! Where the master's frames go: a raw socket on a network interface (a real bus, or one end
//! of a veth pair), or a [`Wire`] in the same process (the SubDevice emulator of
//! [`crate::ecat_sim`]), through ethercrab's own `PduTx`/`PduRx` pair, with no privileges.

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;

use ethercrab::{PduRx, PduTx};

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

/// The TX/RX task of an in-process bus: every frame the master queues goes through the wire
/// at once and its answer is received before the next one is taken.
pub(super) struct InProcessTask {
    pub(super) tx: PduTx<'static>,
    pub(super) rx: PduRx<'static>,
    pub(super) wire: Arc<Mutex<dyn Wire>>,
}

impl Future for InProcessTask {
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
                return Poll::Ready(Err(format!("in-process send: {e}")));
            }
            if let Some((reply, delay)) = back {
                if !delay.is_zero() {
                    std::thread::sleep(delay);
                }
                // A reply for a frame that timed out meanwhile is refused: a real late frame
                // is dropped the same way.
                let _ = self.rx.receive_frame(&reply);
            }
        }
        Poll::Pending
    }
}
