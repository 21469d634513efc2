//! Run many cases in parallel with results in input order (same bytes whatever the thread count).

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
pub fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    let n = capped(threads);
    if threads > n {
        eprintln!("--threads {threads}: capped at {n}, the available parallelism of this machine");
    }
    Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build()?)
}
