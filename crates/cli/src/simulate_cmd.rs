//! `softswitch simulate`: one preset to cyclic steady state, report, trace and plots.

use std::path::PathBuf;

/// Arguments of `softswitch simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Preset file (TOML).
    pub preset: PathBuf,
    /// Override a preset key, in the key's units (repeatable), e.g. --set duty=0.55.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Run the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("simulate: not implemented yet")
}
