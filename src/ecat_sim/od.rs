//! The object dictionary of an emulated CiA 402 drive: the communication objects (0x1000 to
//! 0x1C33) a CoE master reads and writes in PRE-OP, and the drive objects (0x6000 range) the
//! SP-120's drive description maps, with their access rights, sizes and the CiA 301 abort of
//! every refused access.

use std::collections::BTreeMap;

use crate::cia402::objects as o;

/// CiA 301 abort codes (Table 22) the server sends.
pub mod abort {
    /// Toggle bit not alternated.
    pub const TOGGLE: u32 = 0x0503_0000;
    /// Client/server command specifier not valid or unknown.
    pub const COMMAND: u32 = 0x0504_0001;
    /// Unsupported access to an object.
    pub const UNSUPPORTED: u32 = 0x0601_0000;
    /// Attempt to read a write-only object.
    pub const WRITE_ONLY: u32 = 0x0601_0001;
    /// Attempt to write a read-only object.
    pub const READ_ONLY: u32 = 0x0601_0002;
    /// Object does not exist.
    pub const NO_OBJECT: u32 = 0x0602_0000;
    /// Object cannot be mapped to the PDO.
    pub const NOT_MAPPABLE: u32 = 0x0604_0041;
    /// The number and length of the objects to be mapped would exceed the PDO length.
    pub const PDO_TOO_LONG: u32 = 0x0604_0042;
    /// Data type does not match, length of service parameter does not match.
    pub const LENGTH: u32 = 0x0607_0010;
    /// Sub-index does not exist.
    pub const NO_SUBINDEX: u32 = 0x0609_0011;
    /// Value range of parameter exceeded.
    pub const RANGE: u32 = 0x0609_0030;
    /// Data cannot be transferred because of the present device state.
    pub const STATE: u32 = 0x0800_0022;
}

/// Who may write an entry, and when.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Read only.
    Ro,
    /// Read and write in any state.
    Rw,
    /// Read always, write in PRE-OP only (PDO mapping and assignment).
    RwPreOp,
}

/// Where an entry may be mapped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pdo {
    /// Not mappable.
    No,
    /// Into the RxPDO (master to drive).
    Rx,
    /// Into the TxPDO (drive to master).
    Tx,
}

/// One sub-index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// Its value, little-endian, of its type's size (a string's length for strings).
    pub value: Vec<u8>,
    /// Access.
    pub access: Access,
    /// Mappability.
    pub pdo: Pdo,
    /// Whether the size is fixed (numbers) or the value's (a visible string).
    pub fixed_size: bool,
}

/// The dictionary: (index, sub) to entry.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ObjectDictionary {
    entries: BTreeMap<(u16, u8), Entry>,
    /// Take a mapping's count without aborting when entries cannot be mapped, keeping only
    /// those before the first that cannot (as some drives do): the master must read back.
    pub lenient_mapping: bool,
}

/// The identity of a SubDevice (0x1018 and the SII's words 0x08 to 0x0F).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Identity {
    /// Vendor id.
    pub vendor_id: u32,
    /// Product code.
    pub product_id: u32,
    /// Revision.
    pub revision: u32,
    /// Serial number.
    pub serial: u32,
}

/// The longest PDO (bytes) a mapping object takes: eight entries of 32 bits.
pub const MAX_PDO_BYTES: usize = 32;

impl ObjectDictionary {
    /// A CiA 402 servo drive in CSP with `identity` and `name`; `digital_inputs` adds 0x60FD
    /// (drives without it exist: the SP-120's description then cannot map it).
    pub fn cia402_drive(identity: Identity, name: &str, digital_inputs: bool) -> Self {
        let mut d = Self::default();
        use Access::*;
        let num = |d: &mut Self, i, s, v: u64, bytes: usize, a, p| {
            d.entries.insert(
                (i, s),
                Entry {
                    value: v.to_le_bytes()[..bytes].to_vec(),
                    access: a,
                    pdo: p,
                    fixed_size: true,
                },
            );
        };
        // 0x1000 device type: CiA 402 (0x0192), servo drive (0x0002).
        num(&mut d, 0x1000, 0, 0x0002_0192, 4, Ro, Pdo::No);
        d.entries.insert(
            (0x1008, 0),
            Entry {
                value: name.as_bytes().to_vec(),
                access: Ro,
                pdo: Pdo::No,
                fixed_size: false,
            },
        );
        num(&mut d, 0x1018, 0, 4, 1, Ro, Pdo::No);
        for (s, v) in [
            identity.vendor_id,
            identity.product_id,
            identity.revision,
            identity.serial,
        ]
        .into_iter()
        .enumerate()
        {
            num(&mut d, 0x1018, s as u8 + 1, u64::from(v), 4, Ro, Pdo::No);
        }
        // PDO mapping objects: the SP-120 description's default CSP mapping as shipped; eight
        // entries each.
        for (map, entries) in [
            (o::RXPDO_MAPPING, &[0x6040_0010u32, 0x607A_0020][..]),
            (o::TXPDO_MAPPING, &[0x6041_0010u32, 0x6064_0020][..]),
        ] {
            num(&mut d, map, 0, entries.len() as u64, 1, RwPreOp, Pdo::No);
            for s in 1..=8u8 {
                let v = entries.get(usize::from(s) - 1).copied().unwrap_or(0);
                num(&mut d, map, s, u64::from(v), 4, RwPreOp, Pdo::No);
            }
        }
        // Sync manager communication types: mailbox out, in, process data out, in.
        num(&mut d, 0x1C00, 0, 4, 1, Ro, Pdo::No);
        for (s, t) in [(1, 1), (2, 2), (3, 3), (4, 4)] {
            num(&mut d, 0x1C00, s, t, 1, Ro, Pdo::No);
        }
        for (assign, map) in [
            (o::SM2_ASSIGN, o::RXPDO_MAPPING),
            (o::SM3_ASSIGN, o::TXPDO_MAPPING),
        ] {
            num(&mut d, assign, 0, 1, 1, RwPreOp, Pdo::No);
            num(&mut d, assign, 1, u64::from(map), 2, RwPreOp, Pdo::No);
        }
        // Sync manager parameters (ETG.1020): sync type (0 free run, 2 DC SYNC0), cycle time
        // (ns), supported sync types (free run, SM, DC SYNC0), minimum cycle time, copy time,
        // cycle-time-too-small counter, sync error.
        for sm in [0x1C32u16, 0x1C33] {
            num(&mut d, sm, 0, 0x20, 1, Ro, Pdo::No);
            num(&mut d, sm, 1, 0, 2, RwPreOp, Pdo::No);
            num(&mut d, sm, 2, 0, 4, Ro, Pdo::No);
            num(&mut d, sm, 4, 0b111, 2, Ro, Pdo::No);
            num(&mut d, sm, 5, 125_000, 4, Ro, Pdo::No);
            num(&mut d, sm, 6, 10_000, 4, Ro, Pdo::No);
            num(&mut d, sm, 0x0C, 0, 2, Ro, Pdo::No);
            num(&mut d, sm, 0x20, 0, 1, Ro, Pdo::No);
        }
        // Drive objects.
        num(&mut d, o::ERROR_CODE, 0, 0, 2, Ro, Pdo::Tx);
        num(&mut d, o::CONTROLWORD, 0, 0, 2, Rw, Pdo::Rx);
        num(&mut d, o::STATUSWORD, 0, 0, 2, Ro, Pdo::Tx);
        num(&mut d, o::QUICK_STOP_OPTION, 0, 2, 2, Rw, Pdo::No);
        num(&mut d, o::MODES_OF_OPERATION, 0, 0, 1, Rw, Pdo::Rx);
        num(&mut d, o::MODES_DISPLAY, 0, 0, 1, Ro, Pdo::Tx);
        num(&mut d, o::POSITION_ACTUAL, 0, 0, 4, Ro, Pdo::Tx);
        num(
            &mut d,
            o::FOLLOWING_ERROR_WINDOW,
            0,
            0xFFFF_FFFF,
            4,
            Rw,
            Pdo::No,
        );
        num(&mut d, o::FOLLOWING_ERROR_TIMEOUT, 0, 0, 2, Rw, Pdo::No);
        num(&mut d, o::VELOCITY_ACTUAL, 0, 0, 4, Ro, Pdo::Tx);
        num(&mut d, o::TORQUE_ACTUAL, 0, 0, 2, Ro, Pdo::Tx);
        num(&mut d, o::TARGET_POSITION, 0, 0, 4, Rw, Pdo::Rx);
        num(&mut d, o::VELOCITY_OFFSET, 0, 0, 4, Rw, Pdo::Rx);
        num(&mut d, o::TORQUE_OFFSET, 0, 0, 2, Rw, Pdo::Rx);
        num(&mut d, o::INTERPOLATION_PERIOD, 0, 2, 1, Ro, Pdo::No);
        num(&mut d, o::INTERPOLATION_PERIOD, 1, 1, 1, Rw, Pdo::No);
        num(
            &mut d,
            o::INTERPOLATION_PERIOD,
            2,
            (-3i8) as u8 as u64,
            1,
            Rw,
            Pdo::No,
        );
        if digital_inputs {
            num(&mut d, o::DIGITAL_INPUTS, 0, 0, 4, Ro, Pdo::Tx);
        }
        // 0x6502 supported drive modes: CSP (bit 7).
        num(&mut d, 0x6502, 0, 0x80, 4, Ro, Pdo::No);
        d
    }

    /// The entry at `index:sub`.
    pub fn get(&self, index: u16, sub: u8) -> Option<&Entry> {
        self.entries.get(&(index, sub))
    }

    /// Whether the object exists at all (any sub-index).
    pub fn has_object(&self, index: u16) -> bool {
        self.entries
            .range((index, 0)..=(index, u8::MAX))
            .next()
            .is_some()
    }

    /// The value at `index:sub` as an unsigned number (up to 4 bytes).
    pub fn number(&self, index: u16, sub: u8) -> Option<u32> {
        let e = self.get(index, sub)?;
        let mut b = [0u8; 4];
        let n = e.value.len().min(4);
        b[..n].copy_from_slice(&e.value[..n]);
        Some(u32::from_le_bytes(b))
    }

    /// Sets a value the device itself owns (a read-only object the drive updates).
    pub fn set_local(&mut self, index: u16, sub: u8, value: &[u8]) {
        if let Some(e) = self.entries.get_mut(&(index, sub)) {
            let n = e.value.len().min(value.len());
            e.value[..n].copy_from_slice(&value[..n]);
        }
    }

    /// Reads `index:sub` over the mailbox.
    pub fn read(&self, index: u16, sub: u8) -> Result<Vec<u8>, u32> {
        match self.get(index, sub) {
            Some(e) => Ok(e.value.clone()),
            None if self.has_object(index) => Err(abort::NO_SUBINDEX),
            None => Err(abort::NO_OBJECT),
        }
    }

    /// Writes `index:sub` over the mailbox in `preop` (PRE-OP) or not, with the checks of a
    /// PDO mapping (entries only while sub 0 is 0; sub 0 only with mappable entries that fit)
    /// and of an assignment (only the one mapping object of its direction).
    pub fn write(&mut self, index: u16, sub: u8, value: &[u8], preop: bool) -> Result<(), u32> {
        let e = match self.get(index, sub) {
            Some(e) => e.clone(),
            None if self.has_object(index) => return Err(abort::NO_SUBINDEX),
            None => return Err(abort::NO_OBJECT),
        };
        match e.access {
            Access::Ro => return Err(abort::READ_ONLY),
            Access::RwPreOp if !preop => return Err(abort::STATE),
            _ => {}
        }
        if e.fixed_size && value.len() != e.value.len() {
            return Err(abort::LENGTH);
        }
        let mut w = [0u8; 4];
        w[..value.len().min(4)].copy_from_slice(&value[..value.len().min(4)]);
        let v = u32::from_le_bytes(w);
        let is_map = index == o::RXPDO_MAPPING || index == o::TXPDO_MAPPING;
        let is_assign = index == o::SM2_ASSIGN || index == o::SM3_ASSIGN;
        if is_map && sub > 0 && self.number(index, 0) != Some(0) {
            return Err(abort::UNSUPPORTED);
        }
        if is_map && sub == 0 {
            if v > 8 {
                return Err(abort::RANGE);
            }
            let want = if index == o::RXPDO_MAPPING {
                Pdo::Rx
            } else {
                Pdo::Tx
            };
            let mut bits = 0usize;
            for s in 1..=v as u8 {
                let m = self.number(index, s).unwrap_or(0);
                let (obj, osub, len) = ((m >> 16) as u16, (m >> 8) as u8, (m & 0xFF) as usize);
                match self.get(obj, osub) {
                    Some(t) if t.pdo == want && t.value.len() * 8 == len => bits += len,
                    Some(_) | None if self.lenient_mapping => {
                        if let Some(slot) = self.entries.get_mut(&(index, 0)) {
                            slot.value = vec![s - 1];
                        }
                        return Ok(());
                    }
                    Some(_) | None => return Err(abort::NOT_MAPPABLE),
                }
            }
            if bits > MAX_PDO_BYTES * 8 {
                return Err(abort::PDO_TOO_LONG);
            }
        }
        if is_assign && sub > 0 {
            let own = if index == o::SM2_ASSIGN {
                o::RXPDO_MAPPING
            } else {
                o::TXPDO_MAPPING
            };
            if self.number(index, 0) != Some(0) {
                return Err(abort::UNSUPPORTED);
            }
            if v as u16 != own {
                return Err(abort::RANGE);
            }
        }
        if is_assign && sub == 0 && v > 1 {
            return Err(abort::RANGE);
        }
        if let Some(slot) = self.entries.get_mut(&(index, sub)) {
            slot.value = value.to_vec();
        }
        Ok(())
    }

    /// The mapped entries (index, sub, bits) of the PDO assigned to `assign` (0x1C12 or
    /// 0x1C13), in order; empty when nothing is assigned.
    pub fn assigned(&self, assign: u16) -> Vec<(u16, u8, u8)> {
        let mut out = Vec::new();
        for a in 1..=self.number(assign, 0).unwrap_or(0) as u8 {
            let Some(map) = self.number(assign, a) else {
                continue;
            };
            let map = map as u16;
            for s in 1..=self.number(map, 0).unwrap_or(0) as u8 {
                let m = self.number(map, s).unwrap_or(0);
                out.push(((m >> 16) as u16, (m >> 8) as u8, (m & 0xFF) as u8));
            }
        }
        out
    }
}
