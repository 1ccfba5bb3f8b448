//! `sp120`: the SP-120 testbed's command line.

mod common;
mod compare;
mod config;
mod cueing_compare;
mod drives;
mod kin;
mod live;
mod motion_tests;
mod omct;
mod record;
mod regress;
mod robust;
mod run;
mod signal;
mod study;
mod tune;

use clap::{Parser, Subcommand};

/// SP-120 motion-platform testbed: kinematics, the master-switching ECAM controller, the
/// simulated plants and their recordings.
#[derive(Debug, Parser)]
#[command(name = "sp120", version, about, long_about = None)]
struct Cli {
    /// What to do; with none, `run` on the default scenario (the paper's experiment).
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Inverse kinematics, J^-1, its condition number and the joint loads at one pose.
    Kin(kin::KinArgs),
    /// Forward kinematics: the cockpit pose for six slider positions.
    Fk(kin::FkArgs),
    /// Run a scenario's closed loop headless and print its summary.
    Run(run::RunArgs),
    /// Drive the platform live from a flight model (UDP) or a flight log, through the washout.
    Live(live::LiveArgs),
    /// The Objective Motion Cueing Test (ICAO 9625) on the whole chain: gain and phase at G.
    Omct(omct::OmctArgs),
    /// Motion-system tests on the platform itself: frequency response, turn-around bump, leg
    /// balance, repeatability, transport delay.
    MotionTests(motion_tests::MotionTestsArgs),
    /// Run every controller on one scenario: the paper's Table 3, the rate study, a report.
    Compare(compare::CompareArgs),
    /// Cueing presets side by side on the same flights and in the OMCT: perceived error,
    /// false cues, workspace, delay, trips, paired against the first; tables and figures.
    CueingCompare(cueing_compare::CueingCompareArgs),
    /// Rerun a baseline's scenario; fail when an RMS attitude error rose past the tolerance.
    Regress(regress::RegressArgs),
    /// Robustness of one slider (Section 4.2): Tables 1-2 beside the paper, Figs. 10-11, Fig. 17.
    Robust(robust::RobustArgs),
    /// Scan an EtherCAT bus and list its SubDevices (needs raw-socket rights).
    Drives(drives::DrivesArgs),
    /// Studies: records x controllers x configuration axes, on all cores.
    Study(study::StudyArgs),
    /// Tune a cueing preset by CMA-ES on training flights, scored on held-out ones.
    Tune(tune::TuneArgs),
    /// Print the resolved configuration (defaults, scenario, --config, --set) as TOML.
    Config(config::ConfigArgs),
    /// Serve an .rrd recording (gRPC + web viewer) for remote viewing and print the URL.
    View(record::ViewArgs),
}

fn main() -> std::process::ExitCode {
    // A closed stdout (`sp120 kin --json | head -c 600`) ends the process quietly, as it does
    // any Unix filter, instead of a panic in println!. Files are written before stdout is, so
    // a --summary is not lost to it. SAFETY: restoring a signal's default disposition at the
    // start of main, before any thread exists, has no preconditions.
    #[cfg(target_os = "linux")]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    // No command is `run` with every default, parsed by clap so the defaults are clap's own.
    let command = match cli
        .command
        .or_else(|| Cli::parse_from(["sp120", "run"]).command)
    {
        Some(c) => c,
        None => return std::process::ExitCode::FAILURE,
    };
    let result = match command {
        Command::Kin(args) => kin::run_kin(&args),
        Command::Fk(args) => kin::run_fk(&args),
        Command::Run(args) => run::run(&args),
        Command::Live(args) => live::run(&args),
        Command::Omct(args) => omct::run(&args),
        Command::MotionTests(args) => motion_tests::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::CueingCompare(args) => cueing_compare::run(&args),
        Command::Regress(args) => regress::run(&args),
        Command::Robust(args) => match robust::run(&args) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::Drives(args) => drives::run(&args),
        Command::View(args) => record::run_view(&args),
        Command::Config(args) => config::run(&args),
        Command::Study(args) => study::run(&args),
        Command::Tune(args) => tune::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => match e.downcast_ref::<common::StoppedBySignal>() {
            // A clean stop on a signal: its conventional status, and no error line.
            Some(stopped) => std::process::ExitCode::from(stopped.0),
            None => {
                eprintln!("error: {e:#}");
                std::process::ExitCode::FAILURE
            }
        },
    }
}
