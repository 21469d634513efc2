//! `softswitch sweep`: parameter sweeps into efficiency maps.

/// Placeholder until the sweep command lands.
pub fn run() -> anyhow::Result<()> {
    anyhow::bail!("sweep: not implemented yet")
}
