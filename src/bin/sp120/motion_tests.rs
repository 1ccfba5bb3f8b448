//! `sp120 motion-tests`: the motion-system tests on the platform itself.

use std::path::PathBuf;

use clap::Args;
use sp120::motion_tests::{self, MotionTestOptions, MotionTestsReport};

use crate::common::{write_atomic, ModelArgs};

/// Arguments of `sp120 motion-tests`.
#[derive(Debug, Args)]
pub struct MotionTestsArgs {
    /// The controller of every test but the turn-around bump (default: the config's).
    #[arg(long)]
    pub controller: Option<String>,
    /// The controllers of the turn-around bump (`fixed:all`: the six fixed masters).
    #[arg(long, default_value = "switching,fixed:all,independent,governed")]
    pub controllers: String,
    /// The frequencies of the frequency response (Hz), comma-separated.
    #[arg(long, value_name = "HZ,HZ,...")]
    pub frequencies: Option<String>,
    /// What to drive: plant (default), emulated or ideal.
    #[arg(long, default_value = "plant", value_parser = ["plant", "emulated", "ideal"])]
    pub backend: String,
    /// Write the plots (PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Also write the results as JSON to this file.
    #[arg(long, value_name = "PATH.json")]
    pub summary: Option<PathBuf>,
    /// Threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `sp120 motion-tests`.
pub fn run(args: &MotionTestsArgs) -> anyhow::Result<()> {
    let stop = crate::signal::stop_flag()?;
    let config = args.model.config()?;
    let platform = args.model.platform(&config)?;
    let fixed = config.controller.fixed_master;
    let controller = match &args.controller {
        Some(c) => Some(sp120::controller::ControllerKind::parse(c, fixed)?),
        None => None,
    };
    let frequencies_hz = match &args.frequencies {
        None => motion_tests::FREQUENCIES_HZ.to_vec(),
        Some(list) => list
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow::anyhow!("--frequencies {list}: {e}"))?,
    };
    if let Some(f) = frequencies_hz
        .iter()
        .find(|f| !(**f > 0.0 && f.is_finite()))
    {
        anyhow::bail!("--frequencies: {f} Hz must be > 0");
    }
    let options = MotionTestOptions {
        controller,
        bump_controllers: sp120::controller::ControllerKind::parse_list(&args.controllers, fixed)?,
        frequencies_hz,
        backend: crate::omct::backend(&args.backend)?,
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let report = motion_tests::run_motion_tests(&config, &platform, &options, stop)?;
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &args.summary {
        write_atomic(path, json.as_bytes())?;
    }
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir)?;
        for (name, plot) in motion_tests::plots(&report) {
            let path = dir.join(name);
            sp120::report::plot::write_png(&plot, &path)?;
            eprintln!("wrote {}", path.display());
        }
    }
    if args.json {
        println!("{json}");
    } else {
        print(&report);
    }
    Ok(())
}

fn print(r: &MotionTestsReport) {
    let verdict = |pass: bool| if pass { "pass" } else { "FAIL" };
    println!("motion-system tests, controller {}", r.controller);
    println!("| dof | f (Hz) | amplitude | amplitude ratio | phase (deg) | residual |");
    println!("|---|---|---|---|---|---|");
    for d in &r.frequency_response {
        println!(
            "| {} | {} | {:.4} | {:.4} | {:.2} | {:.4} |",
            d.dof, d.frequency_hz, d.amplitude, d.amplitude_ratio, d.phase_deg, d.residual
        );
    }
    println!("| controller | turn-around bump (m/s^2) | elsewhere (m/s^2) |");
    println!("|---|---|---|");
    for t in &r.turn_around {
        println!(
            "| {} | {:.4} | {:.4} |",
            t.controller, t.bump_m_s2, t.elsewhere_m_s2
        );
    }
    println!(
        "leg balance (0.5 Hz heave): amplitude spread {:.3} %, phase spread {:.3} deg",
        r.leg_balance.amplitude_spread_percent, r.leg_balance.phase_spread_deg
    );
    println!(
        "repeatability: {:.2e} g (limit {} g): {}",
        r.repeatability_g.value,
        r.repeatability_g.limit,
        verdict(r.repeatability_g.pass)
    );
    println!(
        "transport delay: {:.1} ms (limit {:.0} ms): {}",
        1e3 * r.transport_delay_s.value,
        1e3 * r.transport_delay_s.limit,
        verdict(r.transport_delay_s.pass)
    );
}
