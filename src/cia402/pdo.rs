//! Process data: the objects a drive exchanges every cycle, packed little-endian in the order of
//! its PDO mapping (the RxPDO the master writes, the TxPDO it reads).

use serde::{Deserialize, Serialize};

use super::objects;

/// One mapped object: index, sub-index and size in bits (8, 16 or 32).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub struct PdoEntry {
    /// Object index, e.g. 0x6040.
    pub index: u16,
    /// Sub-index.
    pub sub: u8,
    /// Size in bits.
    pub bits: u8,
}

impl PdoEntry {
    /// The value written to a PDO mapping object (0x1600.. / 0x1A00..): index, sub, bits.
    pub fn mapping_word(&self) -> u32 {
        (u32::from(self.index) << 16) | (u32::from(self.sub) << 8) | u32::from(self.bits)
    }
}

/// Errors of a mapping or of a buffer that does not fit it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PdoError {
    /// A mandatory object is not mapped.
    #[error("the {direction} PDO does not map {index:#06x} ({name})")]
    Missing {
        /// "rx" or "tx".
        direction: &'static str,
        /// The object.
        index: u16,
        /// What it is.
        name: &'static str,
    },
    /// An entry this module does not know or with the wrong size.
    #[error("the {direction} PDO maps {index:#06x}:{sub} with {bits} bits: {reason}")]
    Entry {
        /// "rx" or "tx".
        direction: &'static str,
        /// The object.
        index: u16,
        /// Sub-index.
        sub: u8,
        /// Its size.
        bits: u8,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The process image has another length than the mapping.
    #[error("{direction} process data is {got} bytes but the mapping needs {want}")]
    Length {
        /// "rx" or "tx".
        direction: &'static str,
        /// Bytes there.
        got: usize,
        /// Bytes needed.
        want: usize,
    },
}

/// What the master sends a drive in CSP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Outputs {
    /// 0x6040 controlword.
    pub controlword: u16,
    /// 0x607A target position (counts).
    pub target_position: i32,
    /// 0x60B1 velocity offset (counts/s).
    pub velocity_offset: i32,
    /// 0x60B2 torque offset (per mille of rated torque).
    pub torque_offset: i16,
    /// 0x6060 modes of operation (8 = CSP).
    pub mode: i8,
}

/// What a drive reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Inputs {
    /// 0x6041 statusword.
    pub statusword: u16,
    /// 0x6064 position actual (counts).
    pub position: i32,
    /// 0x606C velocity actual (counts/s).
    pub velocity: i32,
    /// 0x6077 torque actual (per mille of rated torque).
    pub torque: i16,
    /// 0x603F error code.
    pub error_code: u16,
    /// 0x6061 modes of operation display.
    pub mode_display: i8,
    /// 0x60FD digital inputs (bit 0 negative limit switch, bit 1 positive).
    pub digital_inputs: u32,
}

/// A drive's PDO mapping: the RxPDO and TxPDO entries in order.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PdoMapping {
    /// What the master writes (RxPDO, mapped into 0x1600).
    pub rx: Vec<PdoEntry>,
    /// What the master reads (TxPDO, mapped into 0x1A00).
    pub tx: Vec<PdoEntry>,
}

const RX_KNOWN: &[(u16, u8, &str)] = &[
    (objects::CONTROLWORD, 16, "controlword"),
    (objects::TARGET_POSITION, 32, "target position"),
    (objects::VELOCITY_OFFSET, 32, "velocity offset"),
    (objects::TORQUE_OFFSET, 16, "torque offset"),
    (objects::MODES_OF_OPERATION, 8, "modes of operation"),
];
const TX_KNOWN: &[(u16, u8, &str)] = &[
    (objects::STATUSWORD, 16, "statusword"),
    (objects::POSITION_ACTUAL, 32, "position actual"),
    (objects::VELOCITY_ACTUAL, 32, "velocity actual"),
    (objects::TORQUE_ACTUAL, 16, "torque actual"),
    (objects::ERROR_CODE, 16, "error code"),
    (objects::MODES_DISPLAY, 8, "modes of operation display"),
    (objects::DIGITAL_INPUTS, 32, "digital inputs"),
];

impl PdoMapping {
    /// The mapping the shipped drive description uses: everything CSP needs.
    pub fn csp_default() -> Self {
        let e = |index, bits| PdoEntry {
            index,
            sub: 0,
            bits,
        };
        Self {
            rx: RX_KNOWN.iter().map(|&(i, b, _)| e(i, b)).collect(),
            tx: TX_KNOWN.iter().map(|&(i, b, _)| e(i, b)).collect(),
        }
    }

    /// Checks every entry is known with its size, and the mandatory ones are there.
    pub fn validate(&self) -> Result<(), PdoError> {
        for (dir, entries, known, mandatory) in [
            ("rx", &self.rx, RX_KNOWN, &RX_KNOWN[..2]),
            ("tx", &self.tx, TX_KNOWN, &TX_KNOWN[..2]),
        ] {
            for e in entries.iter() {
                let bad = |reason| PdoError::Entry {
                    direction: dir,
                    index: e.index,
                    sub: e.sub,
                    bits: e.bits,
                    reason,
                };
                match known.iter().find(|k| k.0 == e.index) {
                    None => return Err(bad("not an object this backend exchanges")),
                    Some(k) if k.1 != e.bits => return Err(bad("wrong size for this object")),
                    _ if e.sub != 0 => return Err(bad("these objects have sub-index 0")),
                    _ => {}
                }
                if entries.iter().filter(|x| x.index == e.index).count() > 1 {
                    return Err(bad("mapped twice"));
                }
            }
            for &(index, _, name) in mandatory {
                if !entries.iter().any(|e| e.index == index) {
                    return Err(PdoError::Missing {
                        direction: dir,
                        index,
                        name,
                    });
                }
            }
        }
        Ok(())
    }

    /// Whether the TxPDO maps `index`.
    pub fn maps_tx(&self, index: u16) -> bool {
        self.tx.iter().any(|e| e.index == index)
    }

    /// Bytes of the RxPDO.
    pub fn rx_len(&self) -> usize {
        self.rx.iter().map(|e| usize::from(e.bits / 8)).sum()
    }

    /// Bytes of the TxPDO.
    pub fn tx_len(&self) -> usize {
        self.tx.iter().map(|e| usize::from(e.bits / 8)).sum()
    }

    /// Packs `o` into `buf` (the RxPDO image).
    pub fn pack_outputs(&self, o: &Outputs, buf: &mut [u8]) -> Result<(), PdoError> {
        check_len("rx", buf.len(), self.rx_len())?;
        let mut at = 0;
        for e in &self.rx {
            let v: u32 = match e.index {
                objects::CONTROLWORD => u32::from(o.controlword),
                objects::TARGET_POSITION => o.target_position as u32,
                objects::VELOCITY_OFFSET => o.velocity_offset as u32,
                objects::TORQUE_OFFSET => o.torque_offset as u16 as u32,
                _ => o.mode as u8 as u32,
            };
            let n = usize::from(e.bits / 8);
            buf[at..at + n].copy_from_slice(&v.to_le_bytes()[..n]);
            at += n;
        }
        Ok(())
    }

    /// Unpacks the RxPDO image (what a drive does).
    pub fn unpack_outputs(&self, buf: &[u8]) -> Result<Outputs, PdoError> {
        check_len("rx", buf.len(), self.rx_len())?;
        let mut o = Outputs::default();
        let mut at = 0;
        for e in &self.rx {
            let n = usize::from(e.bits / 8);
            let v = read_le(&buf[at..at + n]);
            at += n;
            match e.index {
                objects::CONTROLWORD => o.controlword = v as u16,
                objects::TARGET_POSITION => o.target_position = v as i32,
                objects::VELOCITY_OFFSET => o.velocity_offset = v as i32,
                objects::TORQUE_OFFSET => o.torque_offset = v as u16 as i16,
                _ => o.mode = v as u8 as i8,
            }
        }
        Ok(o)
    }

    /// Packs the TxPDO image (what a drive does).
    pub fn pack_inputs(&self, i: &Inputs, buf: &mut [u8]) -> Result<(), PdoError> {
        check_len("tx", buf.len(), self.tx_len())?;
        let mut at = 0;
        for e in &self.tx {
            let v: u32 = match e.index {
                objects::STATUSWORD => u32::from(i.statusword),
                objects::POSITION_ACTUAL => i.position as u32,
                objects::VELOCITY_ACTUAL => i.velocity as u32,
                objects::TORQUE_ACTUAL => i.torque as u16 as u32,
                objects::ERROR_CODE => u32::from(i.error_code),
                objects::MODES_DISPLAY => i.mode_display as u8 as u32,
                _ => i.digital_inputs,
            };
            let n = usize::from(e.bits / 8);
            buf[at..at + n].copy_from_slice(&v.to_le_bytes()[..n]);
            at += n;
        }
        Ok(())
    }

    /// Unpacks `buf` (the TxPDO image); objects not mapped read as zero.
    pub fn unpack_inputs(&self, buf: &[u8]) -> Result<Inputs, PdoError> {
        check_len("tx", buf.len(), self.tx_len())?;
        let mut i = Inputs::default();
        let mut at = 0;
        for e in &self.tx {
            let n = usize::from(e.bits / 8);
            let v = read_le(&buf[at..at + n]);
            at += n;
            match e.index {
                objects::STATUSWORD => i.statusword = v as u16,
                objects::POSITION_ACTUAL => i.position = v as i32,
                objects::VELOCITY_ACTUAL => i.velocity = v as i32,
                objects::TORQUE_ACTUAL => i.torque = v as u16 as i16,
                objects::ERROR_CODE => i.error_code = v as u16,
                objects::MODES_DISPLAY => i.mode_display = v as u8 as i8,
                _ => i.digital_inputs = v,
            }
        }
        Ok(i)
    }
}

fn check_len(direction: &'static str, got: usize, want: usize) -> Result<(), PdoError> {
    if got == want {
        Ok(())
    } else {
        Err(PdoError::Length {
            direction,
            got,
            want,
        })
    }
}

fn read_le(b: &[u8]) -> u32 {
    let mut w = [0u8; 4];
    w[..b.len()].copy_from_slice(b);
    u32::from_le_bytes(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_is_little_endian_in_mapping_order() {
        let m = PdoMapping::csp_default();
        m.validate().unwrap();
        assert_eq!(m.rx_len(), 2 + 4 + 4 + 2 + 1);
        assert_eq!(m.tx_len(), 2 + 4 + 4 + 2 + 2 + 1 + 4);
        let o = Outputs {
            controlword: 0x000F,
            target_position: -2,
            velocity_offset: 0x0102_0304,
            torque_offset: -1000,
            mode: 8,
        };
        let mut buf = vec![0; m.rx_len()];
        m.pack_outputs(&o, &mut buf).unwrap();
        // -1000 = 0xFC18 as i16; -2 = 0xFFFF_FFFE as i32.
        assert_eq!(
            buf,
            [0x0F, 0, 0xFE, 0xFF, 0xFF, 0xFF, 4, 3, 2, 1, 0x18, 0xFC, 8]
        );
        assert_eq!(m.unpack_outputs(&buf).unwrap(), o);
        let i = Inputs {
            statusword: 0x1237,
            position: i32::MIN,
            velocity: -5,
            torque: 250,
            error_code: 0x8611,
            mode_display: 8,
            digital_inputs: 2,
        };
        let mut buf = vec![0; m.tx_len()];
        m.pack_inputs(&i, &mut buf).unwrap();
        assert_eq!(m.unpack_inputs(&buf).unwrap(), i);
        assert_eq!(&buf[..2], &[0x37, 0x12]);
    }

    #[test]
    fn bad_mappings_name_the_object() {
        let mut m = PdoMapping::csp_default();
        m.tx.retain(|e| e.index != objects::POSITION_ACTUAL);
        assert!(m.validate().unwrap_err().to_string().contains("0x6064"));
        let mut m = PdoMapping::csp_default();
        m.rx[1].bits = 16;
        assert!(m.validate().unwrap_err().to_string().contains("0x607a"));
        let m = PdoMapping::csp_default();
        let e = m.unpack_inputs(&[0; 3]).unwrap_err();
        assert!(matches!(e, PdoError::Length { got: 3, .. }), "{e}");
        assert_eq!(
            PdoEntry {
                index: 0x607A,
                sub: 0,
                bits: 32
            }
            .mapping_word(),
            0x607A_0020
        );
    }
}
