//! `softswitch sweep` and `softswitch merge`: parameter sweeps into efficiency maps.
//!
//! A sweep is read from the `[sweep]` table of a preset ([`spec`]), expanded into numbered
//! points (the cartesian product of each named sweep's axes), run in parallel ([`exec`]) with
//! every finished point appended to a journal ([`journal`]), and written out as CSV, JSON, a
//! summary and, through the front end's hook, plots ([`output`], [`crate::Front::sweep_plots`]). The outputs depend only on the journal's content,
//! so they are byte-identical whatever the thread count, after `--resume`, and after `merge`.
//! See `docs/sweep.md`.

pub mod breakdown;
pub mod check;
pub mod exec;
pub mod flat;
pub mod journal;
pub mod lock;
pub mod output;
pub mod progress;
pub mod spec;
pub mod table;

use crate::StudyError;
use crate::UsageError;
use journal::{Header, Records};
use rayon::prelude::*;
use softswitch_core::Case;
use spec::{BaseValue, Plan, Source, Target};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Version of the journal format (3: a simulated row whose report is not valid has status
/// `invalid`, where version 2 wrote `ok`, so a version 2 journal is not resumed or merged).
pub const JOURNAL_VERSION: u32 = 3;

/// Which quantity the x axis of a one-axis duty sweep (Fig 4.13) shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum XAxis {
    /// Fraction of the period the load port is open (Fig 4.13's axis).
    #[default]
    ControlValveDuty,
    /// Volume delivered to load over pump volume.
    FlowDuty,
    /// The command duty itself.
    CommandDuty,
}

/// What `softswitch sweep` is asked to do (the command line's flags, in the same words).
#[derive(Clone, Debug)]
pub struct Args {
    /// Preset file with a `[sweep]` table (or a sweep file that `extends` a preset).
    pub preset: PathBuf,
    /// Output folder (default: `out/sweep-<preset name>`).
    pub out: Option<PathBuf>,
    /// Worker threads (default: every core; more are capped at the cores there are).
    pub threads: Option<usize>,
    /// Run only the named sweep(s) of the file (repeatable).
    pub only: Vec<String>,
    /// Override a preset key for every point, in the key's units (repeatable).
    pub set: Vec<String>,
    /// X axis of the one-axis duty charts (Fig 4.13).
    pub x_axis: XAxis,
    /// At each point, find the command duty that gives this flow duty (0..1) and report it.
    pub target_flow_duty: Option<f64>,
    /// Tolerance on the flow duty for `--target-flow-duty` (absolute).
    pub target_tol: f64,
    /// Skip points already in the output folder's journal.
    pub resume: bool,
    /// Run the K-th of N deterministic shards (K = 0..N-1), e.g. `--shard 0/4`.
    pub shard: Option<String>,
    /// No progress output.
    pub quiet: bool,
    /// Instead of the sweep's outputs, check every simulated row against the converged reference
    /// (the thesis Euler solver at 1e-7 s) and write reference-check.csv/.md; exit code 3 if a row
    /// is outside the accuracy bar (docs/solver.md).
    pub check_reference: bool,
    /// Solver choice (`--solver`, `--dt`, `--rtol`, `--atol`). Sweeps run the adaptive solver
    /// unless `--solver`, `--set solver=...` or the preset's own `solver` key says otherwise;
    /// `euler` is exact thesis mode.
    pub solver: crate::SolverArgs,
}

impl Args {
    /// The `--set` overrides followed by the solver flags' assignments (so the flags win).
    pub fn overrides(&self) -> Vec<String> {
        self.set.iter().cloned().chain(self.solver.assignments().into_iter().map(|(_, s)| s)).collect()
    }
}

/// The solver of a sweep's base case in words.
pub fn solver_label(case: &Case) -> String {
    let s = &case.settings;
    match s.solver {
        softswitch_core::Solver::Euler => {
            format!("thesis explicit Euler, time step {} s", flat::fmt_f64(s.time_step))
        }
        softswitch_core::Solver::Adaptive => format!(
            "adaptive Rosenbrock ({}), rtol {}, atol {}",
            softswitch_core::solver::adaptive::DEFAULT_METHOD.name(),
            flat::fmt_f64(s.rtol),
            flat::fmt_f64(s.atol)
        ),
    }
}

/// What `softswitch merge` is asked to do.
#[derive(Clone, Debug)]
pub struct MergeArgs {
    /// Shard output folders to combine (all of one sweep, or all of one robust study).
    pub dirs: Vec<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
    /// X axis of the one-axis duty charts (Fig 4.13) of a sweep (a robust study has none).
    pub x_axis: XAxis,
    /// No messages.
    pub quiet: bool,
}

/// Some points failed; their errors are in the outputs. Exit code 3.
#[derive(Debug)]
pub struct PointsFailed {
    /// Failed rows.
    pub failed: usize,
    /// All rows.
    pub rows: usize,
    /// Output folder.
    pub out: PathBuf,
}

impl fmt::Display for PointsFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} of {} rows failed; see the `status` and `error` columns of {}",
            self.failed,
            self.rows,
            self.out.join("points.csv").display()
        )
    }
}

impl std::error::Error for PointsFailed {}

/// Exit code when some points failed.
pub const EXIT_POINTS_FAILED: i32 = 3;

fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}

/// Parse `K/N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or(format!("--shard expects K/N (e.g. 0/4), got \"{s}\""))?;
    let k: usize = k.trim().parse().map_err(|_| format!("--shard: K must be a whole number, got \"{k}\""))?;
    let n: usize = n.trim().parse().map_err(|_| format!("--shard: N must be a whole number, got \"{n}\""))?;
    if n == 0 || k >= n {
        return Err(format!("--shard {k}/{n}: need 0 <= K < N"));
    }
    Ok((k, n))
}

/// Build the plan of a sweep from the command line: load the preset, read its `[sweep]` table,
/// check every axis. Errors are usage errors (exit code 2) naming file, line, key and range.
pub fn build_plan(args: &Args) -> Result<(Plan, Case), StudyError> {
    let preset = softswitch_core::preset::load(&args.preset)?;
    let mut base = base_case(&preset, &args.set)?;
    args.solver.apply(&mut base)?;
    let plan = prepare(&Request {
        preset: &preset,
        source: &args.preset.display().to_string(),
        base: &base,
        overrides: args.overrides(),
        table: None,
        only: &args.only,
        target_flow_duty: args.target_flow_duty,
        target_tol: args.target_tol,
    })?;
    Ok((plan, base))
}

/// The base case of a sweep: the preset's case with the adaptive solver unless the preset
/// chooses, then the `--set` overrides (which may choose the solver too).
pub fn base_case(preset: &softswitch_core::preset::Preset, sets: &[String]) -> Result<Case, StudyError> {
    let mut base = preset.case_preferring(softswitch_core::Solver::Adaptive);
    softswitch_core::preset::apply_overrides(&mut base, sets)?;
    Ok(base)
}

/// What a sweep is asked to run, by the command line or a library caller.
pub struct Request<'a> {
    /// The loaded preset.
    pub preset: &'a softswitch_core::preset::Preset,
    /// The preset file as given (recorded in the plan).
    pub source: &'a str,
    /// The base case every point starts from ([`base_case`] and the solver flags).
    pub base: &'a Case,
    /// The overrides the base case was built with, in order (recorded in the plan).
    pub overrides: Vec<String>,
    /// A `[sweep]` table to run instead of the preset's own, with the name its errors cite.
    pub table: Option<(toml::Table, String)>,
    /// Run only these named sweeps (all when empty).
    pub only: &'a [String],
    /// Find the command duty giving this flow duty at every point.
    pub target_flow_duty: Option<f64>,
    /// Tolerance on the flow duty of `target_flow_duty`.
    pub target_tol: f64,
}

/// Expand a request into the plan of its points: read the `[sweep]` table and check every axis.
/// Errors are usage errors naming file, line, key and range.
pub fn prepare(req: &Request) -> Result<Plan, StudyError> {
    let preset = req.preset;
    let base = req.base;
    let (table, file_name, text) = match &req.table {
        Some((t, name)) => (t.clone(), name.clone(), String::new()),
        None => {
            let file = preset.chain.first().cloned().unwrap_or_else(|| PathBuf::from(req.source));
            let table = preset.sweep.clone().ok_or_else(|| {
                usage(format!("{}: no [sweep] table (see docs/sweep.md for the format)", file.display()))
            })?;
            (table, file.display().to_string(), std::fs::read_to_string(&file).unwrap_or_default())
        }
    };
    let src = Source { file: &file_name, text: &text };
    let circuit_override = req.overrides.iter().rev().find(|o| crate::assigns(o, "circuit"));
    let mut sweeps = spec::parse(&table, &src, base, req.only, circuit_override.map(String::as_str))?;
    // the overrides size every circuit the run simulates (a passive key needs a passive chamber in one)
    let mut run: Vec<softswitch_core::params::Circuit> = Vec::new();
    for s in &sweeps {
        for a in &s.circuits {
            if let Some(c) = a.circuit(base.circuit.held_at().unwrap_or(0.0)) {
                if !run.contains(&c) {
                    run.push(c);
                }
            }
        }
    }
    softswitch_core::preset::check_overrides_apply(&req.overrides, &run)?;
    let mut first = 0usize;
    for s in &mut sweeps {
        s.first_point = first;
        first += s.points;
    }
    let target = match req.target_flow_duty {
        Some(x) => {
            if !(x > 0.0 && x < 1.0) {
                return Err(usage(format!("--target-flow-duty {x}: allowed 0 < X < 1")).into());
            }
            if !(req.target_tol > 0.0 && req.target_tol < 0.1) {
                return Err(usage(format!("--target-tol {}: allowed 0 < TOL < 0.1", req.target_tol)).into());
            }
            if let Some(s) = sweeps.iter().find(|s| s.axes.iter().any(|a| a.key == "duty")) {
                return Err(usage(format!(
                    "--target-flow-duty sets the command duty at each point, but sweep `{}` has `duty` as an axis",
                    s.name
                ))
                .into());
            }
            Some(Target::new(x, req.target_tol))
        }
        None => None,
    };
    let mut plan = Plan {
        version: JOURNAL_VERSION,
        preset: preset.name.clone(),
        source: req.source.to_string(),
        sweeps,
        base: Vec::new(),
        solver: solver_label(base),
        time_step_s: base.settings.time_step,
        max_periods: base.settings.max_periods,
        steady_tolerance: base.settings.steady_tolerance,
        base_case: softswitch_core::preset::to_toml(base, ""),
        target,
        overrides: req.overrides.clone(),
        columns: Vec::new(),
        total_points: first,
    };
    let keys = plan.axis_keys();
    for k in keys.iter().map(String::as_str).chain(["lock_open_travel_mm", "duty", "period_s"]) {
        if plan.base.iter().any(|b| b.key == k) {
            continue;
        }
        if let Some(s) = softswitch_core::keys::spec(k) {
            plan.base.push(BaseValue { key: k.to_string(), value: spec::tidy((s.get)(base) / s.scale) });
        }
    }
    // an optional figure group's columns when any point can have its option on
    let turned_on =
        |key: &str| plan.sweeps.iter().any(|s| s.set.iter().any(|(k, _)| k == key)) || keys.iter().any(|k| k == key);
    let optional = exec::Optional {
        as_measured: base.params.rig.instrument.enabled || turned_on("instrument"),
        load_line: base.params.rig.load_line.enabled || turned_on("load_line"),
        // the circuits' own component lists: a second locking switch brings its columns
        second_switch: plan
            .sweeps
            .iter()
            .any(|s| s.circuits.iter().filter_map(|a| a.circuit(0.0)).any(|c| c.components().second_switch)),
    };
    plan.columns = exec::columns(&keys, plan.target.is_some(), optional);
    Ok(plan)
}

/// Refuse a journal of another format version (a version 2 journal wrote `ok` for rows that
/// are `invalid` now): a usage error naming the folder.
fn older_journal(header: &Header, dir: &Path, command: &str) -> anyhow::Result<()> {
    let v = header.plan.version;
    if v == JOURNAL_VERSION {
        return Ok(());
    }
    Err(usage(format!(
        "{command}: {} is a sweep journal of format version {v}, this softswitch reads version {JOURNAL_VERSION} \
         (since version 3 a row whose report is not valid has status `invalid`); run that sweep again",
        journal::path(dir).display()
    )))
}

/// Serialise the plan into the journal header and read it back: every output is then written
/// from the same parsed values, whether the points were just run, resumed or merged.
fn canonical(header: &Header) -> anyhow::Result<(Header, String)> {
    let line = serde_json::to_string(header)?;
    let back: Header = serde_json::from_str(&line)?;
    Ok((back, line))
}

/// Run `sweep`.
pub fn run(args: &Args, front: &dyn crate::Front) -> Result<(), StudyError> {
    if args.check_reference {
        return check::run(args, front);
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose().map_err(usage)?;
    let (plan, base) = build_plan(args)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/sweep-{}", plan.preset)));
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    // held until this function returns, whatever the outcome (removed on Ctrl-C too)
    let _lock = lock::Lock::acquire(&out, "sweep")?;
    let (header, header_line) = canonical(&Header { plan, shard })?;
    let plan = &header.plan;
    let mine: Vec<usize> = (0..plan.total_points).filter(|p| shard.is_none_or(|(k, n)| p % n == k)).collect();

    let mut done = Records::new();
    if args.resume && journal::path(&out).exists() {
        let loaded = journal::read(&out)?;
        older_journal(&loaded.header, &out, "--resume")?;
        if loaded.header_line != header_line {
            return Err(usage(format!(
                "--resume: {} was written for a different sweep (preset, axes, flags or shard differ); \
                 remove it or choose another --out",
                journal::path(&out).display()
            ))
            .into());
        }
        if let Some(n) = loaded.cut {
            eprintln!(
                "resume: dropped line {n} of {}, cut by an interruption; its point runs again",
                journal::path(&out).display()
            );
        }
        done = loaded.records;
    }
    let todo: Vec<usize> = mine.iter().copied().filter(|p| !done.contains_key(p)).collect();
    if !args.quiet {
        let what = match shard {
            Some((k, n)) => format!(" (shard {k}/{n})"),
            None => String::new(),
        };
        eprintln!(
            "sweep {}{what}: {} points, {} to run ({} already done), {} thread(s){}",
            plan.preset,
            mine.len(),
            todo.len(),
            mine.len() - todo.len(),
            crate::runner::capped(args.threads.unwrap_or(0)),
            match &plan.target {
                Some(t) => format!(
                    "; finding the duty for flow duty {} to within {}",
                    flat::fmt_f64(t.flow_duty),
                    flat::fmt_f64(t.tolerance)
                ),
                None => String::new(),
            }
        );
    }
    let writer = Mutex::new(journal::Writer::create(&out, &header_line, &done)?);
    let progress = progress::Progress::new(todo.len() as u64, args.quiet, front);
    let results = Mutex::new(done);
    let io_error: Mutex<Option<std::io::Error>> = Mutex::new(None);
    let pool = crate::runner::pool(args.threads.unwrap_or(0))?;
    pool.install(|| {
        todo.par_iter().for_each(|&p| {
            let rows = exec::rows_of(plan, &exec::compute_point(plan, &base, p));
            if let Ok(mut w) = writer.lock() {
                if let Err(e) = w.append(p, &rows) {
                    if let Ok(mut slot) = io_error.lock() {
                        slot.get_or_insert(e);
                    }
                }
            }
            if let Ok(mut r) = results.lock() {
                r.insert(p, rows);
            }
            progress.inc();
        })
    });
    progress.finish();
    if let Some(e) = io_error.into_inner().ok().flatten() {
        return Err(anyhow::anyhow!("cannot write the journal in {}: {e}", out.display()).into());
    }
    let records = results.into_inner().map_err(|_| anyhow::anyhow!("a worker panicked"))?;
    journal::write_sorted(&out, &header_line, &records)?;
    Ok(finish(plan, &records, &out, args.x_axis, shard.is_none(), args.quiet, front)?)
}

/// Compute `points` on `pool` without a journal (benchmarks, library use).
pub fn compute_all(plan: &Plan, base: &Case, points: &[usize], pool: &rayon::ThreadPool) -> Records {
    compute_until(plan, base, points, pool, &|| false)
}

/// [`compute_all`] that starts no more points once `stop()` is true (e.g. after Ctrl-C in a
/// caller) and stops the runs under way: the points finished by then, the same rows as
/// `compute_all` gives for them (a point cut short is left out).
pub fn compute_until(
    plan: &Plan,
    base: &Case,
    points: &[usize],
    pool: &rayon::ThreadPool,
    stop: &(dyn Fn() -> bool + Sync),
) -> Records {
    pool.install(|| {
        points
            .par_iter()
            .filter_map(|&p| {
                if stop() {
                    None
                } else {
                    exec::compute_point_until(plan, base, p, stop, None).map(|r| (p, exec::rows_of(plan, &r)))
                }
            })
            .collect::<Vec<_>>()
    })
    .into_iter()
    .collect()
}

/// Write the outputs of finished points, say how many rows are invalid (one line on stderr, also
/// with `--quiet`; the exit code stays 0) and report failures (exit code 3).
fn finish(
    plan: &Plan,
    records: &Records,
    out: &Path,
    x_axis: XAxis,
    full: bool,
    quiet: bool,
    front: &dyn crate::Front,
) -> anyhow::Result<()> {
    let table = output::Table::new(plan, records);
    output::write_csv(&table, &out.join("points.csv"))?;
    output::write_json(&table, &out.join("points.json"))?;
    if full {
        output::write_summary(&table, x_axis, &out.join("summary.md"))?;
        breakdown::write_csvs(&table, out)?;
        front.sweep_plots(&table, x_axis, out)?;
    }
    if !quiet {
        eprintln!("wrote {} rows to {}", table.rows.len(), out.display());
    }
    let invalid = table.rows.iter().filter(|r| r.status == exec::Status::Invalid).count();
    if invalid > 0 {
        eprintln!(
            "{invalid} {} invalid: see the status and warnings columns of {}",
            if invalid == 1 { "row" } else { "rows" },
            out.join("points.csv").display()
        );
    }
    let failed = table.rows.iter().filter(|r| r.status == exec::Status::Failed).count();
    if failed > 0 {
        return Err(anyhow::Error::new(PointsFailed { failed, rows: table.rows.len(), out: out.to_path_buf() }));
    }
    Ok(())
}

/// Refuse a merge `--out` that is one of the shard folders `dirs`: the merged journal would
/// replace that shard's own (sweep and robust merges).
pub fn refuse_out_among(dirs: &[PathBuf], out: &Path) -> Result<(), StudyError> {
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    };
    if let Some(d) = dirs.iter().find(|d| same(d, out)) {
        return Err(usage(format!(
            "merge: --out {} is one of the shard folders to merge ({}): its journal would be overwritten; \
             choose another --out",
            out.display(),
            d.display()
        ))
        .into());
    }
    Ok(())
}

/// Run `merge`.
pub fn merge(args: &MergeArgs, front: &dyn crate::Front) -> Result<(), StudyError> {
    refuse_out_among(&args.dirs, &args.out)?;
    let mut header_line: Option<String> = None;
    let mut plan: Option<Plan> = None;
    let mut records = Records::new();
    // the folder (index in args.dirs) each point came from
    let mut from: std::collections::BTreeMap<usize, usize> = Default::default();
    for (i, d) in args.dirs.iter().enumerate() {
        let loaded = journal::read(d).map_err(|e| usage(format!("merge: {e}")))?;
        older_journal(&loaded.header, d, "merge")?;
        if let Some(n) = loaded.cut {
            return Err(usage(format!(
                "merge: line {n} of {} was cut by an interruption; finish that shard with --resume first",
                journal::path(d).display()
            ))
            .into());
        }
        let whole = Header { plan: loaded.header.plan.clone(), shard: None };
        let (whole, line) = canonical(&whole)?;
        match &header_line {
            Some(h) if h != &line => {
                return Err(usage(format!(
                    "merge: {} belongs to a different sweep than {}",
                    d.display(),
                    args.dirs[0].display()
                ))
                .into());
            }
            Some(_) => {}
            None => {
                header_line = Some(line);
                plan = Some(whole.plan);
            }
        }
        for (p, rows) in loaded.records {
            if let Some(first) = records.get(&p) {
                if *first != rows {
                    return Err(usage(format!(
                        "merge: point {p} is in {} and in {} with different results",
                        args.dirs[from[&p]].display(),
                        d.display()
                    ))
                    .into());
                }
            }
            from.insert(p, i);
            records.insert(p, rows);
        }
    }
    let (Some(plan), Some(header_line)) = (plan, header_line) else {
        return Err(usage("merge: no folders given").into());
    };
    let missing: Vec<usize> = (0..plan.total_points).filter(|p| !records.contains_key(p)).collect();
    if !missing.is_empty() {
        let first: Vec<String> = missing.iter().take(10).map(|p| p.to_string()).collect();
        return Err(usage(format!(
            "merge: {} of {} points missing (first: {}); run the missing shards (or --resume them) first",
            missing.len(),
            plan.total_points,
            first.join(", ")
        ))
        .into());
    }
    std::fs::create_dir_all(&args.out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", args.out.display()))?;
    let _lock = lock::Lock::acquire(&args.out, "merge")?;
    journal::write_sorted(&args.out, &header_line, &records)?;
    Ok(finish(&plan, &records, &args.out, args.x_axis, true, args.quiet, front)?)
}
