//! What a failed bring-up step says: the SubDevices that refused a state with their AL status
//! codes, and, when a drive refuses a PDO mapping, which mapped object it refuses and why.
//! ethercrab's own errors at these points are a bare timeout or the abort of the mapping's
//! count; a rig's first day needs the drive and the object.

use ethercrab::{Command, MainDevice, SubDeviceRef};

use crate::backend::drives::{DriveDescription, SdoWrite};
use crate::cia402::{objects, PdoMapping};
use crate::platform::AXES;

/// The AL status codes of ETG.1000.6 Table 11 a drive is likely to give.
pub fn al_code_meaning(code: u16) -> &'static str {
    match code {
        0x0000 => "no error",
        0x0001 => "unspecified error",
        0x0011 => "invalid requested state change",
        0x0012 => "unknown requested state",
        0x0013 => "bootstrap not supported",
        0x0014 => "no valid firmware",
        0x0016 => "invalid mailbox configuration",
        0x0017 => "invalid sync manager configuration",
        0x0018 => "no valid inputs available",
        0x0019 => "no valid outputs",
        0x001A => "synchronization error",
        0x001B => "sync manager watchdog",
        0x001D => "invalid output configuration",
        0x001E => "invalid input configuration",
        0x001F => "invalid watchdog configuration",
        0x0021 => "slave needs INIT",
        0x0022 => "slave needs PRE-OP",
        0x0023 => "slave needs SAFE-OP",
        0x0024 => "invalid input mapping",
        0x0025 => "invalid output mapping",
        0x0026 => "inconsistent settings",
        0x002C => "fatal sync error",
        0x0030 => "invalid DC SYNC configuration",
        0x0035 => "invalid sync cycle time",
        0x0036 => "invalid SYNC0 cycle time",
        _ => "see ETG.1000.6 Table 11",
    }
}

fn state_name(s: u16) -> String {
    match s & 0x0F {
        1 => "INIT".into(),
        2 => "PRE-OP".into(),
        3 => "BOOT".into(),
        4 => "SAFE-OP".into(),
        8 => "OP".into(),
        n => format!("state {n}"),
    }
}

/// Each drive's AL state, and for those with the error flag set, the AL status code: the
/// sentence a refused transition ends with.
pub async fn al_report(
    md: &MainDevice<'static>,
    d: &DriveDescription,
    addresses: &[u16],
) -> String {
    let mut refused = Vec::new();
    let mut states = Vec::new();
    for i in 0..AXES {
        let e = d.axis(i);
        let Some(&addr) = addresses.get(e.bus_position) else {
            continue;
        };
        let status = Command::fprd(addr, 0x0130).receive::<u16>(md).await;
        let code = Command::fprd(addr, 0x0134).receive::<u16>(md).await;
        match (status, code) {
            (Ok(s), Ok(c)) if s & 0x10 != 0 => refused.push(format!(
                "slider {} (bus position {}) refused it and stays in {}: AL status code {c:#06x} ({})",
                e.slider,
                e.bus_position,
                state_name(s),
                al_code_meaning(c)
            )),
            (Ok(s), _) => states.push(format!("slider {} {}", e.slider, state_name(s))),
            (Err(err), _) => states.push(format!("slider {} unreadable ({err})", e.slider)),
        }
    }
    if refused.is_empty() {
        format!("no drive reports an AL error ({})", states.join(", "))
    } else {
        refused.join("; ")
    }
}

/// After a drive aborted `write` of a PDO mapping's entry count: reads each entry back and
/// names the mapped objects the drive does not have (their own read's abort).
pub async fn mapping_refusal(
    sd: &SubDeviceRef<'_, impl std::ops::Deref<Target = ethercrab::SubDevice>>,
    write: &SdoWrite,
) -> String {
    let mapping =
        (0x1600..0x1800).contains(&write.index) || (0x1A00..0x1C00).contains(&write.index);
    if write.sub != 0 || !mapping {
        return String::new();
    }
    let count = write.value.first().copied().unwrap_or(0);
    let mut named = Vec::new();
    for k in 1..=count {
        let entry = match sd.sdo_read::<u32>(write.index, k).await {
            Ok(v) => v,
            Err(e) => {
                named.push(format!("{:#06x}:{k} unreadable ({e})", write.index));
                continue;
            }
        };
        let (index, sub, bits) = ((entry >> 16) as u16, (entry >> 8) as u8, entry as u8);
        // Read the mapped object itself: a drive that lacks it says so with its abort.
        let probe = match bits {
            8 => sd.sdo_read::<u8>(index, sub).await.map(|_| ()),
            16 => sd.sdo_read::<u16>(index, sub).await.map(|_| ()),
            _ => sd.sdo_read::<u32>(index, sub).await.map(|_| ()),
        };
        if let Err(e) = probe {
            named.push(format!(
                "entry {k} maps {index:#06x}:{sub} ({bits} bits), which the drive refuses: {e}"
            ));
        }
    }
    if named.is_empty() {
        String::new()
    } else {
        format!(
            "; read back: {} (remove it from [pdo] in the drive description, or map what the drive has)",
            named.join("; ")
        )
    }
}

/// Reads the PDO mapping back after it was written and compares it with `mapping`: the
/// first entry the drive did not take is named.
pub async fn verify_mapping(
    sd: &SubDeviceRef<'_, impl std::ops::Deref<Target = ethercrab::SubDevice>>,
    mapping: &PdoMapping,
) -> Result<(), String> {
    for (map, entries) in [
        (objects::RXPDO_MAPPING, &mapping.rx),
        (objects::TXPDO_MAPPING, &mapping.tx),
    ] {
        let n = sd
            .sdo_read::<u8>(map, 0)
            .await
            .map_err(|e| format!("reading the mapping back, {map:#06x}:0: {e}"))?;
        for (k, want) in entries.iter().enumerate() {
            let sub = k as u8 + 1;
            let got = if sub <= n {
                Some(
                    sd.sdo_read::<u32>(map, sub)
                        .await
                        .map_err(|e| format!("reading the mapping back, {map:#06x}:{sub}: {e}"))?,
                )
            } else {
                None
            };
            if got != Some(want.mapping_word()) {
                return Err(format!(
                    "the drive did not take the PDO mapping: {map:#06x} reads back {n} entries \
                     where {} were written, and entry {sub} ({:#06x}:{}, {} bits) is {}; check \
                     that the drive has that object and can map it, or remove it from [pdo]",
                    entries.len(),
                    want.index,
                    want.sub,
                    want.bits,
                    got.map_or("missing".to_string(), |g| format!("{g:#010x}"))
                ));
            }
        }
        if usize::from(n) != entries.len() {
            return Err(format!(
                "the drive did not take the PDO mapping: {map:#06x} reads back {n} entries where {} were written",
                entries.len()
            ));
        }
    }
    Ok(())
}
