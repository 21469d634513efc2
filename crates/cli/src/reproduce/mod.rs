//! `softswitch reproduce`: the thesis' model figures and tables.

use std::path::PathBuf;

/// Arguments of `softswitch reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
}

/// Run the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("reproduce: not implemented yet")
}
