//! The `softswitch` command line: simulate a preset, sweep parameters, reproduce the thesis.
//!
//! Parallelism, files and plots live here; the model is in `softswitch-core`.

pub mod plot;
pub mod reproduce;
pub mod runner;
pub mod simulate_cmd;
pub mod sweep;

use std::fmt;

/// A problem with what the user asked for (bad file, key, value or flag): exit code 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl fmt::Display for UsageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Exit code for an error: 2 for bad input, 3 when a sweep finished but some points failed
/// ([`sweep::PointsFailed`]) or a reference check found rows outside the accuracy bar
/// ([`sweep::check::OutsideBar`]), 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> i32 {
    if e.downcast_ref::<sweep::PointsFailed>().is_some() || e.downcast_ref::<sweep::check::OutsideBar>().is_some() {
        return sweep::EXIT_POINTS_FAILED;
    }
    if e.downcast_ref::<UsageError>().is_some() || e.downcast_ref::<softswitch_core::preset::PresetError>().is_some() {
        2
    } else {
        1
    }
}

/// Load a preset and apply `--set` overrides; errors are usage errors (exit code 2).
pub fn load_case(
    path: &std::path::Path,
    sets: &[String],
) -> anyhow::Result<(softswitch_core::preset::Preset, softswitch_core::Case)> {
    let preset = softswitch_core::preset::load(path)?;
    let mut case = preset.case;
    softswitch_core::preset::apply_overrides(&mut case, sets)?;
    Ok((preset, case))
}
