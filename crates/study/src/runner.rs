//! Run many cases in parallel with results in input order (same bytes whatever the thread count).

use crate::StudyError;
use rayon::prelude::*;
use softswitch_core::simulate::{Outcome, simulate};
use softswitch_core::{Case, Error};

/// Simulate every case on the current rayon pool; results come back in input order.
pub fn simulate_many(cases: &[Case]) -> Vec<Result<Outcome, Error>> {
    cases.par_iter().map(simulate).collect()
}

/// The threads this machine runs at once (`std::thread::available_parallelism`, 1 if unknown).
pub fn available() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Parse `--threads N`: a whole number from 1 (leave the flag out for every core).
pub fn parse_threads(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!(
            "\"{s}\" is not allowed: allowed a whole number >= 1 (more than the {} available are capped at \
             {}); leave out --threads to use them all",
            available(),
            available()
        )),
    }
}

/// The thread count a pool gets for `threads` (0 = all cores): at most [`available`], since more
/// threads than cores only add switching (5,000 threads made a sweep 1,500x slower) and a pool
/// of hundreds of threads is slow to stop on a signal.
pub fn capped(threads: usize) -> usize {
    if threads == 0 { available() } else { threads.min(available()) }
}

/// Build a rayon pool with `threads` threads (0 = all cores), capped at [`available`]; a count
/// above it is said once on stderr.
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, StudyError> {
    let n = capped(threads);
    if threads > n {
        eprintln!("--threads {threads}: capped at {n}, the available parallelism of this machine");
    }
    Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build().map_err(anyhow::Error::from)?)
}

/// A caller's request to stop (Ctrl-C in the Python package): asked before each new point, run
/// or evaluation, and by the solvers of the runs under way (the command line never stops).
pub type Stop<'a> = &'a (dyn Fn() -> bool + Sync);

/// A [`Stop`] that never asks: the command line's.
pub fn never() -> bool {
    false
}

/// An observer that only passes a [`Stop`] on to the solver (`Observer::stop_requested`), so a
/// run under way ends with `Error::Interrupted` within milliseconds of the request.
pub struct StopWhen<'a>(pub Stop<'a>);

impl softswitch_core::simulate::Observer for StopWhen<'_> {
    #[inline(always)]
    fn observe(&mut self, _sample: &softswitch_core::simulate::Sample) {}
    fn stop_requested(&mut self) -> bool {
        (self.0)()
    }
}

/// A study (`robust`, `optimize`) stopped by its caller's [`Stop`] before it finished: the
/// `finished` runs or evaluations are in the journal of `out`, so a `--resume` goes on from them.
#[derive(Debug)]
pub struct Interrupted {
    /// The output folder.
    pub out: std::path::PathBuf,
    /// Runs or evaluations in the journal.
    pub finished: usize,
    /// Runs or evaluations the study has in all (the budget for optimize).
    pub total: usize,
    /// What they are ("runs", "evaluations").
    pub what: &'static str,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "interrupted: {} of {} {} finished, kept in {} (resume to go on)",
            self.finished,
            self.total,
            self.what,
            self.out.join("journal.jsonl").display()
        )
    }
}

impl std::error::Error for Interrupted {}
