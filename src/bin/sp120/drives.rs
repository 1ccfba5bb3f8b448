//! `sp120 drives`: scan an EtherCAT bus and list its SubDevices.

use std::time::Duration;

use clap::Args;

/// Arguments of `sp120 drives`.
#[derive(Debug, Args)]
pub struct DrivesArgs {
    /// The network interface the bus is cabled to, e.g. eth1 (needs raw-socket rights).
    #[arg(long, value_name = "IFACE")]
    pub interface: String,
    /// Give up after this many seconds without an answer.
    #[arg(long, default_value_t = 2.0)]
    pub timeout: f64,
    /// Print the list as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `sp120 drives`.
pub fn run(args: &DrivesArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.timeout.is_finite() && args.timeout > 0.0 && args.timeout <= 60.0,
        "--timeout must be in (0, 60] s"
    );
    #[cfg(feature = "ethercat")]
    {
        let list = sp120::backend::ethercat::scan(
            &sp120::backend::ethercat::Link::Interface(args.interface.clone()),
            Duration::from_secs_f64(args.timeout),
        )?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&list)?);
            return Ok(());
        }
        println!(
            "{:>3}  {:>6}  {:<24} {:>10} {:>10} {:>10} {:>10}  {:<3} state",
            "pos", "addr", "name", "vendor", "product", "revision", "serial", "dc"
        );
        for s in &list {
            println!(
                "{:>3}  {:#06x}  {:<24} {:#010x} {:#010x} {:#010x} {:>10}  {:<3} {}",
                s.position,
                s.address,
                s.name,
                s.vendor_id,
                s.product_id,
                s.revision,
                s.serial,
                if s.dc { "yes" } else { "no" },
                s.state
            );
        }
        Ok(())
    }
    #[cfg(not(feature = "ethercat"))]
    {
        let _ = Duration::from_secs(0);
        anyhow::bail!("this sp120 was built without the `ethercat` feature")
    }
}
