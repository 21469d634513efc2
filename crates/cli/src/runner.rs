//! Run many cases in parallel with results in input order (same bytes whatever the thread count).

use rayon::prelude::*;
use softswitch_core::simulate::{Outcome, simulate};
use softswitch_core::{Case, Error};

/// Simulate every case on the current rayon pool; results come back in input order.
pub fn simulate_many(cases: &[Case]) -> Vec<Result<Outcome, Error>> {
    cases.par_iter().map(simulate).collect()
}

/// Build a rayon pool with `threads` threads (0 = all cores).
pub fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new().num_threads(threads).build()?)
}
