//! `sp120`: the SP-120 testbed's command line.

mod common;
mod kin;
mod record;
mod run;
mod signal;

use clap::{Parser, Subcommand};

/// SP-120 motion-platform testbed: kinematics, the master-switching ECAM controller, the
/// simulated plants and their recordings.
#[derive(Debug, Parser)]
#[command(name = "sp120", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Inverse kinematics, J^-1, its condition number and the joint loads at one pose.
    Kin(kin::KinArgs),
    /// Forward kinematics: the cockpit pose for six slider positions.
    Fk(kin::FkArgs),
    /// Run a scenario's closed loop headless and print its summary.
    Run(run::RunArgs),
    /// Serve an .rrd recording (gRPC + web viewer) for remote viewing and print the URL.
    View(record::ViewArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Kin(args) => kin::run_kin(&args),
        Command::Fk(args) => kin::run_fk(&args),
        Command::Run(args) => run::run(&args),
        Command::View(args) => record::run_view(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
