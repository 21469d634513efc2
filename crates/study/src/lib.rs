//! The study engine of softswitch: sweeps, design searches (`optimize`), robustness studies
//! (`robust`), the computations of `reproduce` (the thesis' figures and tables), the
//! `simulate --json` document, and the runner they share.
//!
//! A study turns its input into a plan of points, evaluates the points in parallel (journaled,
//! so a run resumes and shards merge), and writes its output folder. The command line, the
//! Python package and the other front ends call this same engine, so they read the same
//! presets, run the same points and write the same files; no study parses another's text
//! output. What only a front end can add (progress bars on a terminal, the plots of an output
//! folder) comes in through [`Front`]; this crate depends on no argument parser, terminal or
//! plotting library.

pub mod calibrate;
pub mod front;
pub mod measured;
pub mod optimize;
pub mod protocol;
pub mod report;
pub mod reproduce;
pub mod robust;
pub mod runner;
pub mod spike;
pub mod sweep;
pub mod tables;
pub mod window;
pub mod work;

pub use front::{Bar, Front, NoFront};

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

/// What kind of failure an error of the engine is: the command line's exit code and the Python
/// package's exception class come from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// Bad input: a file, key, value or flag ([`UsageError`], a preset error).
    BadInput,
    /// A run finished but its result failed a validity check ([`InvalidResult`]).
    InvalidResult,
    /// A sweep finished with failed points ([`sweep::PointsFailed`]), or a reference check with
    /// rows outside the accuracy bar ([`sweep::check::OutsideBar`]).
    PointsFailed,
    /// The caller stopped the run ([`runner::Interrupted`]).
    Interrupted,
    /// Anything else (I/O, a failed simulation).
    Other,
}

impl ErrorKind {
    /// The kind of an error: a [`StudyError`]'s own kind (one a caller wrapped in an
    /// `anyhow::Error`), else from the type of its cause. [`StudyError`] calls it when made from
    /// an `anyhow::Error`; a front end reads [`StudyError::kind`].
    pub fn of(e: &anyhow::Error) -> Self {
        if let Some(s) = e.downcast_ref::<StudyError>() {
            s.kind
        } else if e.downcast_ref::<sweep::PointsFailed>().is_some()
            || e.downcast_ref::<sweep::check::OutsideBar>().is_some()
        {
            ErrorKind::PointsFailed
        } else if e.downcast_ref::<InvalidResult>().is_some() {
            ErrorKind::InvalidResult
        } else if e.downcast_ref::<UsageError>().is_some()
            || e.downcast_ref::<softswitch_core::preset::PresetError>().is_some()
        {
            ErrorKind::BadInput
        } else if e.downcast_ref::<runner::Interrupted>().is_some() {
            ErrorKind::Interrupted
        } else {
            ErrorKind::Other
        }
    }
}

/// An error of the engine with its [`ErrorKind`], what every public function a front end calls
/// returns. It displays as the whole chain of causes, so it reports no `source()` of its own:
/// wrapped in an `anyhow::Error` (a `?` in code that uses anyhow), it prints the same once, and
/// keeps its kind ([`ErrorKind::of`]).
#[derive(Debug, thiserror::Error)]
#[error("{inner:#}")]
pub struct StudyError {
    kind: ErrorKind,
    inner: anyhow::Error,
}

impl StudyError {
    /// What kind of failure this is.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }

    /// The cause of type `T` in the error's chain, if any (for example the
    /// [`runner::Interrupted`] of an interrupted run, which says how far it got).
    pub fn downcast_ref<T: fmt::Display + fmt::Debug + Send + Sync + 'static>(&self) -> Option<&T> {
        self.inner.downcast_ref::<T>()
    }

    /// The error with its causes, for a caller that reports or downcasts it.
    pub fn into_inner(self) -> anyhow::Error {
        self.inner
    }
}

impl From<anyhow::Error> for StudyError {
    fn from(inner: anyhow::Error) -> Self {
        // a StudyError that went through anyhow with nothing added comes back as itself (with a
        // context added, it is kept whole, of the same kind)
        if inner.chain().count() == 1 && inner.is::<StudyError>() {
            match inner.downcast::<StudyError>() {
                Ok(e) => return e,
                Err(e) => return StudyError { kind: ErrorKind::of(&e), inner: e },
            }
        }
        StudyError { kind: ErrorKind::of(&inner), inner }
    }
}

/// An I/O failure (reading an input, writing an output): [`ErrorKind::Other`].
impl From<std::io::Error> for StudyError {
    fn from(e: std::io::Error) -> Self {
        anyhow::Error::new(e).into()
    }
}

/// A failure writing a CSV file: [`ErrorKind::Other`].
impl From<csv::Error> for StudyError {
    fn from(e: csv::Error) -> Self {
        anyhow::Error::new(e).into()
    }
}

/// A failure reading or writing JSON (a journal line, a lock file): [`ErrorKind::Other`].
impl From<serde_json::Error> for StudyError {
    fn from(e: serde_json::Error) -> Self {
        anyhow::Error::new(e).into()
    }
}

/// A run the caller stopped: [`ErrorKind::Interrupted`].
impl From<runner::Interrupted> for StudyError {
    fn from(e: runner::Interrupted) -> Self {
        anyhow::Error::new(e).into()
    }
}

/// Bad input: [`ErrorKind::BadInput`].
impl From<UsageError> for StudyError {
    fn from(e: UsageError) -> Self {
        anyhow::Error::new(e).into()
    }
}

/// A preset error (bad file, key or value): [`ErrorKind::BadInput`].
impl From<softswitch_core::preset::PresetError> for StudyError {
    fn from(e: softswitch_core::preset::PresetError) -> Self {
        anyhow::Error::new(e).into()
    }
}

/// Whether the override `KEY=VALUE` assigns `key` (spaces around the key allowed, as `--set`
/// reads it).
pub fn assigns(assignment: &str, key: &str) -> bool {
    assignment.split_once('=').is_some_and(|(k, _)| k.trim() == key)
}

/// The solver choice of a study (the command line's `--solver`, `--dt`, `--rtol`, `--atol`):
/// shorthands for `--set` assignments, as text.
#[derive(Clone, Debug, Default)]
pub struct SolverArgs {
    /// Solver (same as --set solver=NAME).
    pub solver: Option<String>,
    /// Euler time step in seconds (same as --set time_step_s=S).
    pub dt: Option<String>,
    /// Relative tolerance of the adaptive solver (same as --set rtol=X).
    pub rtol: Option<String>,
    /// Absolute tolerance of the adaptive solver (same as --set atol=X).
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
) -> Result<(softswitch_core::preset::Preset, softswitch_core::Case), StudyError> {
    let preset = softswitch_core::preset::load(path)?;
    let mut case = preset.case;
    softswitch_core::preset::apply_overrides(&mut case, sets)?;
    softswitch_core::preset::check_overrides_apply(sets, &[case.circuit])?;
    Ok((preset, case))
}
