//! The SubDevice emulator byte by byte, against the layouts of ETG.1000.4 (datagrams and the
//! working counter), ETG.1000.6 (AL status codes, the SII interface) and CiA 301 (SDO
//! transfers and abort codes), independently of any master.

use sp120::backend::drives::DriveDescription;
use sp120::ecat_sim::coe::SdoServer;
use sp120::ecat_sim::od::{abort, Identity, ObjectDictionary};
use sp120::ecat_sim::{Chain, InputLatch};
use sp120::platform::Platform;

fn chain(digital_inputs: bool) -> Chain {
    let c = sp120::config::Config::shipped().unwrap();
    let p = Platform::shipped(&c.platform).unwrap();
    let d = DriveDescription::shipped().unwrap();
    let c = sp120::backend::ethercat::sim::sp120_chain(
        &p,
        &d,
        &p.cockpit.home,
        InputLatch::SameFrame,
        |_, e| e.digital_inputs = digital_inputs,
    )
    .unwrap();
    std::sync::Arc::try_unwrap(c)
        .ok()
        .unwrap()
        .into_inner()
        .unwrap()
}

/// An Ethernet frame of datagrams (command, ADP, ADO, data), from 10:10:10:10:10:10.
fn frame(datagrams: &[(u8, u16, u16, Vec<u8>)]) -> Vec<u8> {
    let mut f = vec![0xFF; 6];
    f.extend_from_slice(&[0x10; 6]);
    f.extend_from_slice(&[0x88, 0xA4, 0, 0]);
    for (k, (cmd, adp, ado, data)) in datagrams.iter().enumerate() {
        f.extend_from_slice(&[*cmd, k as u8]);
        f.extend_from_slice(&adp.to_le_bytes());
        f.extend_from_slice(&ado.to_le_bytes());
        let more = if k + 1 < datagrams.len() { 0x8000 } else { 0 };
        f.extend_from_slice(&((data.len() as u16) | more).to_le_bytes());
        f.extend_from_slice(&[0, 0]);
        f.extend_from_slice(data);
        f.extend_from_slice(&[0, 0]);
    }
    let len = (f.len() - 16) as u16 | 0x1000;
    f[14..16].copy_from_slice(&len.to_le_bytes());
    f
}

/// The datagrams of a returned frame: (ADP, data, working counter).
fn replies(f: &[u8]) -> Vec<(u16, Vec<u8>, u16)> {
    let mut out = Vec::new();
    let mut at = 16;
    loop {
        let adp = u16::from_le_bytes([f[at + 2], f[at + 3]]);
        let flags = u16::from_le_bytes([f[at + 6], f[at + 7]]);
        let n = usize::from(flags & 0x7FF);
        let data = f[at + 10..at + 10 + n].to_vec();
        let wkc = u16::from_le_bytes([f[at + 10 + n], f[at + 11 + n]]);
        out.push((adp, data, wkc));
        at += 12 + n;
        if flags & 0x8000 == 0 {
            return out;
        }
    }
}

fn exchange(c: &mut Chain, datagrams: &[(u8, u16, u16, Vec<u8>)]) -> Vec<(u16, Vec<u8>, u16)> {
    let mut f = frame(datagrams);
    assert!(c.process(&mut f));
    // The first SubDevice sets the locally administered bit of the source MAC.
    assert_eq!(f[6], 0x12);
    replies(&f)
}

const APWR: u8 = 2;
const FPRD: u8 = 4;
const FPWR: u8 = 5;
const BRD: u8 = 7;
const FRMW: u8 = 14;

/// Station addresses 0x1000.. by position, as a master assigns them.
fn addressed() -> Chain {
    let mut c = chain(true);
    for i in 0..6u16 {
        exchange(
            &mut c,
            &[(
                APWR,
                0u16.wrapping_sub(i),
                0x0010,
                (0x1000 + i).to_le_bytes().to_vec(),
            )],
        );
    }
    c
}

#[test]
fn broadcast_reads_count_every_subdevice_and_auto_increment_addresses_one() {
    let mut c = chain(true);
    let r = exchange(&mut c, &[(BRD, 0, 0x0000, vec![0])]);
    // Six ESCs answer: the count ethercrab takes from the working counter.
    assert_eq!(r[0].2, 6);
    // Position 2 (ADP -2) takes the write, and every SubDevice increments ADP on the way.
    let r = exchange(&mut c, &[(APWR, 0xFFFE, 0x0010, vec![0x34, 0x12])]);
    assert_eq!(r[0].2, 1);
    assert_eq!(r[0].0, 0xFFFEu16.wrapping_add(6));
    let r = exchange(
        &mut c,
        &[
            (FPRD, 0x1234, 0x0010, vec![0, 0]),
            (FPRD, 0x9999, 0x0010, vec![0, 0]),
        ],
    );
    assert_eq!((r[0].1.clone(), r[0].2), (vec![0x34, 0x12], 1));
    // Nobody has 0x9999.
    assert_eq!(r[1].2, 0);
}

#[test]
fn frmw_distributes_the_reference_clock_and_counts_reader_and_writers() {
    let mut c = addressed();
    let r = exchange(&mut c, &[(FRMW, 0x1000, 0x0910, vec![0; 8])]);
    assert_eq!(r[0].2, 6, "one read and five writes");
    let t = u64::from_le_bytes(r[0].1.clone().try_into().unwrap());
    let r = exchange(&mut c, &[(FPRD, 0x1000, 0x0910, vec![0; 8])]);
    let later = u64::from_le_bytes(r[0].1.clone().try_into().unwrap());
    // The system time runs in nanoseconds.
    assert!(later > t && later - t < 1_000_000_000, "{t} {later}");
}

#[test]
fn a_state_change_that_skips_a_state_is_refused_with_al_status_code_0x0011() {
    let mut c = addressed();
    // INIT -> OP.
    exchange(&mut c, &[(FPWR, 0x1002, 0x0120, vec![0x08, 0])]);
    let r = exchange(
        &mut c,
        &[
            (FPRD, 0x1002, 0x0130, vec![0; 2]),
            (FPRD, 0x1002, 0x0134, vec![0; 2]),
        ],
    );
    assert_eq!(r[0].1, vec![0x11, 0], "INIT with the error flag");
    assert_eq!(r[1].1, vec![0x11, 0]);
    // Without the error acknowledged, a valid request is ignored; with it, taken.
    exchange(&mut c, &[(FPWR, 0x1002, 0x0120, vec![0x02, 0])]);
    assert_eq!(c.device(2).unwrap().al_status(), (1, true, 0x0011));
    // PRE-OP needs the mailbox sync managers: none are configured, so 0x0016.
    exchange(&mut c, &[(FPWR, 0x1002, 0x0120, vec![0x12, 0])]);
    assert_eq!(c.device(2).unwrap().al_status(), (1, true, 0x0016));
}

#[test]
fn the_sii_interface_reads_the_identity_words() {
    let mut c = addressed();
    // Read command (bit 8) at word 0x0008, then the 8 data bytes.
    exchange(
        &mut c,
        &[(FPWR, 0x1003, 0x0502, vec![0x00, 0x01, 0x08, 0, 0, 0])],
    );
    let r = exchange(
        &mut c,
        &[
            (FPRD, 0x1003, 0x0502, vec![0; 2]),
            (FPRD, 0x1003, 0x0508, vec![0; 8]),
        ],
    );
    // Not busy, 8-byte reads.
    assert_eq!(r[0].1, vec![0x40, 0x00]);
    let vendor = u32::from_le_bytes(r[1].1[0..4].try_into().unwrap());
    let product = u32::from_le_bytes(r[1].1[4..8].try_into().unwrap());
    assert_eq!((vendor, product), (0x5350_3132, 0x402));
    // The header's CRC-8 (x^8 + x^2 + x + 1, initial 0xFF, ETG.1000.6 5.4) in word 7, against
    // the `crc` crate's implementation of the same algorithm.
    const ECAT: crc::Algorithm<u8> = crc::Algorithm {
        width: 8,
        poly: 0x07,
        init: 0xFF,
        refin: false,
        refout: false,
        xorout: 0x00,
        check: 0xFB,
        residue: 0x00,
    };
    let reference = crc::Crc::<u8>::new(&ECAT);
    let mut header = Vec::new();
    for w in (0..8u16).step_by(4) {
        exchange(
            &mut c,
            &[(FPWR, 0x1003, 0x0502, vec![0x00, 0x01, w as u8, 0, 0, 0])],
        );
        header.extend(
            exchange(&mut c, &[(FPRD, 0x1003, 0x0508, vec![0; 8])])[0]
                .1
                .clone(),
        );
    }
    assert_eq!(
        header[14],
        reference.checksum(&header[..14]),
        "{header:02x?}"
    );
    assert_eq!(
        sp120::ecat_sim::sii::header_crc(b"123456789"),
        reference.checksum(b"123456789")
    );
}

/// A CoE mailbox around `sdo` with counter 1.
fn mailbox(sdo: &[u8]) -> Vec<u8> {
    let mut m = ((2 + sdo.len()) as u16).to_le_bytes().to_vec();
    m.extend_from_slice(&[0, 0, 0, 0x13, 0x00, 0x20]);
    m.extend_from_slice(sdo);
    m.resize(128, 0);
    m
}

fn od() -> ObjectDictionary {
    ObjectDictionary::cia402_drive(
        Identity {
            vendor_id: 1,
            product_id: 2,
            revision: 3,
            serial: 4,
        },
        "a drive with a long name",
        false,
    )
}

#[test]
fn sdo_expedited_normal_and_segmented_transfers_follow_cia_301() {
    let mut od = od();
    let mut s = SdoServer::default();
    // Expedited download of 0x6065 (u32): 0x23, answered 0x60.
    let r = s
        .serve(
            &mailbox(&[0x23, 0x65, 0x60, 0, 0x10, 0x27, 0, 0]),
            128,
            &mut od,
            true,
        )
        .unwrap();
    assert_eq!(&r[6..12], &[0x00, 0x30, 0x60, 0x65, 0x60, 0x00]);
    assert_eq!(od.number(0x6065, 0), Some(10_000));
    // Expedited upload of 0x1018:1 (u32): 0x43 and the value.
    let r = s
        .serve(
            &mailbox(&[0x40, 0x18, 0x10, 1, 0, 0, 0, 0]),
            128,
            &mut od,
            true,
        )
        .unwrap();
    assert_eq!(&r[8..16], &[0x43, 0x18, 0x10, 1, 1, 0, 0, 0]);
    // Normal upload of 0x1008 (24 bytes, more than 4): 0x41, the size, the string.
    let r = s
        .serve(
            &mailbox(&[0x40, 0x08, 0x10, 0, 0, 0, 0, 0]),
            128,
            &mut od,
            true,
        )
        .unwrap();
    assert_eq!(r[8], 0x41);
    assert_eq!(u32::from_le_bytes(r[12..16].try_into().unwrap()), 24);
    assert_eq!(&r[16..40], b"a drive with a long name");
    // Segmented upload through a 26-byte mailbox: 10 bytes in the initiate answer, then
    // segments of 17 with toggle 0, 1 ... the last flagged.
    let r = s
        .serve(
            &mailbox(&[0x40, 0x08, 0x10, 0, 0, 0, 0, 0]),
            26,
            &mut od,
            true,
        )
        .unwrap();
    let mut got = r[16..26].to_vec();
    let seg = s
        .serve(&mailbox(&[0x60, 0, 0, 0, 0, 0, 0, 0]), 26, &mut od, true)
        .unwrap();
    assert_eq!(seg[8] & 0x11, 0x01, "toggle 0, last");
    let n = usize::from(u16::from_le_bytes([seg[0], seg[1]])) - 3;
    got.extend_from_slice(&seg[9..9 + n.min(14)]);
    assert_eq!(&got, b"a drive with a long name");
    // A segment with the wrong toggle is aborted with 0x05030000.
    s.serve(
        &mailbox(&[0x40, 0x08, 0x10, 0, 0, 0, 0, 0]),
        26,
        &mut od,
        true,
    );
    let bad = s
        .serve(&mailbox(&[0x70, 0, 0, 0, 0, 0, 0, 0]), 26, &mut od, true)
        .unwrap();
    assert_eq!(bad[8], 0x80);
    assert_eq!(
        u32::from_le_bytes(bad[12..16].try_into().unwrap()),
        abort::TOGGLE
    );
    // Segmented download of 0x6065: an initiate with the size and no data, one segment of 4
    // bytes (3 of its 7 unused, last), answered 0x20.
    let r = s
        .serve(
            &mailbox(&[0x21, 0x65, 0x60, 0, 4, 0, 0, 0]),
            128,
            &mut od,
            true,
        )
        .unwrap();
    assert_eq!(r[8], 0x60);
    let r = s
        .serve(
            &mailbox(&[0x07, 0x20, 0x4E, 0, 0, 0, 0, 0]),
            128,
            &mut od,
            true,
        )
        .unwrap();
    assert_eq!(r[8], 0x20);
    assert_eq!(od.number(0x6065, 0), Some(20_000));
}

#[test]
fn refused_accesses_carry_their_cia_301_abort_codes() {
    let mut od = od();
    let mut s = SdoServer::default();
    let code = |r: Vec<u8>| {
        assert_eq!(r[8], 0x80, "an abort");
        u32::from_le_bytes(r[12..16].try_into().unwrap())
    };
    let mut ask = |sdo: &[u8], preop: bool| s.serve(&mailbox(sdo), 128, &mut od, preop).unwrap();
    assert_eq!(
        code(ask(&[0x40, 0x34, 0x12, 0, 0, 0, 0, 0], true)),
        abort::NO_OBJECT
    );
    assert_eq!(
        code(ask(&[0x40, 0x18, 0x10, 9, 0, 0, 0, 0], true)),
        abort::NO_SUBINDEX
    );
    assert_eq!(
        code(ask(&[0x23, 0x00, 0x10, 0, 1, 0, 0, 0], true)),
        abort::READ_ONLY
    );
    assert_eq!(
        code(ask(&[0x2F, 0x65, 0x60, 0, 1, 0, 0, 0], true)),
        abort::LENGTH
    );
    // The mapping: entries only while sub 0 is 0, only in PRE-OP, only mappable objects.
    assert_eq!(
        code(ask(&[0x23, 0x00, 0x1A, 1, 0x20, 0, 0x64, 0x60], true)),
        abort::UNSUPPORTED
    );
    assert_eq!(
        code(ask(&[0x2F, 0x00, 0x1A, 0, 0, 0, 0, 0], false)),
        abort::STATE
    );
    ask(&[0x2F, 0x00, 0x1A, 0, 0, 0, 0, 0], true);
    // 0x60FD:0, 32 bits: this drive has no digital inputs.
    ask(&[0x23, 0x00, 0x1A, 1, 0x20, 0, 0xFD, 0x60], true);
    assert_eq!(
        code(ask(&[0x2F, 0x00, 0x1A, 0, 1, 0, 0, 0], true)),
        abort::NOT_MAPPABLE
    );
    // 0x6040 (an RxPDO object) in the TxPDO is not mappable either.
    ask(&[0x23, 0x00, 0x1A, 1, 0x10, 0, 0x40, 0x60], true);
    assert_eq!(
        code(ask(&[0x2F, 0x00, 0x1A, 0, 1, 0, 0, 0], true)),
        abort::NOT_MAPPABLE
    );
    ask(&[0x23, 0x00, 0x1A, 1, 0x10, 0, 0x41, 0x60], true);
    assert_eq!(ask(&[0x2F, 0x00, 0x1A, 0, 1, 0, 0, 0], true)[8], 0x60);
    assert_eq!(od.assigned(0x1C13), vec![(0x6041, 0, 16)]);
}
