//! `softswitch simulate`: one preset to cyclic steady state, report, trace and plots.

/// Placeholder until the simulate command lands.
pub fn run() -> anyhow::Result<()> {
    anyhow::bail!("simulate: not implemented yet")
}
