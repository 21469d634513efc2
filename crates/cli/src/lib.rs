//! The `softswitch` command line: simulate a preset, sweep parameters, reproduce the thesis.
//!
//! Parallelism, files and plots live here; the model is in `softswitch-core`.

pub mod optimize;
pub mod plot;
pub mod reproduce;
pub mod robust;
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

/// A run finished but its report failed a validity check (the report and files were still
/// written): exit code 4.
#[derive(Debug)]
pub struct InvalidResult(pub String);

impl fmt::Display for InvalidResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the result is not valid (failed checks: {}); the report says why, docs/simulate.md explains", self.0)
    }
}

impl std::error::Error for InvalidResult {}

/// Exit code when a result is not valid.
pub const EXIT_INVALID: i32 = 4;

/// Exit code for an error: 2 for bad input, 4 for a result that is not valid ([`InvalidResult`]),
/// 3 when a sweep finished but some points failed
/// ([`sweep::PointsFailed`]) or a reference check found rows outside the accuracy bar
/// ([`sweep::check::OutsideBar`]), 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> i32 {
    if e.downcast_ref::<sweep::PointsFailed>().is_some() || e.downcast_ref::<sweep::check::OutsideBar>().is_some() {
        return sweep::EXIT_POINTS_FAILED;
    }
    if e.downcast_ref::<InvalidResult>().is_some() {
        return EXIT_INVALID;
    }
    if e.downcast_ref::<UsageError>().is_some() || e.downcast_ref::<softswitch_core::preset::PresetError>().is_some() {
        2
    } else {
        1
    }
}

/// Whether the override `KEY=VALUE` assigns `key` (spaces around the key allowed, as `--set`
/// reads it).
pub fn assigns(assignment: &str, key: &str) -> bool {
    assignment.split_once('=').is_some_and(|(k, _)| k.trim() == key)
}

/// The solver flags of `simulate` and `sweep`: shorthands for `--set` assignments.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct SolverArgs {
    /// Solver (same as --set solver=NAME).
    #[arg(long, value_parser = ["euler", "adaptive"])]
    pub solver: Option<String>,
    /// Euler time step in seconds (same as --set time_step_s=S).
    #[arg(long, value_name = "S")]
    pub dt: Option<String>,
    /// Relative tolerance of the adaptive solver (same as --set rtol=X).
    #[arg(long, value_name = "X")]
    pub rtol: Option<String>,
    /// Absolute tolerance of the adaptive solver (same as --set atol=X).
    #[arg(long, value_name = "X")]
    pub atol: Option<String>,
}

impl SolverArgs {
    /// The assignments the given flags stand for, with the flag each came from.
    pub fn assignments(&self) -> Vec<(&'static str, String)> {
        let flags = [
            ("--solver", "solver", &self.solver),
            ("--dt", "time_step_s", &self.dt),
            ("--rtol", "rtol", &self.rtol),
            ("--atol", "atol", &self.atol),
        ];
        flags.into_iter().filter_map(|(flag, key, v)| v.as_ref().map(|v| (flag, format!("{key}={v}")))).collect()
    }

    /// Apply the flags' assignments to `case`; an error names the flag it came from.
    pub fn apply(&self, case: &mut softswitch_core::Case) -> Result<(), softswitch_core::preset::PresetError> {
        for (flag, assignment) in self.assignments() {
            softswitch_core::preset::apply_overrides(case, std::slice::from_ref(&assignment)).map_err(|mut e| {
                e.file = format!("{flag} (--set {assignment})");
                e
            })?;
        }
        Ok(())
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
    softswitch_core::preset::check_overrides_apply(sets, &[case.circuit])?;
    Ok((preset, case))
}
