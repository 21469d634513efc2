//! `softswitch optimize FILE`: search the soft switch's design variables for the design that
//! operates properly (thesis section 4.1) over the widest share of an operating window.
//!
//! The problem is read from the `[optimize]` table of a preset ([`spec`]); each design is run
//! on every window point by the sweep's own point code ([`eval`]); the search is CMA-ES (the
//! `cmaes` crate) or a deterministic compass search, both replayed from the journal on
//! `--resume`; the outputs are written from the journal ([`report`]). See `docs/optimize.md`.

pub mod eval;
pub mod figures;
pub mod report;
pub mod spec;

use crate::StudyError;
use crate::UsageError;
use crate::runner::{Interrupted, Stop};
use eval::{Score, evaluate_until};
use serde::{Deserialize, Serialize};
use softswitch_core::Case;
use spec::Spec;
use spec::design_case;
use std::collections::HashMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Version of the journal format (2: each evaluation line carries the SHA-256 of the header and
/// itself, so an edited or foreign line is refused instead of copied into the outputs; 3: a
/// score holds its operable efficiency, which a version 2 line lacks; 4: a score holds the duty
/// found at each point, where later evaluations' searches start, so a resumed run starts them
/// where an unbroken one would).
pub const JOURNAL_VERSION: u32 = 4;

/// The journal line of an evaluation: `{"sha256":"<hex>","entry":<entry>}`, the digest taken
/// over the header line, a newline and the entry's JSON text. Not a secret: it catches edits and
/// lines from another run, which would otherwise be copied into `history.csv` as results.
pub fn entry_line(header_line: &str, entry: &Entry) -> String {
    let json = serde_json::to_string(entry).unwrap_or_default();
    format!("{{\"sha256\":\"{}\",\"entry\":{json}}}", entry_digest(header_line, &json))
}

/// SHA-256 (hex) over a journal's header line, a newline and an entry's JSON text.
pub(crate) fn entry_digest(header_line: &str, entry_json: &str) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(header_line.as_bytes());
    h.update(b"\n");
    h.update(entry_json.as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Read an evaluation line written by [`entry_line`]: the entry, or why the line is not one.
fn parse_entry_line(header_line: &str, line: &str) -> Result<Entry, String> {
    let rest = line.strip_prefix("{\"sha256\":\"").ok_or("not an evaluation line (no sha256 field first)")?;
    let (digest, rest) = rest.split_at_checked(64).ok_or("not an evaluation line (short sha256)")?;
    let json = rest
        .strip_prefix("\",\"entry\":")
        .and_then(|r| r.strip_suffix('}'))
        .ok_or("not an evaluation line (no entry after the sha256)")?;
    let entry: Entry = serde_json::from_str(json).map_err(|e| e.to_string())?;
    if entry_digest(header_line, json) != digest {
        return Err(format!(
            "evaluation {}'s sha256 does not match its text: the line was edited or comes from another run",
            entry.eval
        ));
    }
    Ok(entry)
}

/// Search method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// CMA-ES (the `cmaes` crate), in the unit box of the bounds.
    #[default]
    Cmaes,
    /// Deterministic compass (coordinate pattern) search, step halved when no move improves.
    Compass,
}

/// Arguments of `softswitch optimize`.
#[derive(Clone, Debug, Default)]
pub struct Args {
    /// Preset file with an `[optimize]` table.
    pub preset: PathBuf,
    /// Output folder (default: `out/optimize-<preset name>`).
    pub out: Option<PathBuf>,
    /// Evaluations (designs) to run, the start design included (default: the file's `budget`).
    pub budget: Option<usize>,
    /// Seed of the search (default: the file's `seed`, else 1).
    pub seed: Option<u64>,
    /// Search method.
    pub method: Method,
    /// Worker threads (default: every core; more are capped at the cores there are); the outputs do not depend on it.
    pub threads: Option<usize>,
    /// Keep the evaluations already in the output folder's journal, run the rest.
    pub resume: bool,
    /// Skip the recheck of the best design against the converged reference (Euler at 1e-7 s).
    pub no_recheck: bool,
    /// Override a preset key for every design and point, in the key's units (repeatable).
    pub set: Vec<String>,
    /// No progress output.
    pub quiet: bool,
    /// Solver choice, as for `sweep` (adaptive unless said otherwise).
    pub solver: crate::SolverArgs,
}

fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}

/// The journal's first line: everything the evaluations depend on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Journal format.
    pub version: u32,
    /// The preset file as given.
    pub preset: String,
    /// The `[optimize]` table.
    pub spec: String,
    /// The base case (with overrides and solver).
    pub base_case: String,
    /// Overrides.
    pub overrides: Vec<String>,
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
    /// The `[tolerances]` and `[wear]` tables, when the file has them (absent otherwise, so the
    /// header of a nominal run without them is the one earlier versions wrote).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub robust: String,
}

/// One finished evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Evaluation number, from 0 (the start design).
    pub eval: usize,
    /// Variable values, key units.
    pub x: Vec<f64>,
    /// Its score.
    pub score: Score,
}

/// Everything a run needs.
pub struct Problem {
    /// The `[optimize]` table.
    pub spec: Spec,
    /// Base case of every design (preset, overrides, solver; adaptive unless chosen).
    pub base: Case,
    /// The preset's own case with the overrides (thesis Euler unless chosen): what best.toml
    /// is written from.
    pub preset_case: Case,
    /// Preset name.
    pub name: String,
    /// The `[optimize.circuit.NAME]` table this problem searches, in a file comparing circuits.
    pub circuit_table: Option<String>,
    /// Whether the preset chain, `--set` or `--solver` chose the solver: only then does best.toml
    /// name one (otherwise it leaves the choice to its reader, as the preset did).
    pub solver_chosen: bool,
    /// The builds' unit-cube points `units[build][tolerance]` of the quantile objective, drawn
    /// once from the seed (empty for the other objectives).
    pub units: Vec<Vec<f64>>,
}

/// The Sobol seed of the builds: the low 32 bits of the search's seed (`sobol_burley` takes a
/// `u32`), so `--seed` changes the builds with the search.
pub fn build_seed(seed: u64) -> u32 {
    seed as u32
}

/// Load the preset and its `[optimize]` table. Errors are usage errors (exit code 2). A file
/// comparing circuits (`[optimize.circuit.NAME]`) loads with [`load_all`].
pub fn load(args: &Args) -> Result<Problem, StudyError> {
    let (text, preset) = read(args)?;
    Ok(load_for(args, &text, &preset, None)?)
}

/// The file's text and its preset (the study tables commented out), read once for every
/// problem of the file.
fn read(args: &Args) -> anyhow::Result<(String, softswitch_core::preset::Preset)> {
    let path = &args.preset;
    let text =
        std::fs::read_to_string(path).map_err(|e| usage(format!("{}: cannot read preset: {e}", path.display())))?;
    let preset = load_preset_text(path, crate::tables::strip_tables(&text, &["optimize", "tolerances", "wear"]))?;
    Ok((text, preset))
}

/// The problems of a file: one per `[optimize.circuit.NAME]` table, in the file's order, or the
/// file's single search.
pub fn load_all(args: &Args) -> Result<Vec<Problem>, StudyError> {
    let file = args.preset.display().to_string();
    let (text, preset) = read(args)?;
    let circuits = spec::circuit_tables(&file, &text)?;
    if circuits.is_empty() {
        return Ok(vec![load_for(args, &text, &preset, None)?]);
    }
    if let Some(o) = args.set.iter().find(|o| crate::assigns(o, "circuit")) {
        return Err(usage(format!(
            "--set {o}: {file} compares the circuits of its [optimize.circuit.NAME] tables ({}); each runs its own",
            circuits.join(", ")
        ))
        .into());
    }
    Ok(circuits.iter().map(|c| load_for(args, &text, &preset, Some(c))).collect::<anyhow::Result<_>>()?)
}

/// Load the problem of the `[optimize.circuit.NAME]` table `circuit` (the file's own search when
/// `None`) from the file's `text` and `preset`: the preset's case with `circuit = NAME` after the
/// `--set` overrides.
fn load_for(
    args: &Args,
    text: &str,
    preset: &softswitch_core::preset::Preset,
    circuit: Option<&str>,
) -> anyhow::Result<Problem> {
    let file = args.preset.display().to_string();
    let mut sets = args.set.clone();
    if let Some(c) = circuit {
        sets.push(format!("circuit={c}"));
    }
    let overrides: Vec<String> =
        sets.iter().cloned().chain(args.solver.assignments().into_iter().map(|(_, s)| s)).collect();
    let mut base = crate::sweep::base_case(preset, &sets)?;
    args.solver.apply(&mut base)?;
    let mut preset_case = preset.case;
    softswitch_core::preset::apply_overrides(&mut preset_case, &sets)?;
    args.solver.apply(&mut preset_case)?;
    let spec = spec::parse_for(&file, text, preset, &base, &overrides, circuit)?;
    let units = match &spec.objective {
        spec::Objective::Quantile { draws, tolerances, .. } => {
            crate::robust::sample::draw_units(tolerances, *draws, build_seed(args.seed.unwrap_or(spec.seed)))
        }
        _ => Vec::new(),
    };
    let solver_chosen =
        preset.keys.iter().any(|k| k == "solver") || overrides.iter().any(|o| crate::assigns(o, "solver"));
    Ok(Problem {
        spec,
        base,
        preset_case,
        name: preset.name.clone(),
        circuit_table: circuit.map(String::from),
        solver_chosen,
        units,
    })
}

/// Load the preset at `path` from `stripped`, its text with the study tables commented out
/// ([`crate::tables::strip_tables`]); the presets it `extends` are read from their files.
pub fn load_preset_text(
    path: &Path,
    stripped: String,
) -> Result<softswitch_core::preset::Preset, softswitch_core::preset::PresetError> {
    let file = path.display().to_string();
    let mut dirs: Vec<PathBuf> = Vec::new();
    let mut read = |name: &str| -> Result<String, String> {
        if dirs.is_empty() {
            dirs.push(path.parent().map(Path::to_path_buf).unwrap_or_default());
            return Ok(stripped.clone());
        }
        let p = dirs.last().cloned().unwrap_or_default().join(name);
        dirs.push(p.parent().map(Path::to_path_buf).unwrap_or_default());
        std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))
    };
    softswitch_core::preset::load_with(&file, &mut read)
}

/// The journal file of a folder.
pub fn journal_path(out: &Path) -> PathBuf {
    out.join("journal.jsonl")
}

/// Read the journal of `out` for the run whose header line is `expected`: its evaluations and
/// the line number of a last line cut by an interruption. A file that is not this run's journal
/// (empty, a sweep's, another format version, another run) or whose lines do not check out is
/// a usage error naming the file, the line and what was expected.
pub fn read_journal(out: &Path, expected: &str) -> Result<(Vec<Entry>, Option<usize>), StudyError> {
    let path = journal_path(out);
    let text = std::fs::read_to_string(&path).map_err(|e| usage(format!("{}: cannot read: {e}", path.display())))?;
    let complete = text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    let first = lines.first().copied().unwrap_or_default();
    let refuse = |why: String| {
        usage(format!(
            "--resume: {}:1: {why}; expected the journal of this optimize run (delete it to start again, or \
             choose another --out)",
            path.display()
        ))
    };
    if first.trim().is_empty() {
        return Err(refuse("the journal is empty (no header line)".into()).into());
    }
    let value: serde_json::Value =
        serde_json::from_str(first).map_err(|e| refuse(format!("the first line is not a journal header ({e})")))?;
    if value.get("plan").is_some() {
        return Err(
            refuse("this is a sweep journal (written by `softswitch sweep`), not an optimize journal".into()).into()
        );
    }
    let header: Header = serde_json::from_value(value.clone()).map_err(|e| {
        match value.get("version").and_then(|v| v.as_u64()).filter(|&v| v != u64::from(JOURNAL_VERSION)) {
            Some(v) => refuse(format!(
                "an optimize journal of format version {v}; this softswitch reads version {JOURNAL_VERSION}"
            )),
            None => refuse(format!("the first line is not an optimize journal header ({e})")),
        }
    })?;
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
            let objective = |t: &str| {
                let v: Option<toml::Table> = toml::from_str(t).ok();
                v.map(|v| ["objective", "quantile", "draws", "scenarios"].map(|k| v.get(k).map(|x| x.to_string())))
            };
            if objective(&header.spec) != objective(&want.spec) {
                differ.push("the objective (objective, quantile, draws or scenarios of [optimize])".into());
            } else {
                differ.push("the [optimize] table".into());
            }
        }
        if header.robust != want.robust {
            differ.push("the [tolerances] or [wear] table".into());
        }
        if header.base_case != want.base_case {
            differ.push("the base case (preset keys, overrides or solver)".into());
        }
        if header.overrides != want.overrides {
            differ.push(format!("overrides {:?} (this run: {:?})", header.overrides, want.overrides));
        }
        if header.method != want.method {
            differ.push(format!("method {:?} (this run: {:?})", header.method, want.method));
        }
        if header.seed != want.seed {
            differ.push(format!("seed {} (this run: {})", header.seed, want.seed));
        }
        if differ.is_empty() {
            differ.push("its header text".into());
        }
        return Err(refuse(format!("written for a different run: {} differ", differ.join(", "))).into());
    }
    let mut entries: Vec<Entry> = Vec::new();
    let mut cut = None;
    for (i, l) in lines.iter().enumerate().skip(1) {
        let n = i + 1;
        let corrupt = |why: String| usage(format!("{}:{n}: corrupt optimize journal: {why}", path.display()));
        match parse_entry_line(first, l) {
            Ok(e) if e.eval == entries.len() => entries.push(e),
            Ok(e) => return Err(corrupt(format!("evaluation {} where {} was expected", e.eval, entries.len())).into()),
            Err(_) if n == lines.len() && !complete => cut = Some(n),
            Err(e) => return Err(corrupt(e).into()),
        }
    }
    Ok((entries, cut))
}

/// Progress on stderr: a bar with the best so far on a terminal, a line every few seconds
/// otherwise, nothing with `--quiet`.
struct Progress {
    bar: Option<Box<dyn crate::Bar>>,
    lines: bool,
    last: Instant,
    start: Instant,
    total: usize,
}

impl Progress {
    fn new(total: usize, done: usize, quiet: bool, front: &dyn crate::Front) -> Self {
        let start = Instant::now();
        let term = std::io::stderr().is_terminal();
        let bar = (!quiet && term)
            .then(|| {
                front.bar(total as u64, "{bar:30.cyan/blue} {pos}/{len} designs  elapsed {elapsed}  ETA {eta}  {msg}")
            })
            .flatten();
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
        let term = bar.is_some();
        Progress { bar, lines: !quiet && !term, last: start, start, total }
    }

    fn update(&mut self, done: usize, best: &Score) {
        let msg = format!("best: {}", eval::describe(best));
        if let Some(b) = &self.bar {
            b.set_position(done as u64);
            b.set_message(msg);
        } else if self.lines && (self.last.elapsed() >= Duration::from_secs(5) || done == self.total) {
            self.last = Instant::now();
            eprintln!(
                "optimize: {done}/{} designs, elapsed {:.0} s, {msg}",
                self.total,
                self.start.elapsed().as_secs_f64()
            );
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}

/// The evaluations of a run: replayed from the journal, or run and journaled.
struct Evaluator<'a> {
    problem: &'a Problem,
    budget: usize,
    entries: Vec<Entry>,
    next: usize,
    journal: std::fs::File,
    /// The journal's header line (each evaluation line's digest covers it).
    header_line: String,
    progress: Progress,
    cache: HashMap<String, Score>,
    best: Option<usize>,
    error: Option<anyhow::Error>,
    /// The caller's stop request (never on the command line).
    stop: Stop<'a>,
    /// An evaluation was stopped by it: nothing more runs.
    interrupted: bool,
}

impl Evaluator<'_> {
    fn exhausted(&self) -> bool {
        self.next >= self.budget || self.error.is_some() || self.interrupted
    }

    /// Variable values (key units) of a point of the unit box (clamped, 4 significant digits).
    fn x_of(&self, z: &[f64]) -> Vec<f64> {
        self.problem
            .spec
            .variables
            .iter()
            .zip(z)
            .map(|(v, &zi)| {
                let x = v.lo + zi.clamp(0.0, 1.0) * (v.hi - v.lo);
                let q: f64 = format!("{x:.3e}").parse().unwrap_or(x);
                q.clamp(v.lo, v.hi)
            })
            .collect()
    }

    /// Objective of a point of the unit box (plus a penalty for leaving the box); `f64::MAX`
    /// once the budget is spent.
    fn eval_z(&mut self, z: &[f64]) -> f64 {
        let outside: f64 = z.iter().map(|&zi| (zi - zi.clamp(0.0, 1.0)).powi(2)).sum();
        let x = self.x_of(z);
        match self.eval_x(x) {
            Some(o) => o + outside,
            None => f64::MAX,
        }
    }

    fn eval_x(&mut self, x: Vec<f64>) -> Option<f64> {
        if self.exhausted() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        let key = serde_json::to_string(&x).unwrap_or_default();
        if let Some(e) = self.entries.get(i) {
            if serde_json::to_string(&e.x).unwrap_or_default() != key {
                self.error = Some(usage(format!(
                    "--resume: evaluation {i} of the journal is design {} but this run asks for {key}; \
                     the journal belongs to another run (delete it to start again)",
                    serde_json::to_string(&e.x).unwrap_or_default()
                )));
                return None;
            }
            self.cache.entry(key).or_insert_with(|| e.score.clone());
        } else {
            let score = match self.cache.get(&key) {
                Some(s) => Score { simulations: 0, ..s.clone() },
                None => {
                    let p = self.problem;
                    let d = match design_case(&p.base, &p.spec.variables, &x) {
                        Ok(d) => d,
                        Err(e) => {
                            self.error = Some(anyhow::anyhow!(e));
                            return None;
                        }
                    };
                    // each point's duty search starts where the nearest earlier design found it
                    let memory = memory_for(&p.spec, &x, &self.entries);
                    match evaluate_until(&p.spec, &p.units, &d, self.stop, &memory) {
                        Some(s) => s,
                        None => {
                            self.interrupted = true;
                            return None;
                        }
                    }
                }
            };
            // canonical: the value fed to the search is the one read back from the journal
            let line = entry_line(&self.header_line, &Entry { eval: i, x, score });
            let back: Entry = match parse_entry_line(&self.header_line, &line) {
                Ok(b) => b,
                Err(e) => {
                    self.error = Some(anyhow::anyhow!("journal entry does not read back: {e}"));
                    return None;
                }
            };
            if let Err(e) = writeln!(self.journal, "{line}").and_then(|_| self.journal.flush()) {
                self.error = Some(anyhow::anyhow!("cannot write the journal: {e}"));
                return None;
            }
            self.cache.entry(key).or_insert_with(|| back.score.clone());
            self.entries.push(back);
        }
        let o = self.entries[i].score.objective;
        if self.best.is_none_or(|b| o < self.entries[b].score.objective) {
            self.best = Some(i);
        }
        if let Some(b) = self.best {
            let best = self.entries[b].score.clone();
            self.progress.update(i + 1, &best);
        }
        Some(o)
    }
}

/// Where the duty searches of design `x` start when it runs after `earlier` (the journal's
/// evaluations before it): the found duties of the nearest of them ([`eval::guesses`]).
pub fn memory_for(spec: &Spec, x: &[f64], earlier: &[Entry]) -> Vec<Option<eval::Memory>> {
    if !spec.duty_memory {
        return Vec::new();
    }
    eval::guesses(&unit(spec, x), earlier.iter().map(|e| (unit(spec, &e.x), e.score.duties.as_slice())))
}

/// The memory evaluation `i` of the journal ran with: that of the first evaluation of its
/// design (a repeated design is not run again, its score is copied).
pub fn memory_of(spec: &Spec, entries: &[Entry], i: usize) -> Vec<Option<eval::Memory>> {
    let x = &entries[i].x;
    let first = entries.iter().position(|e| &e.x == x).unwrap_or(i);
    memory_for(spec, x, &entries[..first])
}

/// Unit-box coordinates of variable values `x` (key units).
fn unit(spec: &Spec, x: &[f64]) -> Vec<f64> {
    spec.variables.iter().zip(x).map(|(v, &xi)| (xi - v.lo) / (v.hi - v.lo)).collect()
}

/// Unit-box coordinates of the start design.
fn start_z(spec: &Spec) -> Vec<f64> {
    unit(spec, &spec.variables.iter().map(|v| v.start).collect::<Vec<_>>())
}

/// CMA-ES in the unit box, from the start design with step `initial_step`.
fn run_cmaes(ev: &mut Evaluator, seed: u64) -> String {
    let z0 = start_z(&ev.problem.spec);
    let step = ev.problem.spec.initial_step;
    let n = z0.len();
    let cell = std::cell::RefCell::new(ev);
    let objective = |z: &cmaes::DVector<f64>| cell.borrow_mut().eval_z(z.as_slice());
    let options = cmaes::CMAESOptions::new(z0, step).seed(seed).tol_x(1e-4).tol_fun(1e-6);
    let mut es = match options.build(objective) {
        Ok(es) => es,
        Err(e) => return format!("CMA-ES refused its options: {e:?}"),
    };
    loop {
        if let Some(t) = es.next() {
            return format!("CMA-ES stopped: {:?} (dimension {n})", t.reasons);
        }
        if cell.borrow().exhausted() {
            return "budget spent".into();
        }
    }
}

/// Compass search in the unit box: try +step and -step along each variable in turn, move on the
/// first improvement, halve the step when a full round finds none.
fn run_compass(ev: &mut Evaluator) -> String {
    let mut z = start_z(&ev.problem.spec);
    let Some(mut f) = ev.eval_x(ev.x_of(&z)) else { return "budget spent".into() };
    let mut step = ev.problem.spec.initial_step;
    while step > 1e-4 {
        let mut moved = false;
        for i in 0..z.len() {
            for dir in [1.0, -1.0] {
                let mut t = z.clone();
                t[i] = (t[i] + dir * step).clamp(0.0, 1.0);
                if t[i] == z[i] {
                    continue;
                }
                let ft = ev.eval_z(&t);
                if ev.exhausted() && ft == f64::MAX {
                    return "budget spent".into();
                }
                if ft < f {
                    (z, f, moved) = (t, ft, true);
                    break;
                }
            }
        }
        if !moved {
            step *= 0.5;
        }
        if ev.exhausted() {
            return "budget spent".into();
        }
    }
    "compass step below 1e-4".into()
}

/// Run `optimize`: the file's search, or each circuit's of a comparison (into `<out>/<circuit>/`)
/// and then the comparison (`<out>/architectures.md`, `.csv`).
pub fn run(args: &Args, front: &dyn crate::Front) -> Result<(), StudyError> {
    run_until(args, &crate::runner::never, front).map(|_| ())
}

/// Run `optimize` until `until()` (the Python package's Ctrl-C): the output folder, or an
/// [`Interrupted`] error once stopped, the evaluations finished by then kept in the journal. A
/// file comparing circuits runs each one's search into `<out>/<circuit>/` and then writes the
/// comparison (`<out>/architectures.md`, `.csv`).
pub fn run_until(args: &Args, until: Stop, front: &dyn crate::Front) -> Result<PathBuf, StudyError> {
    let problems = load_all(args)?;
    let name = problems.first().map(|p| p.name.clone()).unwrap_or_default();
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/optimize-{name}")));
    if problems.len() == 1 && problems[0].circuit_table.is_none() {
        run_problem(args, &problems[0], &out, until, front)?;
        return Ok(out);
    }
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let _lock = crate::sweep::lock::Lock::acquire(&out, "optimize")?;
    let started = Instant::now();
    let mut outcomes = Vec::new();
    for (i, p) in problems.iter().enumerate() {
        let circuit = p.base.circuit.name();
        if !args.quiet {
            eprintln!("optimize: circuit {} of {}: `{circuit}`", i + 1, problems.len());
        }
        outcomes.push(run_problem(args, p, &out.join(circuit), until, front)?);
    }
    report::write_comparison(&problems, &outcomes, &args.preset.display().to_string(), &out)?;
    if !args.quiet {
        eprintln!("wrote {} (total {:.1} s)", out.join("architectures.md").display(), started.elapsed().as_secs_f64());
    }
    Ok(out)
}

/// Run one search into `out` until `until()`; its outcome feeds a comparison of circuits.
fn run_problem(
    args: &Args,
    problem: &Problem,
    out: &Path,
    until: Stop,
    front: &dyn crate::Front,
) -> anyhow::Result<report::Outcome> {
    let spec = &problem.spec;
    // no variables (a circuit of a comparison without keys of its own): the preset's values once
    let budget = if spec.variables.is_empty() { 1 } else { args.budget.unwrap_or(spec.budget) };
    if budget == 0 {
        return Err(usage("--budget 0: need at least 1 evaluation"));
    }
    let seed = args.seed.unwrap_or(spec.seed);
    let out = out.to_path_buf();
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let _lock = crate::sweep::lock::Lock::acquire(&out, "optimize")?;
    let header = Header {
        version: JOURNAL_VERSION,
        preset: args.preset.display().to_string(),
        spec: spec.text.clone(),
        base_case: softswitch_core::preset::to_toml(&problem.base, ""),
        overrides: problem.spec.windows.first().map(|w| w.plan.overrides.clone()).unwrap_or_default(),
        method: args.method,
        seed,
        robust: spec.robust_text.clone(),
    };
    let header_line = serde_json::to_string(&header)?;
    let mut entries = Vec::new();
    if args.resume && journal_path(&out).exists() {
        let (e, cut) = read_journal(&out, &header_line)?;
        if let Some(n) = cut {
            eprintln!(
                "resume: dropped line {n} of {}, cut by an interruption; it runs again",
                journal_path(&out).display()
            );
        }
        entries = e;
    }
    // rewrite the journal with the entries kept (drops a cut line)
    let mut text = format!("{header_line}\n");
    for e in &entries {
        text.push_str(&entry_line(&header_line, e));
        text.push('\n');
    }
    std::fs::write(journal_path(&out), text)?;
    let journal = std::fs::OpenOptions::new().append(true).open(journal_path(&out))?;
    let points: usize = spec.windows.iter().map(|w| w.plan.total_points).sum();
    let threads = crate::runner::capped(args.threads.unwrap_or(0));
    if !args.quiet {
        eprintln!(
            "optimize {}: {} variables, {} windows ({points} points), budget {budget} evaluations ({} in the journal), \
             {:?} seed {seed}, {threads} thread(s), objective {}",
            problem.name,
            spec.variables.len(),
            spec.windows.len(),
            entries.len().min(budget),
            args.method,
            match &spec.objective {
                spec::Objective::Nominal => "nominal".to_string(),
                spec::Objective::Quantile { q, draws, .. } => format!("the {q} quantile over {draws} builds"),
                spec::Objective::Worst { scenarios } => format!("the worst of {} scenarios", scenarios.len()),
            }
        );
    }
    let started = Instant::now();
    let pool = crate::runner::pool(args.threads.unwrap_or(0))?;
    let done_before = entries.len().min(budget);
    let mut ev = Evaluator {
        problem,
        budget,
        entries,
        next: 0,
        journal,
        header_line: header_line.clone(),
        progress: Progress::new(budget, done_before, args.quiet, front),
        cache: HashMap::new(),
        best: None,
        error: None,
        stop: until,
        interrupted: false,
    };
    let stop = pool.install(|| {
        let first = ev.eval_x(start_z(spec).iter().zip(&spec.variables).map(|(_, v)| v.start).collect());
        if first.is_none() {
            return "budget spent".to_string();
        }
        if spec.variables.is_empty() {
            return "no variables: the preset's values, evaluated once".to_string();
        }
        match args.method {
            Method::Cmaes => run_cmaes(&mut ev, seed),
            Method::Compass => run_compass(&mut ev),
        }
    });
    ev.progress.finish();
    if let Some(e) = ev.error.take() {
        return Err(e);
    }
    let mut entries = std::mem::take(&mut ev.entries);
    entries.truncate(budget);
    if ev.interrupted {
        return Err(Interrupted { out, finished: entries.len(), total: budget, what: "evaluations" }.into());
    }
    drop(ev);
    let search_s = started.elapsed().as_secs_f64();
    if !args.quiet {
        eprintln!("optimize: {} evaluations in {search_s:.1} s ({stop}); writing the outputs", entries.len());
    }
    let recheck = !args.no_recheck;
    let outcome = pool.install(|| {
        report::write_all_until(problem, &header, &entries, &stop, recheck, &out, args.quiet, until, front)
    })?;
    if !args.quiet {
        eprintln!("wrote {} (total {:.1} s)", out.display(), started.elapsed().as_secs_f64());
    }
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arguments of `softswitch optimize PATH`.
    fn args(path: &Path) -> Args {
        Args { preset: path.to_path_buf(), ..Args::default() }
    }

    /// Every shipped file of presets/optimize loads: the search files with their `[optimize]`
    /// table (variables, windows and a budget), any other as a plain preset that `simulate` runs.
    #[test]
    fn the_shipped_optimize_presets_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets/optimize");
        let mut searches = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            if text.lines().any(|l| l.trim() == "[optimize]") {
                let all = load_all(&args(&path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                for p in &all {
                    // a comparison's circuit may have no keys of its own; a file's single search may not
                    let searched = !p.spec.variables.is_empty() || p.circuit_table.is_some();
                    assert!(searched && !p.spec.windows.is_empty(), "{}", path.display());
                    assert!(p.spec.budget > 0, "{}", path.display());
                }
                searches += 1;
            } else {
                softswitch_core::preset::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
        }
        assert!(searches >= 4, "window.toml, window-dual.toml, window-robust.toml and architectures.toml");
    }

    /// The builds of the quantile objective are the same unit-cube points for every design,
    /// mapped around that design's own values: a relative tolerance on a design variable (the
    /// gap, ±20 %) gives two designs the same relative offsets, inside their own bands, and a
    /// key that is not a variable the same values.
    #[test]
    fn builds_follow_each_designs_own_values() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets/optimize/window-robust.toml");
        let p = load(&args(&path)).unwrap();
        let gap = |c: &Case| c.params.piston_gap * 1e6;
        let vars = &p.spec.variables;
        let at = |g: f64| {
            let x: Vec<f64> = vars.iter().map(|v| if v.key == "gap_um" { g } else { v.start }).collect();
            design_case(&p.base, vars, &x).unwrap()
        };
        let (small, large) = (at(5.0), at(15.0));
        let (a, b) = (eval::runs_of(&p.spec, &p.units, &small), eval::runs_of(&p.spec, &p.units, &large));
        assert_eq!((a.len(), b.len()), (16, 16));
        for (x, y) in a.iter().zip(&b) {
            let (rx, ry) = (gap(x) / 5.0, gap(y) / 15.0);
            assert!((0.8..=1.2).contains(&rx), "{rx}");
            assert!((rx - ry).abs() < 1e-9, "{rx} against {ry}");
            // the spring rate is no variable here: the same build value for both designs
            assert_eq!(x.params.spring_rate.to_bits(), y.params.spring_rate.to_bits());
        }
        // the builds differ from one another
        assert!(a.windows(2).any(|w| gap(&w[0]) != gap(&w[1])));
    }

    /// `presets/optimize/window-robust.toml` is the robust version of `window.toml`: the 10th
    /// percentile over 16 builds of its six tolerances, the gap searched in its design band from
    /// the as-built 12.7 um, window.toml's windows, a 5-value wear curve of the gap; and the builds
    /// are drawn (16 unit-cube points of 6 coordinates).
    #[test]
    fn the_robust_window_preset_loads_with_its_objective() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let load_file = |name: &str| {
            let path = root.join("presets/optimize").join(name);
            load(&args(&path)).unwrap()
        };
        let (robust, plain) = (load_file("window-robust.toml"), load_file("window.toml"));
        match &robust.spec.objective {
            spec::Objective::Quantile { q, draws, tolerances } => {
                assert_eq!((*q, *draws), (0.1, 16));
                let keys: Vec<&str> = tolerances.iter().map(|t| t.key.as_str()).collect();
                for k in [
                    "gap_um",
                    "preload_n",
                    "spring_rate_kn_m",
                    "sleeve_shim_mm",
                    "sleeve_hole_diameter_mm",
                    "piston_mass_g",
                ] {
                    assert!(keys.contains(&k), "{k} in {keys:?}");
                }
            }
            o => panic!("objective {o:?}"),
        }
        assert_eq!(robust.units.len(), 16);
        assert!(robust.units.iter().all(|u| u.len() == 6 && u.iter().all(|x| (0.0..1.0).contains(x))));
        let gap = robust.spec.variables.iter().find(|v| v.key == "gap_um").unwrap();
        assert_eq!((gap.lo, gap.hi, gap.start), (2.54, 17.8, 12.7));
        let wear = robust.spec.wear.as_ref().unwrap();
        assert_eq!((wear.key.as_str(), wear.values.len()), ("gap_um", 5));
        assert_eq!((wear.values[0], wear.values[4]), (12.7, 31.2));
        let names =
            |p: &Problem| p.spec.windows.iter().map(|w| (w.name.clone(), w.plan.total_points)).collect::<Vec<_>>();
        assert_eq!(names(&robust), names(&plain));
        assert_eq!(plain.spec.objective, spec::Objective::Nominal);
    }

    /// `presets/optimized.toml` and `presets/optimized-robust.toml` are what their headers say,
    /// designs of `presets/optimize/window.toml` and `window-robust.toml`: every variable inside
    /// its bounds and at 4 significant digits (the search's rounding), every other key the
    /// search's start design's.
    #[test]
    fn the_shipped_optima_are_designs_of_their_searches() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for (search, optimum) in [("window.toml", "optimized.toml"), ("window-robust.toml", "optimized-robust.toml")] {
            let search = root.join("presets/optimize").join(search);
            let problem = load(&args(&search)).unwrap();
            let best = softswitch_core::preset::load(&root.join("presets").join(optimum)).unwrap();
            // best.toml names a solver only when the search's preset did: a pinned thesis Euler
            // would make every study of the optimum about 50x slower than the search that found it
            let names_solver = best.keys.iter().any(|k| k == "solver");
            assert_eq!(names_solver, problem.solver_chosen, "{optimum}: solver line");
            let best = best.case;
            let start = problem.preset_case;
            for spec in softswitch_core::keys::PARAM_SPECS {
                let (b, s) = ((spec.get)(&best) / spec.scale, (spec.get)(&start) / spec.scale);
                match problem.spec.variables.iter().find(|v| v.key == spec.key) {
                    Some(v) => {
                        assert!(v.lo <= b && b <= v.hi, "{optimum} {}: {b} outside [{}, {}]", spec.key, v.lo, v.hi);
                        let four = format!("{:.3e}", b).parse::<f64>().unwrap();
                        assert_eq!(four, b, "{optimum} {}: {b} not at 4 digits", spec.key);
                    }
                    None => assert_eq!(b.to_bits(), s.to_bits(), "{optimum} {}: {b} differs from {s}", spec.key),
                }
            }
            assert_eq!(best.circuit, start.circuit);
        }
    }
}
