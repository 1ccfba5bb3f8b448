//! The SP-120's six drives as emulated EtherCAT SubDevices on a network interface, so that the
//! real EtherCAT path (`sp120 drives`, `sp120 run --backend ethercat`) can be tried without
//! hardware. As root, on one end of a veth pair in a network namespace:
//!
//! ```sh
//! ip netns add ecat && ip link add ecm0 type veth peer name ecs0 netns ecat
//! ip link set ecm0 up && ip netns exec ecat ip link set ecs0 up
//! cargo run --release --example ecat_sim -- ecs0 /run/netns/ecat &
//! sp120 drives --interface ecm0
//! sp120 run --backend ethercat --interface ecm0 --scenario assets/scenarios/sinusoid.toml
//! ```
//!
//! Arguments: the interface, then optionally the network namespace's path (or `-`), then
//! optionally `previous-cycle` (the drives return the inputs latched before a frame's outputs
//! are applied, as real SYNC0-synchronised drives do; the default is `same-frame`, the timing
//! of `--backend emulated`); it serves until killed (Ctrl-C).

use std::time::Duration;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let Some(interface) = args.next() else {
        eprintln!("usage: ecat_sim INTERFACE [NETNS_PATH]");
        std::process::exit(2);
    };
    let netns = args.next().filter(|n| n != "-");
    let latch = match args.next().as_deref() {
        None | Some("same-frame") => sp120::ecat_sim::InputLatch::SameFrame,
        Some("previous-cycle") => sp120::ecat_sim::InputLatch::PreviousCycle,
        Some(other) => {
            eprintln!("ecat_sim: unknown latch `{other}` (same-frame or previous-cycle)");
            std::process::exit(2);
        }
    };
    let config = sp120::config::Config::shipped()?;
    let platform = sp120::platform::Platform::shipped(&config.platform)?;
    let drives = sp120::backend::drives::DriveDescription::shipped()?;
    let chain = sp120::backend::ethercat::sim::sp120_chain(
        &platform,
        &drives,
        &platform.cockpit.home,
        latch,
        |_, _| {},
    )?;
    let served =
        sp120::ecat_sim::socket::Served::start(chain.clone(), &interface, netns.as_deref())?;
    eprintln!("ecat_sim: six emulated drives on {interface} ({latch:?}); Ctrl-C stops");
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed))?;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
    served.stop()?;
    if let Ok(c) = chain.lock() {
        eprintln!("ecat_sim: {:?}", c.counts());
    }
    Ok(())
}
