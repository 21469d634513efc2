//! `softswitch robust FILE`: the spread of a design's coverage of an operating window over
//! builds drawn from its tolerances, and over wear (docs/robust.md).
//!
//! The study is read from the `[tolerances]`, `[wear]` and `[robust]` tables of a preset
//! ([`spec`]) and the windows of `[optimize.window.NAME]` (the optimize window parser); the
//! builds are drawn up front from the seed ([`sample`]); every run (the nominal design, each
//! build, the one-at-a-time cases, each wear value) is scored over the windows exactly as
//! `optimize` scores a design ([`crate::optimize::eval::score`]), runs in parallel and journaled;
//! the outputs are written from the results in run order ([`report`]), so they are the same bytes
//! whatever the thread count and after `--resume`.

pub mod report;
pub mod sample;
pub mod spec;

use crate::UsageError;
use crate::optimize::eval::{WindowRows, run_windows_until};
use crate::optimize::spec::{Spec as EvalSpec, Window};
use crate::runner::{Interrupted, Stop};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use softswitch_core::Case;
use softswitch_core::params::spec as key_spec;
use spec::RobustSpec;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Version of the robust journal format.
pub const JOURNAL_VERSION: u32 = 1;

/// Arguments of `softswitch robust`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Preset file with `[tolerances]` (and optional `[wear]`, `[robust]`, `[optimize.window.NAME]`).
    pub preset: PathBuf,
    /// Builds to draw (default: the file's `[robust] draws`, else 64).
    #[arg(long, value_name = "N")]
    pub draws: Option<usize>,
    /// Seed of the Sobol scramble (default: the file's `[robust] seed`, else 1).
    #[arg(long, value_name = "S")]
    pub seed: Option<u32>,
    /// Output folder (default: `out/robust-<preset name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: every core; more are capped at the cores there are); the outputs do not depend on it.
    #[arg(long, value_name = "N", value_parser = crate::runner::parse_threads, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Keep the runs already in the output folder's journal, run the rest.
    #[arg(long)]
    pub resume: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Take the windows `[optimize.window.NAME]` from this file instead (e.g. presets/optimize/window.toml).
    #[arg(long, value_name = "FILE")]
    pub window: Option<PathBuf>,
    /// Override a preset key for every run, in the key's units (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Solver choice, as for `sweep` (adaptive unless said otherwise).
    #[command(flatten)]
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

/// The case with key `key` at `x` (key units); the design's own SI value is kept when `x` is its
/// nominal value, so a zero-width tolerance gives exactly the nominal design.
pub fn with_value(case: &mut Case, key: &str, nominal: Option<f64>, x: f64) {
    if nominal == Some(x) {
        return;
    }
    if let Some(s) = key_spec(key) {
        (s.set)(case, x * s.scale);
    }
}

/// Load the preset, its study tables and its windows. Errors are usage errors (exit code 2).
pub fn load(args: &Args) -> anyhow::Result<Study> {
    let path = &args.preset;
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| usage(format!("{file}: cannot read preset: {e}")))?;
    let stripped = crate::optimize::spec::strip_tables(&text, &["optimize", "tolerances", "wear", "robust"]);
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
            crate::optimize::spec::parse_windows(&wfile, &wtext, &preset, &base, &overrides, opt)?
        }
        None => {
            let Some(opt) = whole.get("optimize").and_then(|o| o.as_table()) else {
                return Err(usage(format!(
                    "{file}: no operating window: add `[optimize.window.NAME]` with `axes` (docs/optimize.md), or \
                     give --window FILE"
                )));
            };
            if let Some(k) = opt.keys().find(|k| *k != "window") {
                return Err(softswitch_core::preset::PresetError {
                    file: file.clone(),
                    line: crate::optimize::spec::line_of(&text, "optimize", k),
                    key: Some(format!("optimize.{k}")),
                    message: "robust reads only the windows `[optimize.window.NAME]` of an [optimize] table".into(),
                }
                .into());
            }
            crate::optimize::spec::parse_windows(&file, &text, &preset, &base, &overrides, opt)?
        }
    };
    let spec = spec::parse(&file, &text, &whole, &base, &windows)?;
    let draws_n = args.draws.unwrap_or(spec.draws);
    if !(1..=spec::MAX_DRAWS).contains(&draws_n) {
        return Err(usage(format!("--draws {draws_n}: allowed 1..{}", spec::MAX_DRAWS)));
    }
    let seed = args.seed.unwrap_or(spec.seed);
    let eval = eval_spec(&spec, windows, &preset.name);
    let draws = sample::draw(&spec.tolerances, draws_n, seed);
    let mut runs = vec![Run { kind: RunKind::Nominal, case: base }];
    for (b, values) in draws.iter().enumerate() {
        let mut c = base;
        for (t, &x) in spec.tolerances.iter().zip(values) {
            with_value(&mut c, &t.key, Some(t.nominal), x);
        }
        runs.push(Run { kind: RunKind::Build(b), case: c });
    }
    for (k, t) in spec.tolerances.iter().enumerate() {
        for (i, (_, x)) in t.edges().iter().enumerate() {
            let mut c = base;
            with_value(&mut c, &t.key, Some(t.nominal), *x);
            runs.push(Run { kind: RunKind::Edge { key: k, case: i }, case: c });
        }
    }
    if let Some(w) = &spec.wear {
        let nominal = key_spec(&w.key).map(|s| crate::sweep::spec::tidy((s.get)(&base) / s.scale));
        for (i, &x) in w.values.iter().enumerate() {
            let mut c = base;
            with_value(&mut c, &w.key, nominal, x);
            runs.push(Run { kind: RunKind::Wear(i), case: c });
        }
    }
    Ok(Study { spec, eval, base, name: preset.name.clone(), draws, seed, runs })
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
        text: String::new(),
        objective: crate::optimize::spec::Objective::Nominal,
        wear: None,
        robust_text: String::new(),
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
}

/// One finished run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Run index (the order of [`Study::runs`]).
    pub run: usize,
    /// Its window rows (the sweep's cells).
    pub rows: WindowRows,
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

/// Read the journal of `out` for the run whose header line is `expected`: the runs finished and
/// the line number of a last line cut by an interruption (dropped). Another run's journal, a
/// sweep's or optimize's, or a bad line is a usage error naming the file and line.
fn read_journal(
    out: &Path,
    expected: &str,
    runs: usize,
) -> anyhow::Result<(BTreeMap<usize, WindowRows>, Option<usize>)> {
    let path = journal_path(out);
    let text = std::fs::read_to_string(&path).map_err(|e| usage(format!("{}: cannot read: {e}", path.display())))?;
    let complete = text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    let first = lines.first().copied().unwrap_or_default();
    let refuse = |why: String| {
        usage(format!(
            "--resume: {}:1: {why}; expected the journal of this robust run (delete it to start again, or choose \
             another --out)",
            path.display()
        ))
    };
    let value: serde_json::Value =
        serde_json::from_str(first).map_err(|e| refuse(format!("the first line is not a journal header ({e})")))?;
    if value.get("plan").is_some() {
        return Err(refuse("this is a sweep journal (written by `softswitch sweep`)".into()));
    }
    if value.get("method").is_some() {
        return Err(refuse("this is an optimize journal (written by `softswitch optimize`)".into()));
    }
    let header: Header = serde_json::from_value(value)
        .map_err(|e| refuse(format!("the first line is not a robust journal header ({e})")))?;
    if first != expected {
        let want: Header = serde_json::from_str(expected)?;
        let mut differ = Vec::new();
        if header.version != want.version {
            differ.push(format!("format version {} (this softswitch writes {})", header.version, want.version));
        }
        if header.preset != want.preset {
            differ.push(format!("preset {:?} (this run: {:?})", header.preset, want.preset));
        }
        if header.spec != want.spec {
            differ.push("the [tolerances]/[wear]/[robust] tables".into());
        }
        if header.base_case != want.base_case || header.overrides != want.overrides {
            differ.push("the design (preset keys, overrides or solver)".into());
        }
        if header.windows != want.windows {
            differ.push("the windows".into());
        }
        if header.seed != want.seed {
            differ.push(format!("seed {} (this run: {})", header.seed, want.seed));
        }
        if header.draws != want.draws {
            differ.push(format!("draws {} (this run: {})", header.draws, want.draws));
        }
        if differ.is_empty() {
            differ.push("its header text".into());
        }
        return Err(refuse(format!("written for a different run: {} differ", differ.join(", "))));
    }
    let mut done = BTreeMap::new();
    let mut cut = None;
    for (i, l) in lines.iter().enumerate().skip(1) {
        let n = i + 1;
        let corrupt = |why: String| usage(format!("{}:{n}: corrupt robust journal: {why}", path.display()));
        match parse_entry_line(first, l) {
            Ok(e) if e.run < runs && !done.contains_key(&e.run) => {
                done.insert(e.run, e.rows);
            }
            Ok(e) => return Err(corrupt(format!("run {} is out of range or repeated", e.run))),
            Err(_) if n == lines.len() && !complete => cut = Some(n),
            Err(e) => return Err(corrupt(e)),
        }
    }
    Ok((done, cut))
}

/// Run `robust`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    run_until(args, &crate::runner::never).map(|_| ())
}

/// Run `robust` until `stop()` (the Python package's Ctrl-C): the output folder, or an
/// [`Interrupted`] error once stopped, the runs finished by then kept in the journal.
pub fn run_until(args: &Args, stop: Stop) -> anyhow::Result<PathBuf> {
    let started = Instant::now();
    let study = load(args)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/robust-{}", study.name)));
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let _lock = crate::sweep::lock::Lock::acquire(&out, "robust")?;
    let overrides = study.eval.windows.first().map(|w| w.plan.overrides.clone()).unwrap_or_default();
    let header = Header {
        study: "robust".into(),
        version: JOURNAL_VERSION,
        preset: args.preset.display().to_string(),
        spec: study.spec.text.clone(),
        base_case: softswitch_core::preset::to_toml(&study.base, ""),
        overrides,
        windows: study.eval.windows.iter().map(|w| (w.name.clone(), w.plan.clone())).collect(),
        seed: study.seed,
        draws: study.draws.len(),
    };
    let header_line = serde_json::to_string(&header)?;
    let mut done = BTreeMap::new();
    if args.resume && journal_path(&out).exists() {
        let (d, cut) = read_journal(&out, &header_line, study.runs.len())?;
        if let Some(n) = cut {
            eprintln!(
                "resume: dropped line {n} of {}, cut by an interruption; it runs again",
                journal_path(&out).display()
            );
        }
        done = d;
    }
    let mut text = format!("{header_line}\n");
    for (run, rows) in &done {
        text.push_str(&entry_line(&header_line, &Entry { run: *run, rows: rows.clone() }));
        text.push('\n');
    }
    std::fs::write(journal_path(&out), text)?;
    let journal = Mutex::new(std::fs::OpenOptions::new().append(true).open(journal_path(&out))?);
    let todo: Vec<usize> = (0..study.runs.len()).filter(|i| !done.contains_key(i)).collect();
    let points: usize = study.eval.windows.iter().map(|w| w.plan.total_points).sum();
    let threads = crate::runner::capped(args.threads.unwrap_or(0));
    if !args.quiet {
        eprintln!(
            "robust {}: {} toleranced keys, {} builds, {} runs in all ({} in the journal), {} window(s) ({points} points), \
             seed {}, {threads} thread(s)",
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
    let progress = crate::sweep::progress::Progress::labelled(todo.len() as u64, args.quiet, "robust", "runs");
    let io_error: Mutex<Option<std::io::Error>> = Mutex::new(None);
    let results: Vec<(usize, WindowRows)> = pool.install(|| {
        todo.par_iter()
            .filter_map(|&i| {
                if stop() {
                    return None;
                }
                let rows = run_windows_until(&study.eval, &study.runs[i].case, stop)?;
                let line = entry_line(&header_line, &Entry { run: i, rows });
                // canonical: what the outputs use is what the journal reads back
                let back = parse_entry_line(&header_line, &line).map(|e| e.rows).unwrap_or_default();
                if let Ok(mut j) = journal.lock() {
                    if let Err(e) = writeln!(j, "{line}").and_then(|_| j.flush()) {
                        if let Ok(mut slot) = io_error.lock() {
                            slot.get_or_insert(e);
                        }
                    }
                }
                progress.inc();
                Some((i, back))
            })
            .collect()
    });
    progress.finish();
    if let Some(e) = io_error.into_inner().ok().flatten() {
        anyhow::bail!("cannot write the journal in {}: {e}", out.display());
    }
    if results.len() < todo.len() {
        let finished = done.len() + results.len();
        return Err(Interrupted { out, finished, total: study.runs.len(), what: "runs" }.into());
    }
    done.extend(results);
    // the journal in run order (as the sweep's): the same bytes whatever the threads or resumes
    drop(journal);
    let mut text = format!("{header_line}\n");
    for (run, rows) in &done {
        text.push_str(&entry_line(&header_line, &Entry { run: *run, rows: rows.clone() }));
        text.push('\n');
    }
    let tmp = out.join("journal.jsonl.tmp");
    std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, journal_path(&out)))?;
    let rows: Vec<WindowRows> = (0..study.runs.len()).map(|i| done.remove(&i).unwrap_or_default()).collect();
    let sims = report::write_all(&study, &rows, &out)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    /// Every shipped study of presets/robust loads with the search's windows
    /// (`--window presets/optimize/window.toml`, as their headers say) and draws its builds.
    #[test]
    fn the_shipped_robust_studies_load() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let window = root.join("presets/optimize/window.toml");
        let mut n = 0;
        for path in softswitch_core::preset::files_in(&root.join("presets/robust")).unwrap() {
            let cli =
                Cli::try_parse_from(["robust".as_ref(), path.as_os_str(), "--window".as_ref(), window.as_os_str()])
                    .unwrap();
            let s = load(&cli.args).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            assert_eq!(s.draws.len(), 64, "{}", path.display());
            assert_eq!(s.eval.windows.len(), 2, "{}", path.display());
            n += 1;
        }
        assert!(n >= 2, "the thesis design and optimized.toml");
    }
}
