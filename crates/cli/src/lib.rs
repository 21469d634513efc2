//! The `softswitch` command line: simulate a preset, sweep parameters, reproduce the thesis.
//!
//! This crate holds the command line's flags (clap), its progress bars (indicatif) and
//! `simulate`'s and `reproduce`'s writers and plots. The studies (sweep, merge, optimize, robust)
//! run in `softswitch-study`, which the Python package calls too; their plots are
//! `softswitch-plot`'s. The model is in `softswitch-core`.

pub mod calibrate;
pub mod front;
pub mod optimize;
pub mod reproduce;
pub mod robust;
pub mod simulate_cmd;
pub mod sweep;

pub use softswitch_plot as plot;
pub use softswitch_study::{ErrorKind, InvalidResult, StudyError, UsageError, assigns, load_case, runner};

/// Exit code when a result is not valid.
pub const EXIT_INVALID: i32 = 4;

/// Exit code for an error, from its [`ErrorKind`] ([`StudyError::kind`]): 2 for bad input, 4
/// for a result that is not valid ([`InvalidResult`]), 3 when a sweep finished but some points
/// failed ([`sweep::PointsFailed`]) or a reference check found rows outside the accuracy bar
/// ([`sweep::check::OutsideBar`]), 1 otherwise (an interruption too).
pub fn exit_code(e: &StudyError) -> i32 {
    match e.kind() {
        ErrorKind::BadInput => 2,
        ErrorKind::PointsFailed => sweep::EXIT_POINTS_FAILED,
        ErrorKind::InvalidResult => EXIT_INVALID,
        _ => 1,
    }
}

/// The flags every journaled study shares (`sweep`, `optimize`, `robust`, `calibrate`): its
/// worker threads and whether to resume from its journal.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct JournalArgs {
    /// Worker threads (default: every core; more are capped at the cores there are); the outputs
    /// do not depend on it.
    #[arg(long, value_name = "N", value_parser = softswitch_study::runner::parse_threads, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Keep what the output folder's journal already holds (points, evaluations, runs) and run the
    /// rest.
    #[arg(long)]
    pub resume: bool,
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
    /// The study's solver choice.
    pub fn study(&self) -> softswitch_study::SolverArgs {
        softswitch_study::SolverArgs {
            solver: self.solver.clone(),
            dt: self.dt.clone(),
            rtol: self.rtol.clone(),
            atol: self.atol.clone(),
        }
    }

    /// The assignments the given flags stand for, with the flag each came from.
    pub fn assignments(&self) -> Vec<(&'static str, String)> {
        self.study().assignments()
    }

    /// Apply the flags' assignments to `case`; an error names the flag it came from.
    pub fn apply(&self, case: &mut softswitch_core::Case) -> Result<(), softswitch_core::preset::PresetError> {
        self.study().apply(case)
    }
}
