//! The `softswitch` binary.

use clap::{Parser, Subcommand};
use softswitch_cli::StudyError;
use softswitch_cli::front::Terminal;

#[derive(Parser)]
#[command(
    name = "softswitch",
    version,
    about = "Simulator and design tool for switch-mode hydraulic circuits with a lock-release soft switch"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one preset to cyclic steady state and report the last period (the preset's
    /// solver: thesis Euler unless it or --solver says adaptive).
    Simulate(softswitch_cli::simulate_cmd::Args),
    /// Sweep parameters of a preset into efficiency maps (adaptive solver unless --solver euler).
    Sweep(softswitch_cli::sweep::SweepArgs),
    /// Merge the outputs of sweep shards, or of robust shards, into the files an unsharded run
    /// writes (the kind is read from the journals).
    Merge(softswitch_cli::sweep::MergeFlags),
    /// Search the soft switch's design variables for proper operation over an operating window
    /// (the preset's `optimize` table; docs/optimize.md).
    Optimize(softswitch_cli::optimize::OptimizeArgs),
    /// The spread of a design's window coverage over builds drawn from its tolerances, and over
    /// wear (the preset's `tolerances` and `wear` tables; docs/robust.md).
    Robust(softswitch_cli::robust::RobustArgs),
    /// Fit uncertain parameters to measurements and predict each case left out of the fit (the
    /// file's `calibrate` table; docs/calibrate.md).
    Calibrate(softswitch_cli::calibrate::CalibrateArgs),
    /// Reproduce the thesis' model figures and tables.
    Reproduce(softswitch_cli::reproduce::Args),
    /// List every preset key with its unit, range and source.
    Keys,
}

fn main() {
    let cli = Cli::parse();
    // the studies return the engine's typed error; the command line's own commands an anyhow
    // error, typed here (its kind from its cause)
    let result: Result<(), StudyError> = match cli.command {
        Command::Simulate(a) => softswitch_cli::simulate_cmd::run(&a).map_err(StudyError::from),
        Command::Sweep(a) => softswitch_cli::sweep::run(&a.study(), &Terminal),
        Command::Merge(a) if softswitch_cli::robust::merges(&a.dirs) => {
            softswitch_cli::robust::merge(&a.study(), &Terminal)
        }
        Command::Merge(a) => softswitch_cli::sweep::merge(&a.study(), &Terminal),
        Command::Optimize(a) => softswitch_cli::optimize::run(&a.study(), &Terminal),
        Command::Robust(a) => softswitch_cli::robust::run(&a.study(), &Terminal),
        Command::Calibrate(a) => softswitch_cli::calibrate::run(&a.study(), &Terminal),
        Command::Reproduce(a) => softswitch_cli::reproduce::run(&a).map_err(StudyError::from),
        Command::Keys => {
            for (k, v) in softswitch_core::preset::key_table() {
                println!("{k:28} {v}");
            }
            Ok(())
        }
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(softswitch_cli::exit_code(&e));
    }
}
