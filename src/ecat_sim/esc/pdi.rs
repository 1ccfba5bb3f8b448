//! Process data of an emulated SubDevice: logical datagrams through its FMMUs, and the drive
//! cycle that runs when its outputs arrive.

use std::time::Instant;

use super::al::state;
use super::{overlap, rd16, rd32, reg, Esc, InputLatch};
use crate::cia402::{objects, Inputs, PdoMapping};
use crate::ecat_sim::frame::{Access, Datagram};
use crate::ecat_sim::sii::SM;

impl Esc {
    pub(super) fn write_inputs(&mut self, mapping: &PdoMapping, inputs: &Inputs) {
        let s = usize::from(SM[3].start);
        let n = mapping.tx_len();
        let mut buf = vec![0u8; n];
        if mapping.pack_inputs(inputs, &mut buf).is_ok() {
            self.mem[s..s + n].copy_from_slice(&buf);
        }
        for (index, v) in [
            (objects::STATUSWORD, u32::from(inputs.statusword)),
            (objects::POSITION_ACTUAL, inputs.position as u32),
            (objects::VELOCITY_ACTUAL, inputs.velocity as u32),
            (objects::TORQUE_ACTUAL, u32::from(inputs.torque as u16)),
            (objects::ERROR_CODE, u32::from(inputs.error_code)),
            (objects::MODES_DISPLAY, u32::from(inputs.mode_display as u8)),
            (objects::DIGITAL_INPUTS, inputs.digital_inputs),
        ] {
            self.od.set_local(index, 0, &v.to_le_bytes());
        }
    }

    /// The drive's period: the SYNC0 cycle when it runs on it, else 0x60C2.
    pub(super) fn period_s(&self) -> f64 {
        let cycle = rd32(&self.mem, reg::DC_SYNC0_CYCLE);
        if self.mem[usize::from(reg::DC_ACTIVATION)] & 0x03 == 0x03 && cycle > 0 {
            return f64::from(cycle) * 1e-9;
        }
        let v = self
            .od
            .number(objects::INTERPOLATION_PERIOD, 1)
            .unwrap_or(1);
        let e = self
            .od
            .number(objects::INTERPOLATION_PERIOD, 2)
            .unwrap_or(0xFD) as u8 as i8;
        f64::from(v) * 10f64.powi(i32::from(e))
    }

    /// One drive cycle on the outputs in SM2 (or, outside OP, on `controlword` alone with the
    /// target where the axis is).
    pub(super) fn step(&mut self, controlword: Option<u16>) {
        let Some(mapping) = self.mapping.clone() else {
            return;
        };
        let s = usize::from(SM[2].start);
        let mut outputs = self.mem[s..s + mapping.rx_len()].to_vec();
        if let Some(cw) = controlword {
            let mut o = mapping.unpack_outputs(&outputs).unwrap_or_default();
            o.controlword = cw;
            o.target_position = self.drive.inputs().position;
            if mapping.pack_outputs(&o, &mut outputs).is_err() {
                return;
            }
        }
        let mut inputs = vec![0u8; mapping.tx_len()];
        let period = self.period_s();
        if let Ok(true) = self.drive.exchange(&mapping, &outputs, &mut inputs, period) {
            let i = self.drive.inputs();
            self.write_inputs(&mapping, &i);
        }
        self.cycles += 1;
    }

    /// A logical datagram through the FMMUs: the drive runs when its outputs have arrived,
    /// and the inputs go out after that or before, as [`InputLatch`] says.
    pub(super) fn logical(&mut self, d: &mut Datagram<'_>, access: Access) -> u16 {
        if self.faults.ignore_process_data || self.state < state::SAFE_OP {
            return 0;
        }
        let (mut read, mut wrote) = (false, false);
        let n = d.data.len() as u32;
        let passes = match self.latch {
            InputLatch::SameFrame => [Access::Write, Access::Read],
            InputLatch::PreviousCycle => [Access::Read, Access::Write],
        };
        for pass in passes {
            let mut outputs_complete = false;
            for f in 0..16u16 {
                let a = reg::FMMU + 16 * f;
                let m = &self.mem;
                if m[usize::from(a + 12)] & 1 == 0 {
                    continue;
                }
                let (log, len, phys, kind) = (
                    rd32(m, a),
                    u32::from(rd16(m, a + 4)),
                    rd16(m, a + 8),
                    m[usize::from(a + 11)],
                );
                let Some((s, l)) = overlap(d.logical, n, log, len) else {
                    continue;
                };
                let frame_at = (s - d.logical) as usize;
                let mem_at = usize::from(phys) + (s - log) as usize;
                let l = l as usize;
                if pass == Access::Read
                    && kind & 1 != 0
                    && matches!(access, Access::Read | Access::ReadWrite)
                {
                    d.data[frame_at..frame_at + l].copy_from_slice(&self.mem[mem_at..mem_at + l]);
                    read = true;
                }
                if pass == Access::Write
                    && kind & 2 != 0
                    && matches!(access, Access::Write | Access::ReadWrite)
                {
                    self.mem[mem_at..mem_at + l].copy_from_slice(&d.data[frame_at..frame_at + l]);
                    wrote = true;
                    let (s2, l2, _, _) = self.sm(2);
                    outputs_complete |= mem_at + l >= usize::from(s2) + usize::from(l2);
                }
            }
            if outputs_complete {
                if self.state == state::OP {
                    self.last_outputs = Some(Instant::now());
                    self.step(None);
                } else {
                    // SAFE-OP: inputs are live, outputs are not applied.
                    self.step(Some(0));
                }
            }
        }
        match access {
            Access::ReadWrite => u16::from(read) + 2 * u16::from(wrote),
            _ => u16::from(read || wrote),
        }
    }
}
