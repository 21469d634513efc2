//! `softswitch robust FILE`: the spread of a design's coverage of an operating window over
//! builds drawn from its tolerances, and over wear (docs/robust.md).
//!
//! The study is read from the `[tolerances]`, `[wear]` and `[robust]` tables of a preset
//! ([`spec`]) and the windows of `[optimize.window.NAME]` (the optimize window parser); the
//! builds are drawn up front from the seed ([`sample`]); every run (the nominal design, each
//! build, the one-at-a-time cases, each wear value) is scored over the windows exactly as
//! `optimize` scores a design ([`crate::optimize::eval::score`]), runs in parallel and journaled;
//! the outputs are written from the results in run order ([`report`]), so they are the same bytes
//! whatever the thread count, after `--resume`, and after `--shard K/N` runs combined by
//! `softswitch merge` ([`merge`], which rebuilds the study from the journal header alone).

pub mod report;
pub mod sample;
pub mod spec;

use crate::StudyError;
use crate::UsageError;
use crate::optimize::eval::{Memory, WindowRows, run_windows_until, score};
use crate::optimize::figures::PointRow;
use crate::optimize::spec::Spec as EvalSpec;
use crate::runner::{Interrupted, Stop};
use crate::window::Window;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use softswitch_core::Case;
use softswitch_core::keys::spec as key_spec;
use spec::RobustSpec;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Version of the robust journal format (2: every run but the nominal design's starts its duty
/// searches from the nominal's found duties, so a version-1 journal's rows were found otherwise).
pub const JOURNAL_VERSION: u32 = 2;

/// Arguments of `softswitch robust`.
#[derive(Clone, Debug, Default)]
pub struct Args {
    /// Preset file with `[tolerances]` (and optional `[wear]`, `[robust]`, `[optimize.window.NAME]`).
    pub preset: PathBuf,
    /// Builds to draw (default: the file's `[robust] draws`, else 64).
    pub draws: Option<usize>,
    /// Seed of the Sobol scramble (default: the file's `[robust] seed`, else 1).
    pub seed: Option<u32>,
    /// Output folder (default: `out/robust-<preset name>`).
    pub out: Option<PathBuf>,
    /// Worker threads (default: every core; more are capped at the cores there are); the outputs do not depend on it.
    pub threads: Option<usize>,
    /// Keep the runs already in the output folder's journal, run the rest.
    pub resume: bool,
    /// Run only the runs with index mod N = K (K = 0..N-1), e.g. `--shard 0/4`, writing only the
    /// journal; `softswitch merge` combines the shards into the outputs of an unsharded run.
    pub shard: Option<String>,
    /// No progress output.
    pub quiet: bool,
    /// Take the windows `[optimize.window.NAME]` from this file instead (e.g. presets/optimize/window.toml).
    pub window: Option<PathBuf>,
    /// Override a preset key for every run, in the key's units (repeatable).
    pub set: Vec<String>,
    /// Solver choice, as for `sweep` (adaptive unless said otherwise).
    pub solver: crate::SolverArgs,
}

fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}

/// What one run is.
#[derive(Clone, Debug, PartialEq)]
pub enum RunKind {
    /// The design at its nominal values.
    Nominal,
    /// Build `i` (its values in [`Study::draws`]).
    Build(usize),
    /// One-at-a-time: tolerance `key` (index) at its `case`-th edge ([`spec::Tolerance::edges`]).
    Edge {
        /// Index of the tolerance.
        key: usize,
        /// Index of the edge.
        case: usize,
    },
    /// The nominal design with the wear key at its `i`-th value.
    Wear(usize),
}

/// One run: a design case scored over every window.
#[derive(Clone, Debug)]
pub struct Run {
    /// What it is.
    pub kind: RunKind,
    /// The case.
    pub case: Case,
}

/// A loaded study.
#[derive(Clone, Debug)]
pub struct Study {
    /// Tolerances, wear, settings.
    pub spec: RobustSpec,
    /// The windows and constraints, in the form `optimize` scores.
    pub eval: EvalSpec,
    /// The nominal design (overrides and solver applied).
    pub base: Case,
    /// Preset name.
    pub name: String,
    /// Builds drawn: `draws[build][tolerance]`, key units.
    pub draws: Vec<Vec<f64>>,
    /// Seed used.
    pub seed: u32,
    /// Every run, in output order: nominal, builds, one-at-a-time edges, wear values.
    pub runs: Vec<Run>,
}

/// Load the preset, its study tables and its windows. Errors are usage errors (exit code 2).
pub fn load(args: &Args) -> Result<Study, StudyError> {
    let path = &args.preset;
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| usage(format!("{file}: cannot read preset: {e}")))?;
    let stripped = crate::tables::strip_tables(&text, &["optimize", "tolerances", "wear", "robust"]);
    let preset = crate::optimize::load_preset_text(path, stripped)?;
    let overrides: Vec<String> =
        args.set.iter().cloned().chain(args.solver.assignments().into_iter().map(|(_, s)| s)).collect();
    let mut base = crate::sweep::base_case(&preset, &args.set)?;
    args.solver.apply(&mut base)?;
    let whole = softswitch_core::preset::parse_table(&file, &text)?;
    crate::optimize::spec::check_circuit(&file, &text, &preset, &base, &overrides)?;
    let windows = match &args.window {
        Some(wp) => {
            let wfile = wp.display().to_string();
            let wtext =
                std::fs::read_to_string(wp).map_err(|e| usage(format!("--window {wfile}: cannot read: {e}")))?;
            let wwhole = softswitch_core::preset::parse_table(&wfile, &wtext)?;
            let opt = wwhole.get("optimize").and_then(|o| o.as_table()).ok_or_else(|| {
                usage(format!("--window {wfile}: no [optimize.window.NAME] table (see docs/optimize.md)"))
            })?;
            crate::window::parse_windows(&wfile, &wtext, &preset, &base, &overrides, opt)?
        }
        None => {
            let Some(opt) = whole.get("optimize").and_then(|o| o.as_table()) else {
                return Err(usage(format!(
                    "{file}: no operating window: add `[optimize.window.NAME]` with `axes` (docs/optimize.md), or \
                     give --window FILE"
                ))
                .into());
            };
            if let Some(k) = opt.keys().find(|k| *k != "window") {
                return Err(softswitch_core::preset::PresetError {
                    file: file.clone(),
                    line: crate::tables::line_of(&text, "optimize", k),
                    key: Some(format!("optimize.{k}")),
                    message: "robust reads only the windows `[optimize.window.NAME]` of an [optimize] table".into(),
                }
                .into());
            }
            crate::window::parse_windows(&file, &text, &preset, &base, &overrides, opt)?
        }
    };
    let spec = spec::parse(&file, &text, &whole, &base, &windows)?;
    let draws_n = args.draws.unwrap_or(spec.draws);
    if !(1..=spec::MAX_DRAWS).contains(&draws_n) {
        return Err(usage(format!("--draws {draws_n}: allowed 1..{}", spec::MAX_DRAWS)).into());
    }
    let seed = args.seed.unwrap_or(spec.seed);
    Ok(assemble(spec, windows, base, &preset.name, draws_n, seed))
}

/// The study of `spec` over `windows` around the design `base`: the builds drawn from the seed
/// and every run in output order (shared by [`load`] and the merge's [`rebuild`]).
fn assemble(spec: RobustSpec, windows: Vec<Window>, base: Case, name: &str, draws_n: usize, seed: u32) -> Study {
    let eval = eval_spec(&spec, windows, name);
    let draws = sample::draw(&spec.tolerances, draws_n, seed);
    let mut runs = vec![Run { kind: RunKind::Nominal, case: base }];
    for (b, values) in draws.iter().enumerate() {
        let mut c = base;
        for (t, &x) in spec.tolerances.iter().zip(values) {
            sample::with_value(&mut c, &t.key, Some(t.nominal), x);
        }
        runs.push(Run { kind: RunKind::Build(b), case: c });
    }
    for (k, t) in spec.tolerances.iter().enumerate() {
        for (i, (_, x)) in t.edges().iter().enumerate() {
            let mut c = base;
            sample::with_value(&mut c, &t.key, Some(t.nominal), *x);
            runs.push(Run { kind: RunKind::Edge { key: k, case: i }, case: c });
        }
    }
    if let Some(w) = &spec.wear {
        let nominal = key_spec(&w.key).map(|s| crate::sweep::spec::tidy((s.get)(&base) / s.scale));
        for (i, &x) in w.values.iter().enumerate() {
            let mut c = base;
            sample::with_value(&mut c, &w.key, nominal, x);
            runs.push(Run { kind: RunKind::Wear(i), case: c });
        }
    }
    Study { spec, eval, base, name: name.to_string(), draws, seed, runs }
}

/// The windows and constraints in the form `optimize` scores (no variables).
fn eval_spec(spec: &RobustSpec, windows: Vec<Window>, name: &str) -> EvalSpec {
    EvalSpec {
        title: format!("robustness of {name}"),
        variables: Vec::new(),
        windows,
        budget: 0,
        seed: 0,
        efficiency_weight: 0.5,
        margin_weight: 0.5,
        max_peak_switch_pressure_mpa: spec.max_peak_switch_pressure_mpa,
        max_piston_travel_mm: spec.max_piston_travel_mm,
        initial_step: 0.3,
        duty_memory: false,
        text: String::new(),
        objective: crate::optimize::spec::Objective::Nominal,
        wear: None,
        robust_text: String::new(),
        // robust refuses a circuit without a moving locking soft switch (`check_circuit`)
        judges_unlock: true,
    }
}

/// The journal's first line: everything the results depend on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always `robust` (tells the journal from a sweep's or optimize's).
    pub study: String,
    /// Journal format.
    pub version: u32,
    /// The preset file as given.
    pub preset: String,
    /// The `[tolerances]`, `[wear]`, `[robust]` tables.
    pub spec: String,
    /// The nominal design (with overrides and solver).
    pub base_case: String,
    /// Overrides.
    pub overrides: Vec<String>,
    /// Each window's plan.
    pub windows: Vec<(String, crate::sweep::spec::Plan)>,
    /// Seed.
    pub seed: u32,
    /// Builds drawn.
    pub draws: usize,
    /// `(K, N)` for a shard (`--shard K/N`); not written for a whole study, so its header line is
    /// the one written before shards existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<(usize, usize)>,
}

/// The journal header of `study`, loaded from the preset file `preset` (as given), for `shard`.
fn header_of(study: &Study, preset: &str, shard: Option<(usize, usize)>) -> Header {
    Header {
        study: "robust".into(),
        version: JOURNAL_VERSION,
        preset: preset.to_string(),
        spec: study.spec.text.clone(),
        base_case: softswitch_core::preset::to_toml(&study.base, ""),
        overrides: study.eval.windows.first().map(|w| w.plan.overrides.clone()).unwrap_or_default(),
        windows: study.eval.windows.iter().map(|w| (w.name.clone(), w.plan.clone())).collect(),
        seed: study.seed,
        draws: study.draws.len(),
        shard,
    }
}

/// `K/N`, or `none` for a whole study.
fn shard_text(shard: Option<(usize, usize)>) -> String {
    shard.map_or("none".into(), |(k, n)| format!("{k}/{n}"))
}

/// What differs between two headers, each item saying `have`'s value and `want`'s (`other`
/// names `want`, e.g. `this run`); the header text itself when no field does.
fn differences(have: &Header, want: &Header, other: &str) -> Vec<String> {
    let mut differ = Vec::new();
    if have.study != want.study {
        differ.push(format!("study {:?} ({other}: {:?})", have.study, want.study));
    }
    if have.version != want.version {
        differ.push(format!("format version {} ({other}: {})", have.version, want.version));
    }
    if have.preset != want.preset {
        differ.push(format!("preset {:?} ({other}: {:?})", have.preset, want.preset));
    }
    if have.spec != want.spec {
        differ.push("the [tolerances]/[wear]/[robust] tables".into());
    }
    if have.base_case != want.base_case || have.overrides != want.overrides {
        differ.push("the design (preset keys, overrides or solver)".into());
    }
    if have.windows != want.windows {
        differ.push("the windows".into());
    }
    if have.seed != want.seed {
        differ.push(format!("seed {} ({other}: {})", have.seed, want.seed));
    }
    if have.draws != want.draws {
        differ.push(format!("draws {} ({other}: {})", have.draws, want.draws));
    }
    if have.shard != want.shard {
        differ.push(format!("shard {} ({other}: {})", shard_text(have.shard), shard_text(want.shard)));
    }
    if differ.is_empty() {
        differ.push("its header text".into());
    }
    differ
}

/// One finished run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Run index (the order of [`Study::runs`]).
    pub run: usize,
    /// Its window rows as the journal keeps them, the sweep's cells: `rows[window][point]`.
    pub rows: TextRows,
}

/// Window rows as text, `rows[window][point][column]`: how a robust journal keeps a run.
pub type TextRows = Vec<Vec<Vec<String>>>;

/// The text of typed rows (their cells), for the journal.
fn text_of(rows: &WindowRows) -> TextRows {
    rows.iter().map(|w| w.iter().map(|r| r.cells.clone()).collect()).collect()
}

/// The typed rows of a journal's text rows, window `w`'s read against `windows[w]`'s plan by
/// the one reader of cells ([`PointRow::from_cells`]).
fn typed_of(windows: &[(String, crate::sweep::spec::Plan)], rows: TextRows) -> WindowRows {
    rows.into_iter()
        .enumerate()
        .map(|(w, r)| match windows.get(w) {
            Some((_, plan)) => r.into_iter().map(|cells| PointRow::from_cells(plan, cells)).collect(),
            None => Vec::new(),
        })
        .collect()
}

/// The journal line of a run, with the SHA-256 of the header line and the entry (as optimize's).
fn entry_line(header_line: &str, e: &Entry) -> String {
    let json = serde_json::to_string(e).unwrap_or_default();
    format!("{{\"sha256\":\"{}\",\"entry\":{json}}}", crate::optimize::entry_digest(header_line, &json))
}

fn parse_entry_line(header_line: &str, line: &str) -> Result<Entry, String> {
    let rest = line.strip_prefix("{\"sha256\":\"").ok_or("not a run line (no sha256 field first)")?;
    let (digest, rest) = rest.split_at_checked(64).ok_or("not a run line (short sha256)")?;
    let json = rest
        .strip_prefix("\",\"entry\":")
        .and_then(|r| r.strip_suffix('}'))
        .ok_or("not a run line (no entry after the sha256)")?;
    let entry: Entry = serde_json::from_str(json).map_err(|e| e.to_string())?;
    if crate::optimize::entry_digest(header_line, json) != digest {
        return Err(format!("run {}'s sha256 does not match its text: edited, or from another run", entry.run));
    }
    Ok(entry)
}

/// The journal file of a folder.
pub fn journal_path(out: &Path) -> PathBuf {
    out.join("journal.jsonl")
}

/// A robust journal as read from a folder: its header, the header's exact line and the text.
struct Journal {
    path: PathBuf,
    header: Header,
    header_line: String,
    text: String,
}

/// Read the journal of `dir` and its header. A missing file, a sweep's or optimize's journal or
/// a first line that is not a robust header is a usage error worded by `refuse(file, why)`.
fn open_journal(dir: &Path, refuse: &dyn Fn(&Path, String) -> anyhow::Error) -> anyhow::Result<Journal> {
    let path = journal_path(dir);
    let text = std::fs::read_to_string(&path).map_err(|e| refuse(&path, format!("cannot read it: {e}")))?;
    let first = text.lines().next().unwrap_or_default().to_string();
    let value: serde_json::Value = serde_json::from_str(&first)
        .map_err(|e| refuse(&path, format!("the first line is not a journal header ({e})")))?;
    if value.get("plan").is_some() {
        return Err(refuse(&path, "this is a sweep journal (written by `softswitch sweep`)".into()));
    }
    if value.get("method").is_some() {
        return Err(refuse(&path, "this is an optimize journal (written by `softswitch optimize`)".into()));
    }
    let header: Header = serde_json::from_value(value)
        .map_err(|e| refuse(&path, format!("the first line is not a robust journal header ({e})")))?;
    Ok(Journal { path, header, header_line: first, text })
}

impl Journal {
    /// The finished runs and the line number of a last line cut by an interruption (dropped).
    /// A line that does not check out (sha256, run in `0..runs` and in the journal's shard, not
    /// repeated) is a usage error naming the file and line.
    fn entries(&self, runs: usize) -> anyhow::Result<(BTreeMap<usize, WindowRows>, Option<usize>)> {
        let complete = self.text.ends_with('\n');
        let lines: Vec<&str> = self.text.lines().collect();
        let mut done = BTreeMap::new();
        let mut cut = None;
        for (i, l) in lines.iter().enumerate().skip(1) {
            let n = i + 1;
            let corrupt = |why: String| usage(format!("{}:{n}: corrupt robust journal: {why}", self.path.display()));
            match parse_entry_line(&self.header_line, l) {
                Ok(e) if self.header.shard.is_some_and(|(k, m)| e.run % m != k) => {
                    return Err(corrupt(format!(
                        "run {} does not belong to shard {}",
                        e.run,
                        shard_text(self.header.shard)
                    )));
                }
                Ok(e) if e.run < runs && !done.contains_key(&e.run) => {
                    done.insert(e.run, typed_of(&self.header.windows, e.rows));
                }
                Ok(e) => return Err(corrupt(format!("run {} is out of range or repeated", e.run))),
                Err(_) if n == lines.len() && !complete => cut = Some(n),
                Err(e) => return Err(corrupt(e)),
            }
        }
        Ok((done, cut))
    }
}

/// Read the journal of `out` for `--resume` of the run whose header is `expected`: the runs
/// finished and the line of a cut last line. Another run's (or shard's) journal, a sweep's or
/// optimize's, or a bad line is a usage error naming the file, the line and what differs.
fn read_journal(
    out: &Path,
    expected: &Header,
    runs: usize,
) -> anyhow::Result<(BTreeMap<usize, WindowRows>, Option<usize>)> {
    let refuse = |path: &Path, why: String| {
        usage(format!(
            "--resume: {}:1: {why}; expected the journal of this robust run (delete it to start again, or choose \
             another --out)",
            path.display()
        ))
    };
    let j = open_journal(out, &refuse)?;
    if j.header_line != serde_json::to_string(expected)? {
        let differ = differences(&j.header, expected, "this run");
        return Err(refuse(&j.path, format!("written for a different run: {} differ", differ.join(", "))));
    }
    j.entries(runs)
}

/// Write the journal of the finished runs `done`, in run order (the same bytes whatever the
/// threads, resumes or shards), atomically: a temporary file, then a rename.
fn write_journal(out: &Path, header_line: &str, done: &BTreeMap<usize, WindowRows>) -> anyhow::Result<()> {
    let mut text = format!("{header_line}\n");
    for (run, rows) in done {
        text.push_str(&entry_line(header_line, &Entry { run: *run, rows: text_of(rows) }));
        text.push('\n');
    }
    let tmp = out.join("journal.jsonl.tmp");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, journal_path(out)))
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", journal_path(out).display()))
}

/// Run `robust`.
pub fn run(args: &Args, front: &dyn crate::Front) -> Result<(), StudyError> {
    run_until(args, &crate::runner::never, front).map(|_| ())
}

/// Run `robust` until `stop()` (the Python package's Ctrl-C): the output folder, or an
/// [`Interrupted`] error once stopped, the runs finished by then kept in the journal.
pub fn run_until(args: &Args, stop: Stop, front: &dyn crate::Front) -> Result<PathBuf, StudyError> {
    let started = Instant::now();
    let shard = args.shard.as_deref().map(crate::sweep::parse_shard).transpose().map_err(usage)?;
    let study = load(args)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/robust-{}", study.name)));
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let _lock = crate::sweep::lock::Lock::acquire(&out, "robust")?;
    let header = header_of(&study, &args.preset.display().to_string(), shard);
    let header_line = serde_json::to_string(&header)?;
    let mine: Vec<usize> = (0..study.runs.len()).filter(|i| shard.is_none_or(|(k, n)| i % n == k)).collect();
    let mut done = BTreeMap::new();
    if args.resume && journal_path(&out).exists() {
        let (d, cut) = read_journal(&out, &header, study.runs.len())?;
        if let Some(n) = cut {
            eprintln!(
                "resume: dropped line {n} of {}, cut by an interruption; it runs again",
                journal_path(&out).display()
            );
        }
        done = d;
    }
    write_journal(&out, &header_line, &done)?;
    let journal = Mutex::new(std::fs::OpenOptions::new().append(true).open(journal_path(&out))?);
    let todo: Vec<usize> = mine.iter().copied().filter(|i| !done.contains_key(i)).collect();
    let points: usize = study.eval.windows.iter().map(|w| w.plan.total_points).sum();
    let threads = crate::runner::capped(args.threads.unwrap_or(0));
    if !args.quiet {
        let what = shard.map_or(String::new(), |(k, n)| format!(" (shard {k}/{n}: {} of them)", mine.len()));
        eprintln!(
            "robust {}: {} toleranced keys, {} builds, {} runs in all{what} ({} in the journal), {} window(s) \
             ({points} points), seed {}, {threads} thread(s)",
            study.name,
            study.spec.tolerances.len(),
            study.draws.len(),
            study.runs.len(),
            done.len(),
            study.eval.windows.len(),
            study.seed
        );
    }
    let pool = crate::runner::pool(args.threads.unwrap_or(0))?;
    let progress = crate::sweep::progress::Progress::labelled(todo.len() as u64, args.quiet, "robust", "runs", front);
    let io_error: Mutex<Option<std::io::Error>> = Mutex::new(None);
    // one run: simulated and journaled, or None once stopped; its typed figures are those its
    // journaled cells read back (each number round-trips its cell), so a resumed run's outputs
    // are the same bytes
    let run = |i: usize, memory: &[Option<Memory>]| -> Option<WindowRows> {
        if stop() {
            return None;
        }
        let rows = run_windows_until(&study.eval, &study.runs[i].case, stop, memory)?;
        let line = entry_line(&header_line, &Entry { run: i, rows: text_of(&rows) });
        if let Ok(mut j) = journal.lock() {
            if let Err(e) = writeln!(j, "{line}").and_then(|_| j.flush()) {
                if let Ok(mut slot) = io_error.lock() {
                    slot.get_or_insert(e);
                }
            }
        }
        progress.inc();
        Some(rows)
    };
    // every other run's duty searches start where the nominal design's found them (the answers
    // are the same grid crossings as from the kinematic start wherever flow duty is monotone,
    // docs/robust.md); a shard without the nominal run computes it for its memory alone
    let mut results: Vec<(usize, WindowRows)> = Vec::new();
    let nominal = match done.get(&0) {
        Some(rows) => Some(rows.clone()),
        None if todo.first() == Some(&0) => pool.install(|| run(0, &[])).inspect(|r| results.push((0, r.clone()))),
        None => pool.install(|| run_windows_until(&study.eval, &study.runs[0].case, stop, &[])),
    };
    let memory = nominal.map(|rows| score(&study.eval, &study.runs[0].case, &rows).0.duties).unwrap_or_default();
    let rest: Vec<(usize, WindowRows)> = pool.install(|| {
        todo.par_iter().filter(|&&i| i != 0).filter_map(|&i| run(i, &memory).map(|rows| (i, rows))).collect()
    });
    results.extend(rest);
    progress.finish();
    if let Some(e) = io_error.into_inner().ok().flatten() {
        return Err(anyhow::anyhow!("cannot write the journal in {}: {e}", out.display()).into());
    }
    if results.len() < todo.len() {
        let finished = done.len() + results.len();
        return Err(Interrupted { out, finished, total: study.runs.len(), what: "runs" }.into());
    }
    done.extend(results);
    drop(journal);
    write_journal(&out, &header_line, &done)?;
    if let Some((k, n)) = shard {
        // a shard's outputs would be of part of the builds: only the journal, for the merge
        if !args.quiet {
            eprintln!(
                "wrote shard {k}/{n} of {} to {} ({} of {} runs, {:.1} s); when every shard is done, merge them: \
                 softswitch merge SHARD_DIR... --out DIR",
                study.name,
                journal_path(&out).display(),
                mine.len(),
                study.runs.len(),
                started.elapsed().as_secs_f64()
            );
        }
        return Ok(out);
    }
    let sims = write_outputs(&study, done, &out, front)?;
    if !args.quiet {
        eprintln!(
            "wrote {} ({} runs, {sims} simulations, {:.1} s)",
            out.display(),
            study.runs.len(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(out)
}

/// Write the outputs of a whole study from every run's rows; returns the simulations they used.
fn write_outputs(
    study: &Study,
    mut done: BTreeMap<usize, WindowRows>,
    out: &Path,
    front: &dyn crate::Front,
) -> anyhow::Result<u64> {
    let rows: Vec<WindowRows> = (0..study.runs.len()).map(|i| done.remove(&i).unwrap_or_default()).collect();
    Ok(report::write_all(study, &rows, out, front)?)
}

/// What run `i` of `study` is, in words (for the merge's errors), e.g. `run 3 (build 2)`.
fn run_label(study: &Study, i: usize) -> String {
    let what = match study.runs.get(i).map(|r| &r.kind) {
        Some(RunKind::Nominal) => "nominal design".to_string(),
        Some(RunKind::Build(b)) => format!("build {b}"),
        Some(RunKind::Edge { key, case }) => {
            let t = &study.spec.tolerances[*key];
            let edge = t.edges().get(*case).map(|(l, _)| l.clone()).unwrap_or_default();
            format!("{} {edge}", t.key)
        }
        Some(RunKind::Wear(w)) => format!("wear value {}", w + 1),
        None => "not in the study".into(),
    };
    format!("run {i} ({what})")
}

/// The study a journal header describes, from the header alone, so a merge needs nothing but the
/// shard folders: the design from its recorded TOML (which loads to the same bits), the windows'
/// plans, the tables, the seed and the draws.
fn rebuild(h: &Header, file: &Path) -> anyhow::Result<Study> {
    let fail = |why: String| {
        usage(format!(
            "merge: {}: cannot rebuild the robust study from its header ({why}); run the study unsharded, or \
             the shards again with this softswitch",
            file.display()
        ))
    };
    let base_text = h.base_case.clone();
    let preset = softswitch_core::preset::load_with("journal-header", &mut |_| Ok(base_text.clone()))
        .map_err(|e| fail(format!("its design: {e}")))?;
    let base = preset.case;
    let windows: Vec<Window> =
        h.windows.iter().map(|(name, plan)| Window { name: name.clone(), plan: plan.clone() }).collect();
    let name = windows.first().map(|w| w.plan.preset.clone()).ok_or_else(|| fail("no window".into()))?;
    let whole =
        softswitch_core::preset::parse_table(&h.preset, &h.spec).map_err(|e| fail(format!("its tables: {e}")))?;
    let spec = spec::parse(&h.preset, &h.spec, &whole, &base, &windows).map_err(|e| fail(format!("{e}")))?;
    let study = assemble(spec, windows, base, &name, h.draws, h.seed);
    let again = header_of(&study, &h.preset, h.shard);
    if serde_json::to_string(&again)? != serde_json::to_string(h)? {
        let differ = differences(&again, h, "the journal");
        return Err(fail(format!("the rebuilt study's {} differ", differ.join(", "))));
    }
    Ok(study)
}

/// Whether any of `dirs` holds a robust journal: then `softswitch merge` merges robust shards.
pub fn merges(dirs: &[PathBuf]) -> bool {
    dirs.iter().any(|d| {
        std::fs::read_to_string(journal_path(d)).ok().is_some_and(|t| {
            serde_json::from_str::<serde_json::Value>(t.lines().next().unwrap_or_default())
                .ok()
                .is_some_and(|v| v.get("study").and_then(|s| s.as_str()) == Some("robust"))
        })
    })
}

/// `softswitch merge` of robust shards: check that the folders' journals are shards of one study
/// that together hold every run once and none is cut, then write the files (and the journal) of
/// an unsharded run, the same bytes.
pub fn merge(args: &crate::sweep::MergeArgs, front: &dyn crate::Front) -> Result<(), StudyError> {
    crate::sweep::refuse_out_among(&args.dirs, &args.out)?;
    let refuse = |path: &Path, why: String| {
        usage(format!("merge: {}:1: {why}; expected the journal of a `softswitch robust` shard", path.display()))
    };
    let journals: Vec<Journal> = args.dirs.iter().map(|d| open_journal(d, &refuse)).collect::<Result<_, _>>()?;
    let Some(first) = journals.first() else {
        return Err(usage("merge: no folders given").into());
    };
    let whole = Header { shard: None, ..first.header.clone() };
    let whole_line = serde_json::to_string(&whole)?;
    let d0 = args.dirs[0].display();
    for (d, j) in args.dirs.iter().zip(&journals).skip(1) {
        let h = Header { shard: None, ..j.header.clone() };
        if serde_json::to_string(&h)? != whole_line {
            let differ = differences(&h, &whole, &d0.to_string());
            return Err(usage(format!(
                "merge: {} belongs to a different robust study than {d0}: {} differ",
                d.display(),
                differ.join(", ")
            ))
            .into());
        }
    }
    for (a, ja) in journals.iter().enumerate() {
        if let Some(b) = journals.iter().skip(a + 1).position(|jb| jb.header.shard == ja.header.shard) {
            return Err(usage(format!(
                "merge: {} and {} are both shard {}: give each shard once",
                args.dirs[a].display(),
                args.dirs[a + 1 + b].display(),
                shard_text(ja.header.shard)
            ))
            .into());
        }
    }
    let study = rebuild(&whole, &first.path)?;
    let mut done: BTreeMap<usize, WindowRows> = BTreeMap::new();
    // the folder (index in args.dirs) each run came from
    let mut from: BTreeMap<usize, usize> = BTreeMap::new();
    for (i, j) in journals.iter().enumerate() {
        let (entries, cut) = j.entries(study.runs.len())?;
        if let Some(n) = cut {
            return Err(usage(format!(
                "merge: line {n} of {} was cut by an interruption; finish that shard with --resume first",
                j.path.display()
            ))
            .into());
        }
        for (r, rows) in entries {
            if let Some(&f) = from.get(&r) {
                return Err(usage(format!(
                    "merge: {} is in {} (shard {}) and in {} (shard {}): give each run once",
                    run_label(&study, r),
                    args.dirs[f].display(),
                    shard_text(journals[f].header.shard),
                    args.dirs[i].display(),
                    shard_text(j.header.shard)
                ))
                .into());
            }
            from.insert(r, i);
            done.insert(r, rows);
        }
    }
    let missing: Vec<usize> = (0..study.runs.len()).filter(|r| !done.contains_key(r)).collect();
    if !missing.is_empty() {
        let first: Vec<String> = missing.iter().take(6).map(|&r| run_label(&study, r)).collect();
        // with shards of one N, name the shards not given
        let ns: Vec<usize> = journals.iter().filter_map(|j| j.header.shard.map(|(_, n)| n)).collect();
        let absent = match ns.first() {
            Some(&n) if ns.len() == journals.len() && ns.iter().all(|&m| m == n) => {
                let given: Vec<usize> = journals.iter().filter_map(|j| j.header.shard.map(|(k, _)| k)).collect();
                let not: Vec<String> = (0..n).filter(|k| !given.contains(k)).map(|k| format!("{k}/{n}")).collect();
                if not.is_empty() { String::new() } else { format!("; shard(s) {} not given", not.join(", ")) }
            }
            _ => String::new(),
        };
        return Err(usage(format!(
            "merge: {} of {} runs missing (first: {}){absent}; run the missing shards (or --resume them) first",
            missing.len(),
            study.runs.len(),
            first.join(", ")
        ))
        .into());
    }
    std::fs::create_dir_all(&args.out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", args.out.display()))?;
    let _lock = crate::sweep::lock::Lock::acquire(&args.out, "merge")?;
    write_journal(&args.out, &whole_line, &done)?;
    let sims = write_outputs(&study, done, &args.out, front)?;
    if !args.quiet {
        eprintln!(
            "merged {} shard folder(s) of robust {} into {} ({} runs, {sims} simulations)",
            journals.len(),
            study.name,
            args.out.display(),
            study.runs.len()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shipped study of presets/robust loads with the search's windows
    /// (`--window presets/optimize/window.toml`, as their headers say) and draws its builds.
    #[test]
    fn the_shipped_robust_studies_load() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let window = root.join("presets/optimize/window.toml");
        let mut n = 0;
        for path in softswitch_core::preset::files_in(&root.join("presets/robust")).unwrap() {
            let args = Args { preset: path.clone(), window: Some(window.clone()), ..Args::default() };
            let s = load(&args).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            assert_eq!(s.draws.len(), 64, "{}", path.display());
            assert_eq!(s.eval.windows.len(), 2, "{}", path.display());
            n += 1;
        }
        assert!(n >= 2, "the thesis design and optimized.toml");
    }

    /// The merge's study, rebuilt from a journal header alone, is the loaded study: the same
    /// design bits, builds and runs (with overrides and a solver flag, which the header records).
    #[test]
    fn a_study_rebuilt_from_its_header_is_the_loaded_study() {
        let tiny = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/robust-tiny.toml");
        let args = Args {
            preset: tiny,
            set: vec!["preload_n=29.1".into()],
            solver: crate::SolverArgs { rtol: Some("1e-5".into()), ..Default::default() },
            draws: Some(3),
            ..Args::default()
        };
        let s = load(&args).unwrap();
        let h = header_of(&s, "tests/robust-tiny.toml", Some((1, 3)));
        let r = rebuild(&Header { shard: None, ..h.clone() }, Path::new("journal.jsonl")).unwrap();
        assert_eq!((&r.name, &r.draws, r.seed, r.base), (&s.name, &s.draws, s.seed, s.base));
        assert_eq!(r.runs.len(), s.runs.len());
        for (a, b) in r.runs.iter().zip(&s.runs) {
            assert_eq!((&a.kind, a.case), (&b.kind, b.case));
        }
        assert_eq!(r.spec.tolerances, s.spec.tolerances);
        assert_eq!(r.spec.wear, s.spec.wear);
        let again = serde_json::to_string(&header_of(&r, "tests/robust-tiny.toml", None)).unwrap();
        assert_eq!(again, serde_json::to_string(&Header { shard: None, ..h }).unwrap());
        assert!(!again.contains("\"shard\":"), "a whole study's header is the one written before shards");
    }
}
