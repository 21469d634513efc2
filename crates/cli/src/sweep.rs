//! `softswitch sweep` and `softswitch merge`: parameter sweeps into efficiency maps.

use std::path::PathBuf;

/// Arguments of `softswitch sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Preset file with a `[sweep]` table, or a sweep file.
    pub preset: PathBuf,
}

/// Arguments of `softswitch merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard output folders to combine.
    pub dirs: Vec<PathBuf>,
}

/// Run `sweep`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("sweep: not implemented yet")
}

/// Run `merge`.
pub fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("merge: not implemented yet")
}
