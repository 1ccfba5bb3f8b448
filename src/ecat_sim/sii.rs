//! The SII EEPROM image of an emulated SubDevice (ETG.1000.6 5.4, ETG.2010): the fixed header
//! words (identity, mailbox offsets, sizes and protocols) and the categories a master reads:
//! Strings, General, FMMU, SyncManager, TxPDO and RxPDO.

use super::od::Identity;

/// Word addresses of the fixed header.
pub mod word {
    /// Configured station alias.
    pub const ALIAS: usize = 0x04;
    /// The header's CRC (low byte).
    pub const CHECKSUM: usize = 0x07;
    /// Vendor id (two words).
    pub const VENDOR: usize = 0x08;
    /// Standard receive mailbox offset (master to SubDevice, SM0).
    pub const RX_MAILBOX_OFFSET: usize = 0x18;
    /// Standard receive mailbox size.
    pub const RX_MAILBOX_SIZE: usize = 0x19;
    /// Standard send mailbox offset (SM1).
    pub const TX_MAILBOX_OFFSET: usize = 0x1A;
    /// Standard send mailbox size.
    pub const TX_MAILBOX_SIZE: usize = 0x1B;
    /// Mailbox protocols (bit 2 CoE).
    pub const PROTOCOLS: usize = 0x1C;
    /// EEPROM size (kbit - 1).
    pub const SIZE: usize = 0x3E;
    /// Version.
    pub const VERSION: usize = 0x3F;
    /// The first category.
    pub const CATEGORIES: usize = 0x40;
}

/// Category types.
pub mod category {
    /// Strings.
    pub const STRINGS: u16 = 10;
    /// General.
    pub const GENERAL: u16 = 30;
    /// FMMU usage.
    pub const FMMU: u16 = 40;
    /// Sync managers.
    pub const SYNC_MANAGER: u16 = 41;
    /// TxPDOs (SubDevice to master).
    pub const TXPDO: u16 = 50;
    /// RxPDOs.
    pub const RXPDO: u16 = 51;
    /// End of the list.
    pub const END: u16 = 0xFFFF;
}

/// One sync manager of the SII's SyncManager category.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SmEntry {
    /// Physical start address.
    pub start: u16,
    /// Default length.
    pub length: u16,
    /// Control byte (mode, direction, interrupts, watchdog).
    pub control: u8,
    /// 1 mailbox out, 2 mailbox in, 3 process data out, 4 process data in.
    pub kind: u8,
}

/// The layout of the emulated drives' memory: mailboxes and process data buffers.
pub const SM: [SmEntry; 4] = [
    SmEntry {
        start: 0x1000,
        length: 128,
        control: 0x26,
        kind: 1,
    },
    SmEntry {
        start: 0x1080,
        length: 128,
        control: 0x22,
        kind: 2,
    },
    SmEntry {
        start: 0x1100,
        length: 0,
        control: 0x64,
        kind: 3,
    },
    SmEntry {
        start: 0x1180,
        length: 0,
        control: 0x20,
        kind: 4,
    },
];

/// A PDO for the TxPDO / RxPDO categories: index, sync manager, entries (index, sub, bits).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SiiPdo {
    /// The PDO (0x1600, 0x1A00).
    pub index: u16,
    /// The sync manager it is assigned to.
    pub sm: u8,
    /// Entries.
    pub entries: Vec<(u16, u8, u8)>,
}

/// What the image describes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SiiContents {
    /// Identity.
    pub identity: Identity,
    /// Station alias.
    pub alias: u16,
    /// The device name (General's order index, what masters list) and a longer description.
    pub name: String,
    /// Description (General's name index).
    pub description: String,
    /// CoE advertised.
    pub coe: bool,
    /// The TxPDOs and RxPDOs.
    pub tx: Vec<SiiPdo>,
    /// See `tx`.
    pub rx: Vec<SiiPdo>,
}

/// CRC-8 of the first 14 bytes (polynomial x^8 + x^2 + x + 1, initial 0xFF), ETG.1000.6 5.4.
pub fn header_crc(bytes: &[u8]) -> u8 {
    let mut crc = 0xFFu8;
    for &b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x07
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// The image, in words.
pub fn image(c: &SiiContents) -> Vec<u16> {
    let mut w = vec![0u16; word::CATEGORIES];
    w[word::ALIAS] = c.alias;
    let id = &c.identity;
    for (k, v) in [id.vendor_id, id.product_id, id.revision, id.serial]
        .into_iter()
        .enumerate()
    {
        w[word::VENDOR + 2 * k] = v as u16;
        w[word::VENDOR + 2 * k + 1] = (v >> 16) as u16;
    }
    if c.coe {
        w[word::RX_MAILBOX_OFFSET] = SM[0].start;
        w[word::RX_MAILBOX_SIZE] = SM[0].length;
        w[word::TX_MAILBOX_OFFSET] = SM[1].start;
        w[word::TX_MAILBOX_SIZE] = SM[1].length;
        w[word::PROTOCOLS] = 0x0004;
    }
    w[word::SIZE] = 0x000F; // 16 kbit
    w[word::VERSION] = 1;
    let header: Vec<u8> = w[..7].iter().flat_map(|x| x.to_le_bytes()).collect();
    w[word::CHECKSUM] = u16::from(header_crc(&header));

    let mut push = |kind: u16, bytes: Vec<u8>| {
        let mut bytes = bytes;
        if bytes.len() % 2 == 1 {
            bytes.push(0);
        }
        w.push(kind);
        w.push((bytes.len() / 2) as u16);
        w.extend(bytes.chunks(2).map(|p| u16::from_le_bytes([p[0], p[1]])));
    };
    // Strings: 1 the name, 2 the description.
    let mut strings = vec![2u8];
    for s in [&c.name, &c.description] {
        let b = s.as_bytes();
        strings.push(b.len().min(255) as u8);
        strings.extend_from_slice(&b[..b.len().min(255)]);
    }
    push(category::STRINGS, strings);
    // General, 32 bytes: group, image, order (1), name (2), reserved, CoE details (SDO, PDO
    // assign, PDO config), FoE, EoE, SoE, DS402 channels, SysmanClass, flags, current, ...
    let mut general = vec![0u8; 32];
    general[2] = 1;
    general[3] = 2;
    general[5] = if c.coe { 0x0D } else { 0 };
    general[14] = 0x11; // ports 0 and 1: MII
    push(category::GENERAL, general);
    // FMMU: outputs, inputs, mailbox status.
    push(category::FMMU, vec![0x01, 0x02, 0x03, 0xFF]);
    // Sync managers: start, length, control, status, enable, type.
    let mut sms = Vec::new();
    for sm in &SM {
        sms.extend_from_slice(&sm.start.to_le_bytes());
        sms.extend_from_slice(&sm.length.to_le_bytes());
        sms.extend_from_slice(&[sm.control, 0, 0x01, sm.kind]);
    }
    push(category::SYNC_MANAGER, sms);
    for (kind, pdos) in [(category::TXPDO, &c.tx), (category::RXPDO, &c.rx)] {
        let mut b = Vec::new();
        for p in pdos {
            b.extend_from_slice(&p.index.to_le_bytes());
            b.extend_from_slice(&[p.entries.len() as u8, p.sm, 0, 0, 0, 0]);
            for &(index, sub, bits) in &p.entries {
                b.extend_from_slice(&index.to_le_bytes());
                b.extend_from_slice(&[sub, 0, 0, bits, 0, 0]);
            }
        }
        push(kind, b);
    }
    w.push(category::END);
    w.push(0);
    w
}
