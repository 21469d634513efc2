//! `softswitch reproduce`: the thesis' model figures and tables.

/// Placeholder until the reproduce command lands.
pub fn run() -> anyhow::Result<()> {
    anyhow::bail!("reproduce: not implemented yet")
}
