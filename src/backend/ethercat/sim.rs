//! The SP-120's six drives as emulated EtherCAT SubDevices ([`crate::ecat_sim`]): the drive
//! models of `--backend emulated` behind ESCs, for the tests and `examples/ecat_sim.rs`.

use std::sync::{Arc, Mutex};

use crate::backend::drives::DriveDescription;
use crate::backend::BackendError;
use crate::ecat_sim::{Chain, EscConfig, Identity, InputLatch};
use crate::kinematics::Pose;
use crate::platform::Platform;

/// The vendor id the emulated drives report ("SP12").
pub const VENDOR_ID: u32 = 0x5350_3132;
/// Their product code.
pub const PRODUCT_ID: u32 = 0x0000_0402;

/// The chain of `description`'s six drives for `platform`, at rest at `start`, in bus order
/// (drive `i` at its `bus_position`), named `SP120-SIM-<slider>` with serials 1001.., each
/// as `tweak` leaves its configuration.
pub fn sp120_chain(
    platform: &Platform,
    description: &DriveDescription,
    start: &Pose,
    latch: InputLatch,
    tweak: impl Fn(usize, &mut EscConfig),
) -> Result<Arc<Mutex<Chain>>, BackendError> {
    let models = crate::backend::emulated::drive_models(platform, description, start, "ecat-sim")?;
    let mut by_position: Vec<(usize, EscConfig)> = models
        .into_iter()
        .enumerate()
        .map(|(i, drive)| {
            let slider = description.axis(i).slider;
            (
                description.axis(i).bus_position,
                EscConfig {
                    identity: Identity {
                        vendor_id: VENDOR_ID,
                        product_id: PRODUCT_ID,
                        revision: 1,
                        serial: 1000 + slider as u32,
                    },
                    name: format!("SP120-SIM-{slider}"),
                    digital_inputs: true,
                    dc: true,
                    lenient_mapping: false,
                    drive,
                    latch,
                },
            )
        })
        .collect();
    by_position.sort_by_key(|(p, _)| *p);
    let configs = by_position
        .into_iter()
        .enumerate()
        .map(|(k, (_, mut c))| {
            tweak(k, &mut c);
            c
        })
        .collect();
    Ok(Arc::new(Mutex::new(Chain::new(configs))))
}
