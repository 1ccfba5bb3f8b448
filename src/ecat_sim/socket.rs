//! The chain behind a raw socket (`AF_PACKET`) on a network interface: every EtherCAT frame
//! that arrives is processed and sent back out of the same interface, as the last SubDevice
//! of a real chain returns it. Run it on one end of a veth pair and the master on the other.
//!
//! The socket can be opened in another network namespace ([`Served::start`] with `netns`):
//! the thread that opens it joins that namespace first, and a socket stays in the namespace
//! it was created in.

use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use super::frame::ETHERTYPE;
use super::Chain;

/// A chain served on an interface, until dropped.
pub struct Served {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<io::Result<()>>>,
}

fn check(r: libc::c_int, what: &str) -> io::Result<libc::c_int> {
    if r < 0 {
        let e = io::Error::last_os_error();
        return Err(io::Error::new(e.kind(), format!("{what}: {e}")));
    }
    Ok(r)
}

/// Opens a raw EtherCAT socket on `interface`, in `netns` (a path such as
/// `/run/netns/NAME`) when given.
fn open(interface: &str, netns: Option<&str>) -> io::Result<OwnedFd> {
    if let Some(ns) = netns {
        let f = std::fs::File::open(ns)
            .map_err(|e| io::Error::new(e.kind(), format!("network namespace {ns}: {e}")))?;
        // SAFETY: a valid namespace file descriptor; setns affects only this thread.
        check(
            unsafe { libc::setns(f.as_raw_fd(), libc::CLONE_NEWNET) },
            "setns",
        )?;
    }
    let proto = (ETHERTYPE).to_be() as libc::c_int;
    // SAFETY: plain socket(2) call; the result is checked.
    let fd = check(
        unsafe { libc::socket(libc::AF_PACKET, libc::SOCK_RAW, proto) },
        "socket(AF_PACKET)",
    )?;
    // SAFETY: fd is a fresh, owned descriptor.
    let fd = unsafe { OwnedFd::from_raw_fd(fd) };
    let name = std::ffi::CString::new(interface)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "interface name"))?;
    // SAFETY: a NUL-terminated name.
    let index = unsafe { libc::if_nametoindex(name.as_ptr()) };
    if index == 0 {
        return Err(io::Error::new(
            io::ErrorKind::NotFound,
            format!("no interface `{interface}`"),
        ));
    }
    // SAFETY: zeroed sockaddr_ll, then the fields bind(2) needs.
    let mut addr: libc::sockaddr_ll = unsafe { std::mem::zeroed() };
    addr.sll_family = libc::AF_PACKET as u16;
    addr.sll_protocol = ETHERTYPE.to_be();
    addr.sll_ifindex = index as i32;
    // SAFETY: addr is a valid sockaddr_ll of the size given.
    check(
        unsafe {
            libc::bind(
                fd.as_raw_fd(),
                &addr as *const libc::sockaddr_ll as *const libc::sockaddr,
                std::mem::size_of::<libc::sockaddr_ll>() as u32,
            )
        },
        "bind",
    )?;
    // A receive timeout, so that the loop sees its stop flag.
    let tv = libc::timeval {
        tv_sec: 0,
        tv_usec: 20_000,
    };
    // SAFETY: a valid timeval of the size given.
    check(
        unsafe {
            libc::setsockopt(
                fd.as_raw_fd(),
                libc::SOL_SOCKET,
                libc::SO_RCVTIMEO,
                &tv as *const libc::timeval as *const libc::c_void,
                std::mem::size_of::<libc::timeval>() as u32,
            )
        },
        "setsockopt(SO_RCVTIMEO)",
    )?;
    Ok(fd)
}

fn serve(fd: &OwnedFd, chain: &Mutex<Chain>, stop: &AtomicBool) -> io::Result<()> {
    let mut buf = vec![0u8; 2048];
    while !stop.load(Ordering::Relaxed) {
        // SAFETY: zeroed sockaddr_ll for recvfrom to fill.
        let mut from: libc::sockaddr_ll = unsafe { std::mem::zeroed() };
        let mut len = std::mem::size_of::<libc::sockaddr_ll>() as u32;
        // SAFETY: buf and from are valid for the sizes given.
        let n = unsafe {
            libc::recvfrom(
                fd.as_raw_fd(),
                buf.as_mut_ptr() as *mut libc::c_void,
                buf.len(),
                0,
                &mut from as *mut libc::sockaddr_ll as *mut libc::sockaddr,
                &mut len,
            )
        };
        if n < 0 {
            let e = io::Error::last_os_error();
            match e.kind() {
                io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted => continue,
                // The interface went down: wait for it to come back.
                _ if e.raw_os_error() == Some(libc::ENETDOWN) => {
                    std::thread::sleep(Duration::from_millis(5));
                    continue;
                }
                _ => return Err(e),
            }
        }
        // Our own replies, seen going out.
        if from.sll_pkttype == libc::PACKET_OUTGOING {
            continue;
        }
        let n = n as usize;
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
        // SAFETY: buf holds n valid bytes.
        let sent = unsafe { libc::send(fd.as_raw_fd(), buf.as_ptr() as *const libc::c_void, n, 0) };
        if sent < 0 {
            let e = io::Error::last_os_error();
            if e.raw_os_error() != Some(libc::ENETDOWN) {
                return Err(e);
            }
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
                let fd = match open(&iface, ns.as_deref()) {
                    Ok(fd) => {
                        let _ = ready_tx.send(Ok(()));
                        fd
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        let _ = ready_tx.send(Err(e));
                        return Err(io::Error::other(msg));
                    }
                };
                serve(&fd, &chain, &flag)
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
