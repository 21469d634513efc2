//! `softswitch calibrate`: its flags. The engine is [`softswitch_study::calibrate`]; see
//! `docs/calibrate.md`.

use softswitch_study::calibrate::spec::Protocol;
pub use softswitch_study::calibrate::*;

use std::path::PathBuf;

/// Arguments of `softswitch calibrate`.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Calibration file with a `[calibrate]` table (e.g. presets/calibrate/thesis.toml).
    pub file: PathBuf,
    /// Output folder (default: `out/calibrate-<file stem>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads and resuming from the journal.
    #[command(flatten)]
    pub journal: crate::JournalArgs,
    /// Leave out only this case (repeatable): fit without it and report its prediction
    /// (default: every case with a measured efficiency in turn).
    #[arg(long, value_name = "CASE")]
    pub leave_out: Vec<String>,
    /// Fit every case and stop: no leave-one-out predictions.
    #[arg(long, conflicts_with = "leave_out")]
    pub no_leave_one_out: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// The protocol, instead of the file's: `flow-duty` (section 4.1's: each case at the duty
    /// that delivers its measured flow duty) or `command-duty` (Table 4.2's duties).
    #[arg(long, value_parser = ["flow-duty", "command-duty"])]
    pub protocol: Option<String>,
    /// Sigma of a spike residual in MPa, instead of the file's (0: spikes reported, not fitted).
    #[arg(long, value_name = "MPA")]
    pub spike_sigma_mpa: Option<f64>,
    /// Override a preset key in every case, in the key's units (repeatable; after the file's `set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl CalibrateArgs {
    /// The study's arguments.
    pub fn study(&self) -> Args {
        Args {
            file: self.file.clone(),
            out: self.out.clone(),
            threads: self.journal.threads,
            resume: self.journal.resume,
            leave_out: self.leave_out.clone(),
            no_leave_one_out: self.no_leave_one_out,
            quiet: self.quiet,
            set: self.set.clone(),
            protocol: self.protocol.as_deref().and_then(Protocol::from_name),
            spike_sigma_mpa: self.spike_sigma_mpa,
        }
    }
}
