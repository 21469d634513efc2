//! `softswitch robust`: its flags. The engine is [`softswitch_study::robust`]; see
//! `docs/robust.md`.

pub use softswitch_study::robust::*;

use std::path::PathBuf;

/// Arguments of `softswitch robust`.
#[derive(Debug, clap::Args)]
pub struct RobustArgs {
    /// Preset file with `[tolerances]` (and optional `[wear]`, `[robust]`, `[optimize.window.NAME]`).
    pub preset: PathBuf,
    /// Builds to draw (default: the file's `[robust] draws`, else 64).
    #[arg(long, value_name = "N")]
    pub draws: Option<usize>,
    /// Seed of the Sobol scramble (default: the file's `[robust] seed`, else 1).
    #[arg(long, value_name = "S")]
    pub seed: Option<u32>,
    /// Output folder (default: `out/robust-<preset name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads and resuming from the journal.
    #[command(flatten)]
    pub journal: crate::JournalArgs,
    /// Run only the runs with index mod N = K (K = 0..N-1), e.g. `--shard 0/4`, writing only the
    /// journal; `softswitch merge` combines the shards into the outputs of an unsharded run.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Take the windows `[optimize.window.NAME]` from this file instead (e.g. presets/optimize/window.toml).
    #[arg(long, value_name = "FILE")]
    pub window: Option<PathBuf>,
    /// Override a preset key for every run, in the key's units (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Solver choice, as for `sweep` (adaptive unless said otherwise).
    #[command(flatten)]
    pub solver: crate::SolverArgs,
}

impl RobustArgs {
    /// The study's arguments.
    pub fn study(&self) -> Args {
        Args {
            preset: self.preset.clone(),
            draws: self.draws,
            seed: self.seed,
            out: self.out.clone(),
            threads: self.journal.threads,
            resume: self.journal.resume,
            shard: self.shard.clone(),
            quiet: self.quiet,
            window: self.window.clone(),
            set: self.set.clone(),
            solver: self.solver.study(),
        }
    }
}
