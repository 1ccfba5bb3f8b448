//! The CoE SDO server behind a SubDevice's mailbox (ETG.1000.6, 5.6.2; CiA 301): expedited,
//! normal and segmented downloads and uploads over the [`ObjectDictionary`], and the abort of
//! every refused request with its code.
//!
//! A request is the SM0 mailbox as the master wrote it; the answer goes into SM1. Byte layout
//! of both: mailbox header (length of what follows, address, channel and priority, type 3 =
//! CoE with a 3-bit counter), CoE header (service 2 = SDO request, 3 = SDO response), then the
//! SDO command byte, index, sub-index and data.

use super::od::{abort, ObjectDictionary};

const MAILBOX_HEADER: usize = 6;
/// Mailbox header, CoE header, command, index and sub-index, and a 4-byte data or size field.
const INITIATE: usize = 16;
const COE: u8 = 3;
const SDO_REQUEST: u16 = 2;
const SDO_RESPONSE: u16 = 3;

/// A segmented transfer in progress.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Pending {
    None,
    Download {
        index: u16,
        sub: u8,
        size: usize,
        data: Vec<u8>,
        toggle: bool,
    },
    Upload {
        data: Vec<u8>,
        at: usize,
        toggle: bool,
    },
}

/// One SubDevice's SDO server: the segmented transfer it is in the middle of, if any.
#[derive(Debug, Clone)]
pub struct SdoServer {
    pending: Pending,
    /// Requests served, aborts sent.
    pub counts: (u64, u64),
}

impl Default for SdoServer {
    fn default() -> Self {
        Self {
            pending: Pending::None,
            counts: (0, 0),
        }
    }
}

/// A mailbox the server answers: header fields it echoes.
struct Request<'a> {
    counter: u8,
    sdo: &'a [u8],
}

fn parse(mailbox: &[u8]) -> Option<Request<'_>> {
    if mailbox.len() < MAILBOX_HEADER + 2 {
        return None;
    }
    let len = usize::from(u16::from_le_bytes([mailbox[0], mailbox[1]]));
    if mailbox[5] & 0x0F != COE || MAILBOX_HEADER + len > mailbox.len() || len < 2 {
        return None;
    }
    let coe = u16::from_le_bytes([mailbox[6], mailbox[7]]);
    if coe >> 12 != SDO_REQUEST {
        return None;
    }
    Some(Request {
        counter: (mailbox[5] >> 4) & 0x07,
        sdo: &mailbox[MAILBOX_HEADER + 2..MAILBOX_HEADER + len],
    })
}

/// A reply mailbox: `sdo` after the headers, zero-padded to the 10 bytes of the shortest SDO.
fn reply(counter: u8, sdo: &[u8]) -> Vec<u8> {
    let body = sdo.len().max(8);
    let mut m = vec![0u8; MAILBOX_HEADER + 2 + body];
    m[0..2].copy_from_slice(&((2 + body) as u16).to_le_bytes());
    m[5] = COE | (counter << 4);
    m[6..8].copy_from_slice(&(SDO_RESPONSE << 12).to_le_bytes());
    m[8..8 + sdo.len()].copy_from_slice(sdo);
    m
}

fn abort_reply(counter: u8, index: u16, sub: u8, code: u32) -> Vec<u8> {
    let mut s = vec![0x80];
    s.extend_from_slice(&index.to_le_bytes());
    s.push(sub);
    s.extend_from_slice(&code.to_le_bytes());
    reply(counter, &s)
}

impl SdoServer {
    /// Answers the mailbox `request` (SM0's contents) for a mailbox of `capacity` bytes, on
    /// `od` in PRE-OP (`preop`) or later; `None` for a mailbox that is not a CoE SDO request
    /// (a real SubDevice would answer with a mailbox error; ethercrab sends none).
    pub fn serve(
        &mut self,
        request: &[u8],
        capacity: usize,
        od: &mut ObjectDictionary,
        preop: bool,
    ) -> Option<Vec<u8>> {
        let r = parse(request)?;
        if r.sdo.first().is_some_and(|c| c >> 5 == 4) {
            // The client aborts a transfer: forget it; CiA 301 has no answer to an abort.
            self.pending = Pending::None;
            return None;
        }
        self.counts.0 += 1;
        let out = self.sdo(&r, capacity, od, preop);
        if out.get(8) == Some(&0x80) {
            self.counts.1 += 1;
        }
        Some(out)
    }

    fn sdo(
        &mut self,
        r: &Request<'_>,
        capacity: usize,
        od: &mut ObjectDictionary,
        preop: bool,
    ) -> Vec<u8> {
        let s = r.sdo;
        let c = r.counter;
        let Some(&cmd) = s.first() else {
            return abort_reply(c, 0, 0, abort::COMMAND);
        };
        let (index, sub) = if s.len() >= 4 {
            (u16::from_le_bytes([s[1], s[2]]), s[3])
        } else {
            (0, 0)
        };
        match cmd >> 5 {
            // Download initiate.
            1 => {
                self.pending = Pending::None;
                if s.len() < 8 {
                    return abort_reply(c, index, sub, abort::LENGTH);
                }
                if cmd & 0x10 != 0 {
                    return abort_reply(c, index, sub, abort::UNSUPPORTED);
                }
                let expedited = cmd & 0x02 != 0;
                let sized = cmd & 0x01 != 0;
                if expedited {
                    let n = if sized {
                        4 - usize::from((cmd >> 2) & 0x03)
                    } else {
                        od.get(index, sub).map_or(4, |e| e.value.len().min(4))
                    };
                    return match od.write(index, sub, &s[4..4 + n], preop) {
                        Ok(()) => reply(c, &ack(0x60, index, sub)),
                        Err(code) => abort_reply(c, index, sub, code),
                    };
                }
                let size = u32::from_le_bytes([s[4], s[5], s[6], s[7]]) as usize;
                let data = s[8..].iter().copied().take(size).collect::<Vec<u8>>();
                if data.len() == size {
                    return match od.write(index, sub, &data, preop) {
                        Ok(()) => reply(c, &ack(0x60, index, sub)),
                        Err(code) => abort_reply(c, index, sub, code),
                    };
                }
                if od.get(index, sub).is_none() {
                    let code = if od.has_object(index) {
                        abort::NO_SUBINDEX
                    } else {
                        abort::NO_OBJECT
                    };
                    return abort_reply(c, index, sub, code);
                }
                self.pending = Pending::Download {
                    index,
                    sub,
                    size,
                    data,
                    toggle: false,
                };
                reply(c, &ack(0x60, index, sub))
            }
            // Download segment.
            0 => {
                let Pending::Download {
                    index,
                    sub,
                    size,
                    mut data,
                    toggle,
                } = std::mem::replace(&mut self.pending, Pending::None)
                else {
                    return abort_reply(c, index, sub, abort::COMMAND);
                };
                let t = cmd & 0x10 != 0;
                if t != toggle {
                    return abort_reply(c, index, sub, abort::TOGGLE);
                }
                let last = cmd & 0x01 != 0;
                let body = &s[1..];
                // Segments of up to 7 bytes say how many of the 7 are unused; longer ones are
                // the whole rest of the mailbox.
                let n = if body.len() <= 7 {
                    7usize.saturating_sub(usize::from((cmd >> 1) & 0x07))
                } else {
                    body.len()
                };
                data.extend_from_slice(&body[..n.min(body.len())]);
                let seg_ack = [0x20 | (cmd & 0x10), 0, 0, 0, 0, 0, 0, 0];
                if !last {
                    if data.len() > size {
                        return abort_reply(c, index, sub, abort::LENGTH);
                    }
                    self.pending = Pending::Download {
                        index,
                        sub,
                        size,
                        data,
                        toggle: !toggle,
                    };
                    return reply(c, &seg_ack);
                }
                data.truncate(size);
                if data.len() != size {
                    return abort_reply(c, index, sub, abort::LENGTH);
                }
                match od.write(index, sub, &data, preop) {
                    Ok(()) => reply(c, &seg_ack),
                    Err(code) => abort_reply(c, index, sub, code),
                }
            }
            // Upload initiate.
            2 => {
                self.pending = Pending::None;
                if cmd & 0x10 != 0 {
                    return abort_reply(c, index, sub, abort::UNSUPPORTED);
                }
                let value = match od.read(index, sub) {
                    Ok(v) => v,
                    Err(code) => return abort_reply(c, index, sub, code),
                };
                if value.len() <= 4 {
                    let mut a = ack(0x43 | ((4 - value.len() as u8) << 2), index, sub);
                    a[4..4 + value.len()].copy_from_slice(&value);
                    return reply(c, &a);
                }
                // Normal: the size, then as much as the mailbox holds.
                let room = capacity.saturating_sub(INITIATE);
                let mut a = ack(0x41, index, sub);
                a[4..8].copy_from_slice(&(value.len() as u32).to_le_bytes());
                let first = value.len().min(room);
                a.extend_from_slice(&value[..first]);
                if first < value.len() {
                    self.pending = Pending::Upload {
                        data: value,
                        at: first,
                        toggle: false,
                    };
                }
                reply(c, &a)
            }
            // Upload segment.
            3 => {
                let Pending::Upload { data, at, toggle } =
                    std::mem::replace(&mut self.pending, Pending::None)
                else {
                    return abort_reply(c, index, sub, abort::COMMAND);
                };
                let t = cmd & 0x10 != 0;
                if t != toggle {
                    return abort_reply(c, 0, 0, abort::TOGGLE);
                }
                let room = capacity.saturating_sub(MAILBOX_HEADER + 3);
                let n = (data.len() - at).min(room);
                let last = at + n == data.len();
                let unused = if n < 7 { (7 - n) as u8 } else { 0 };
                let mut seg = vec![(cmd & 0x10) | (unused << 1) | u8::from(last)];
                seg.extend_from_slice(&data[at..at + n]);
                if !last {
                    self.pending = Pending::Upload {
                        data,
                        at: at + n,
                        toggle: !toggle,
                    };
                }
                reply(c, &seg)
            }
            _ => abort_reply(c, index, sub, abort::COMMAND),
        }
    }
}

/// A response's first 8 bytes: command, index, sub-index, 4 zero bytes.
fn ack(cmd: u8, index: u16, sub: u8) -> Vec<u8> {
    let mut a = vec![cmd];
    a.extend_from_slice(&index.to_le_bytes());
    a.push(sub);
    a.extend_from_slice(&[0; 4]);
    a
}
