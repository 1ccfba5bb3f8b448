//! The chain behind a raw socket (`AF_PACKET`) on a network interface: every EtherCAT frame
//! that arrives is processed and sent back out of the same interface, as the last SubDevice
//! of a real chain returns it. Run it on one end of a veth pair and the master on the other.
//!
//! The socket can be opened in another network namespace ([`Served::start`] with `netns`):
//! the thread that opens it joins that namespace first, and a socket stays in the namespace
//! it was created in.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use super::Chain;
use crate::rawsock::RawSocket;

/// A chain served on an interface, until dropped.
pub struct Served {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<io::Result<()>>>,
}

fn serve(sock: &RawSocket, chain: &Mutex<Chain>, stop: &AtomicBool) -> io::Result<()> {
    let mut buf = vec![0u8; 2048];
    let down = |e: &io::Error| e.raw_os_error() == Some(libc::ENETDOWN);
    while !stop.load(Ordering::Relaxed) {
        // A bounded wait, so that the loop sees its stop flag.
        let r = match sock.recv(&mut buf, Duration::from_millis(20)) {
            Ok(Some(r)) => r,
            Ok(None) => continue,
            // The interface went down: wait for it to come back.
            Err(e) if down(&e) => {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            Err(e) => return Err(e),
        };
        // Our own replies, seen going out.
        if r.outgoing {
            continue;
        }
        let n = r.len;
        let (ok, delay) = match chain.lock() {
            Ok(mut c) => (c.process(&mut buf[..n]), c.faults.delay),
            Err(_) => return Err(io::Error::other("the chain's lock is poisoned")),
        };
        if !ok {
            continue;
        }
        if !delay.is_zero() {
            std::thread::sleep(delay);
        }
        match sock.send(&buf[..n]) {
            Err(e) if !down(&e) => return Err(e),
            _ => {}
        }
    }
    Ok(())
}

impl Served {
    /// Serves `chain` on `interface` (in `netns`, a namespace path, when given) from a
    /// thread of its own; returns once the socket is open, or with why it could not be.
    pub fn start(
        chain: Arc<Mutex<Chain>>,
        interface: &str,
        netns: Option<&str>,
    ) -> io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (iface, ns, flag) = (
            interface.to_string(),
            netns.map(str::to_string),
            stop.clone(),
        );
        let thread = std::thread::Builder::new()
            .name(format!("ecat-sim-{interface}"))
            .spawn(move || {
                let sock = match RawSocket::open(&iface, ns.as_deref()) {
                    Ok(sock) => {
                        let _ = ready_tx.send(Ok(()));
                        sock
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        let _ = ready_tx.send(Err(e));
                        return Err(io::Error::other(msg));
                    }
                };
                serve(&sock, &chain, &flag)
            })?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self {
                stop,
                thread: Some(thread),
            }),
            Ok(Err(e)) => {
                let _ = thread.join();
                Err(e)
            }
            Err(_) => Err(io::Error::other(
                "the emulator thread ended before it opened",
            )),
        }
    }

    /// Stops serving; the serving thread's error, if it failed.
    pub fn stop(mut self) -> io::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(io::Error::other("the emulator thread panicked")),
            None => Ok(()),
        }
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
