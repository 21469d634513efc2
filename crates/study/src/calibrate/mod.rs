//! `softswitch calibrate FILE`: fit uncertain parameters to a rig's measurements, and say how
//! well the fitted model predicts a case it did not see (docs/calibrate.md).
//!
//! The file's `[calibrate]` table ([`spec`]) names the measured cases (the scalars of
//! `data/thesis-measured.toml` and optional time series), the parameters with their bounds and
//! sources, the sigmas and the protocol. [`fit`] runs Levenberg-Marquardt over every case; then
//! each case with a measured efficiency is left out in turn, the others refitted and the left-out
//! case predicted, beside the predictor that ignores the model (the mean of the other
//! measurements). [`report`] writes `summary.md`, the CSV files, `calibrated.toml` and the plot.

pub mod eval;
pub mod fit;
pub mod report;
pub mod spec;
#[cfg(test)]
mod tests;

use crate::StudyError;
use crate::UsageError;
use crate::runner::{Interrupted, Stop};
use eval::CaseRun;
use fit::{Evaluator, Fit, JournalEntry, Statistics};
use spec::CalibrateSpec;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// Version of the calibration journal's format.
pub const JOURNAL_VERSION: u32 = 1;

/// Arguments of `softswitch calibrate`.
#[derive(Clone, Debug, Default)]
pub struct Args {
    /// The calibration file (a `[calibrate]` table).
    pub file: PathBuf,
    /// Output folder (default: `out/calibrate-<file stem>`).
    pub out: Option<PathBuf>,
    /// Worker threads (default: every core); the outputs do not depend on it.
    pub threads: Option<usize>,
    /// Replay the runs in the output folder's journal instead of running them again.
    pub resume: bool,
    /// Leave out only these cases (default: every case with a measured efficiency).
    pub leave_out: Vec<String>,
    /// Fit every case and stop: no leave-one-out predictions.
    pub no_leave_one_out: bool,
    /// No progress output.
    pub quiet: bool,
    /// Override a preset key in every case, in the key's units (after the file's `set`).
    pub set: Vec<String>,
    /// The protocol, instead of the file's.
    pub protocol: Option<spec::Protocol>,
    /// The spike sigma (MPa; 0: not fitted), instead of the file's.
    pub spike_sigma_mpa: Option<f64>,
}

/// One left-out case: the fit without it and the model's prediction of it.
#[derive(Clone, Debug)]
pub struct LeftOut {
    /// Case index.
    pub case: usize,
    /// The fit of the other cases.
    pub fit: Fit,
    /// The left-out case run at that fit's values.
    pub prediction: CaseRun,
}

/// Everything a calibration found.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The fit of every case.
    pub fit: Fit,
    /// Its statistics.
    pub statistics: Statistics,
    /// Each case at the starting values.
    pub before: Vec<CaseRun>,
    /// Each case at the fitted values.
    pub after: Vec<CaseRun>,
    /// The leave-one-out fits, in case order.
    pub left_out: Vec<LeftOut>,
    /// Distinct case runs over the calibration (a resumed journal's included).
    pub runs: usize,
    /// The work of those runs.
    pub work: crate::work::Work,
}

/// The default output folder of a calibration file.
pub fn default_out(file: &Path) -> PathBuf {
    let stem = file.file_stem().map_or("calibration".into(), |s| s.to_string_lossy().to_string());
    PathBuf::from(format!("out/calibrate-{stem}"))
}

/// The journal's first line: what the runs belong to (the file, the protocol, the data and every
/// case as loaded, so a changed preset or `--set` is noticed too).
fn journal_header(spec: &CalibrateSpec) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(spec.text.as_bytes());
    h.update(spec.protocol.name().as_bytes());
    h.update(std::fs::read(&spec.data).unwrap_or_default());
    for c in &spec.cases {
        h.update(format!("{}{:?}", c.name, c.case).as_bytes());
    }
    let hex: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    format!("{{\"calibrate_journal\":{JOURNAL_VERSION},\"sha256\":\"{hex}\"}}")
}

/// Open the journal of `out`: the runs it holds when resuming (after checking it belongs to
/// this calibration), and the file to append new runs to.
fn open_journal(spec: &CalibrateSpec, out: &Path, resume: bool) -> anyhow::Result<(Vec<JournalEntry>, std::fs::File)> {
    let path = out.join("journal.jsonl");
    let header = journal_header(spec);
    let mut earlier = Vec::new();
    if resume && path.exists() {
        let f = std::fs::File::open(&path)?;
        let mut lines = std::io::BufReader::new(f).lines();
        let first = lines.next().transpose()?.unwrap_or_default();
        if first != header {
            return Err(UsageError(format!(
                "{}: the journal belongs to another calibration (file, data or presets changed); use another --out or start without --resume",
                path.display()
            ))
            .into());
        }
        for (i, l) in lines.enumerate() {
            let l = l?;
            // a line cut short by an interruption is dropped; its run is simply made again
            match serde_json::from_str::<JournalEntry>(&l) {
                Ok(e) if e.case < spec.cases.len() && e.x.len() == spec.parameters.len() => earlier.push(e),
                _ => eprintln!("calibrate: {} line {}: not a run, ignored", path.display(), i + 2),
            }
        }
        let f = std::fs::OpenOptions::new().append(true).open(&path)?;
        return Ok((earlier, f));
    }
    let mut f = std::fs::File::create(&path)?;
    writeln!(f, "{header}")?;
    Ok((earlier, f))
}

/// Run the calibration of `args`, writing its output folder.
pub fn run(args: &Args, front: &dyn crate::Front) -> Result<(), StudyError> {
    run_until(args, &crate::runner::never, front).map(|_| ())
}

/// [`run`], stopping when `stop` asks (the finished runs stay in the journal for `--resume`).
pub fn run_until(args: &Args, stop: Stop, front: &dyn crate::Front) -> Result<PathBuf, StudyError> {
    let mut spec = spec::load_with(&args.file, &args.set)?;
    if let Some(p) = args.protocol {
        spec.protocol = p;
    }
    if let Some(s) = args.spike_sigma_mpa {
        if !(s.is_finite() && s >= 0.0) {
            return Err(UsageError(format!("--spike-sigma-mpa {s}: must be a number >= 0")).into());
        }
        spec.spike_sigma_mpa = s;
    }
    let out = args.out.clone().unwrap_or_else(|| default_out(&args.file));
    for name in &args.leave_out {
        if !spec.cases.iter().any(|c| &c.name == name && c.efficiency_pct.is_some()) {
            return Err(UsageError(format!(
                "--leave-out {name}: not a case with a measured efficiency; the cases are {}",
                spec.cases
                    .iter()
                    .filter(|c| c.efficiency_pct.is_some())
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .into());
        }
    }
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let pool = crate::runner::pool(args.threads.unwrap_or(0))?;
    let (earlier, journal) = open_journal(&spec, &out, args.resume)?;
    let quiet = args.quiet;
    let loo = left_out_cases(&spec, args).len();
    // a bar over the fits (the fit of every case, then each left-out case), its message the
    // count of case runs; without a bar, one line per fit
    let bar = if quiet {
        None
    } else {
        front.bar(1 + loo as u64, "{bar:30.cyan/blue} fit {pos}/{len} {msg} [{elapsed_precise}]")
    };
    let progress = |n: usize| {
        if let Some(b) = &bar {
            b.set_message(format!("{n} case runs"));
        }
    };
    let fit_done = || {
        if let Some(b) = &bar {
            b.inc();
        }
    };
    let ev = Evaluator::new(&spec, earlier, Some(journal), stop, &progress);
    let interrupted = |i: Interrupted| -> anyhow::Error { Interrupted { out: out.clone(), ..i }.into() };
    let cal = pool.install(|| calibrate(&spec, &ev, args, quiet || bar.is_some(), &fit_done)).map_err(interrupted)?;
    if let Some(b) = &bar {
        b.finish();
    }
    report::write(&spec, &cal, &out, front)?;
    if !quiet {
        eprintln!("calibrate: wrote {}", out.join("summary.md").display());
    }
    Ok(out)
}

/// The cases `args` leaves out in turn, in case order: every case with a measured efficiency,
/// or those of `--leave-out`; none with `--no-leave-one-out`.
fn left_out_cases(spec: &CalibrateSpec, args: &Args) -> Vec<usize> {
    if args.no_leave_one_out {
        return Vec::new();
    }
    (0..spec.cases.len())
        .filter(|&i| spec.cases[i].efficiency_pct.is_some())
        .filter(|&i| args.leave_out.is_empty() || args.leave_out.contains(&spec.cases[i].name))
        .collect()
}

/// The fit of every case, its statistics, and the leave-one-out fits asked for; `quiet`: no
/// line per fit; `fit_done` is called after each fit.
pub fn calibrate(
    spec: &CalibrateSpec,
    ev: &Evaluator,
    args: &Args,
    quiet: bool,
    fit_done: &dyn Fn(),
) -> Result<Calibration, Interrupted> {
    let n = spec.cases.len();
    let start: Vec<f64> = spec.parameters.iter().map(|p| p.fraction(p.start)).collect();
    let at = |u: &[f64]| -> Result<Vec<CaseRun>, Interrupted> {
        let x = fit::values(spec, u);
        ev.get(&(0..n).map(|i| (i, x.clone())).collect::<Vec<_>>(), None)
    };
    let before = at(&start)?;
    if !quiet {
        eprintln!("calibrate: fitting {} parameter(s) to {n} case(s)", spec.parameters.len());
    }
    let all = vec![true; n];
    let full = fit::fit(ev, &all, &start)?;
    fit_done();
    let after = at(&full.u)?;
    let statistics = fit::statistics(spec, &full);
    let mut left_out = Vec::new();
    {
        let chosen = left_out_cases(spec, args);
        for (k, &i) in chosen.iter().enumerate() {
            if !quiet {
                eprintln!("calibrate: leave out {} ({}/{})", spec.cases[i].name, k + 1, chosen.len());
            }
            let mut include = all.clone();
            include[i] = false;
            if !include.iter().any(|b| *b) {
                continue;
            }
            // from the same start as the fit of every case, not from that fit's answer: the
            // answer has seen the left-out case, and a fit started there stays there
            let f = fit::fit(ev, &include, &start)?;
            fit_done();
            let prediction = ev.get(&[(i, f.x.clone())], None)?.remove(0);
            left_out.push(LeftOut { case: i, fit: f, prediction });
        }
    }
    let work = crate::work::Work::sum(ev.all_runs().iter().map(|r| r.work));
    Ok(Calibration { fit: full, statistics, before, after, left_out, runs: ev.runs(), work })
}
