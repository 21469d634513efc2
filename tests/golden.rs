//! Golden traces, reports and solver counters of every case preset, with both solvers.
//!
//! Every top-level `presets/*.toml` is a case preset (`presets/optimize/`, `presets/robust/` and
//! `presets/calibrate/` hold study specs, not cases) and has two goldens in `tests/golden/`:
//! `<preset>.*` run with the Euler solver and `<preset>.adaptive.*` with the adaptive one. The
//! file stem names the solver of the run, whichever one the preset itself names: a preset with no
//! `solver` key (all of them but `calibrated`) runs as is for Euler and with
//! `--set solver=adaptive`; a preset that names `solver = "adaptive"` (`calibrated`, whose
//! calibration ran that solver) runs as is for `<preset>.adaptive.*` and with `--set solver=euler`
//! for `<preset>.*`. The `overrides` of the report file say which `--set` was used. The generated
//! tests are `<preset>::euler` and `<preset>::adaptive` (the preset's file stem, `-` written `_`),
//! so a failing preset is named in the test list; `every_preset_has_goldens` fails when a preset
//! file has no tests or goldens, or goldens or tests exist for a preset file that is gone.
//!
//! Each run goes to cyclic steady state exactly as `softswitch simulate` does, and three tiers are
//! compared with the files:
//!
//! 1. `<stem>.counters.json`: the solver's work counters (steps per period, steps in the run,
//!    periods simulated, the whole `SolveStats`), the step control (Euler `time_step_s`, adaptive
//!    `rtol`/`atol`) and the number of trace rows. Compared **exactly**: an algorithm change shows up
//!    as a reviewed diff of this file.
//! 2. `<stem>.report.json`: the `--json` document (flattened `RunReport` plus stats), minus
//!    `wall_time_s`. Strings, booleans, nulls and whole numbers must match exactly; every float
//!    must satisfy `|new - old| <= 1e-9 * max(|new|, |old|) + floor`, where the floor is set by
//!    the field's unit suffix: `_j` 1e-9 J, `_pa` 1e-3 Pa, `_m` 1e-12 m, `_s` 1e-12 s,
//!    `_m3` 1e-15 m^3, anything else (fractions) 1e-12.
//! 3. `<stem>.trace.csv`: the last period (columns of `TraceRow::COLUMNS` the circuit has, full
//!    round-trip precision), sampled every 200 us for the four goldens that predate issue 22
//!    (`design`, `baseline`, `baseline.adaptive`, `control`: 750 rows, kept byte for byte) and, for
//!    the others, every smallest multiple of 200 us that keeps the period within 100 rows (1.6 ms
//!    for the 0.138-0.152 s periods of today's presets). Same header and row count; every value
//!    within `1e-9` relative plus the column's floor: time 1e-12 s, command exact, spool and
//!    positions 1e-12 m, areas 1e-15 m^2, pressures 1e-3 Pa, flows 1e-15 m^3/s, velocities
//!    1e-9 m/s.
//!
//! **Exact mode**: with `GOLDEN_EXACT=1` every float of the report and the trace must match the
//! golden bit for bit (`f64::to_bits`, so `-0.0` differs from `0.0`) instead of within the
//! tolerances. The files can hold that: the report is written by serde_json (shortest round-trip
//! text) and read back with its `float_roundtrip` feature, the trace with `{:?}` (shortest
//! round-trip text) and read back with `str::parse`; `formats_round_trip` checks both. This is how
//! a refactor of the model proves it changed no bit:
//!
//! ```text
//! GOLDEN_EXACT=1 cargo test -p softswitch-cli --test golden
//! ```
//!
//! The other way is to re-mint and see that no file changed:
//! `UPDATE_GOLDEN=1 cargo test -p softswitch-cli --test golden && git diff --exit-code tests/golden`.
//!
//! The model is deterministic and uses `libm` for every transcendental function, so the same
//! code gives the same bits on every platform; the tolerances only absorb harmless last-digit
//! noise and are far below anything a model change produces.
//!
//! When a model change is intended, regenerate the files and review the diff:
//!
//! ```text
//! UPDATE_GOLDEN=1 cargo test -p softswitch-cli --test golden
//! git diff --stat tests/golden/
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{Value, json};
use softswitch_cli::simulate_cmd::{JsonReport, fmt_f64, write_trace_csv};
use softswitch_core::params::Solver;
use softswitch_core::simulate::simulate_with;
use softswitch_core::trace::{TraceRecorder, TraceRow};

/// Every case preset (`presets/<file>.toml`): the test module (the file stem with `-` as `_`) and
/// the file stem. Each gets the tests `<module>::euler` and `<module>::adaptive`.
macro_rules! golden_presets {
    ($($module:ident => $file:literal),* $(,)?) => {
        /// File stems of the presets that have golden tests (see `every_preset_has_goldens`).
        const PRESETS: &[&str] = &[$($file),*];
        $(
            mod $module {
                #[test]
                fn euler() {
                    super::check($file, super::Solver::Euler);
                }

                #[test]
                fn adaptive() {
                    super::check($file, super::Solver::Adaptive);
                }
            }
        )*
    };
}

golden_presets! {
    accumulator => "accumulator",
    baseline => "baseline",
    calibrated => "calibrated",
    check_valve => "check-valve",
    control => "control",
    design => "design",
    dual => "dual",
    flow_high => "flow-high",
    flow_low => "flow-low",
    optimized => "optimized",
    optimized_robust => "optimized-robust",
    passive => "passive",
    period_high => "period-high",
    period_low => "period-low",
    preload_high => "preload-high",
    preload_low => "preload-low",
    pressure_high => "pressure-high",
    pressure_low => "pressure-low",
    relief => "relief",
    twin => "twin",
    unlock_high => "unlock-high",
    unlock_low => "unlock-low",
    updated_1 => "updated-1",
    updated_2 => "updated-2",
    updated_3 => "updated-3",
}

/// Base trace sample interval of the golden traces, s.
const TRACE_INTERVAL_S: f64 = 200e-6;
/// Most trace rows of a golden made after issue 22 (one period).
const MAX_TRACE_ROWS: usize = 100;
/// Goldens made before issue 22, sampled every 200 us whatever their period (750 rows); kept as
/// they were so that their files did not change.
const TRACES_EVERY_200_US: &[&str] = &["design", "baseline", "baseline.adaptive", "control"];
/// The three files of a golden, by suffix after the stem.
const SUFFIXES: [&str; 3] = ["counters.json", "report.json", "trace.csv"];
/// Relative tolerance on every float.
const REL: f64 = 1e-9;
const REMINT: &str = "UPDATE_GOLDEN=1 cargo test -p softswitch-cli --test golden";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden_dir() -> PathBuf {
    root().join("tests/golden")
}

fn flag(name: &str) -> bool {
    std::env::var_os(name).is_some_and(|v| v != "0" && !v.is_empty())
}

fn updating() -> bool {
    flag("UPDATE_GOLDEN")
}

fn exact() -> bool {
    flag("GOLDEN_EXACT")
}

/// Stem of the golden files of `preset` run with `solver`.
fn stem(preset: &str, solver: Solver) -> String {
    match solver {
        Solver::Euler => preset.to_string(),
        Solver::Adaptive => format!("{preset}.adaptive"),
    }
}

/// Trace sample interval of the golden `stem` for a switching period of `period` s.
fn trace_interval(stem: &str, period: f64) -> f64 {
    if TRACES_EVERY_200_US.contains(&stem) {
        return TRACE_INTERVAL_S;
    }
    let k = (period / (MAX_TRACE_ROWS as f64 * TRACE_INTERVAL_S)).ceil().max(1.0);
    k * TRACE_INTERVAL_S
}

/// What one run produces now.
struct Fresh {
    counters: Value,
    report: Value,
    trace_csv: String,
}

/// One golden run: preset file stem, solver, the golden stem and the overrides it runs with.
struct Run {
    preset: String,
    solver: Solver,
    stem: String,
    sets: Vec<String>,
}

impl Run {
    fn new(preset: &str, solver: Solver) -> Self {
        // The solver the file chain resolves to; the other one is chosen with `--set solver=`.
        let (_, own) = load(preset, &[]);
        let sets = if own.settings.solver == solver { Vec::new() } else { vec![format!("solver={}", solver.name())] };
        Run { preset: preset.to_string(), solver, stem: stem(preset, solver), sets }
    }

    fn rel(&self) -> String {
        format!("presets/{}.toml", self.preset)
    }

    /// "preset `x`, adaptive solver (--set solver=adaptive)", for messages.
    fn label(&self) -> String {
        let sets: String = self.sets.iter().map(|s| format!(" --set {s}")).collect();
        let how = if sets.is_empty() { " (no override)".to_string() } else { format!(" ({})", sets.trim()) };
        format!("preset `{}` ({}), {} solver{how}", self.preset, self.rel(), self.solver.name())
    }
}

fn load(preset: &str, sets: &[String]) -> (softswitch_core::preset::Preset, softswitch_core::Case) {
    let rel = format!("presets/{preset}.toml");
    softswitch_cli::load_case(&root().join(&rel), sets)
        .unwrap_or_else(|e| panic!("preset `{preset}`: {rel} with overrides {sets:?} does not load: {e:#}"))
}

fn compute(run: &Run) -> Fresh {
    let rel = run.rel();
    let (preset, case) = load(&run.preset, &run.sets);
    assert_eq!(case.settings.solver, run.solver, "{}: the overrides do not choose the solver", run.label());
    let interval = trace_interval(&run.stem, case.params.period);
    let mut rec = TraceRecorder::new(interval, 1);
    let outcome = simulate_with(&case, &mut rec).unwrap_or_else(|e| panic!("{}: does not simulate: {e}", run.label()));
    let last = outcome.report.periods_simulated - 1;
    let rows: Vec<TraceRow> = rec.rows().into_iter().filter(|r| r.period == last).collect();
    if !TRACES_EVERY_200_US.contains(&run.stem.as_str()) {
        assert!(
            rows.len() <= MAX_TRACE_ROWS + 1,
            "{}: {} trace rows at {interval} s, more than {MAX_TRACE_ROWS}",
            run.label(),
            rows.len()
        );
    }

    let doc = JsonReport::new(&preset.name, Path::new(&rel), &run.sets, &case, &outcome, 0.0);
    let text = doc.to_json().unwrap_or_else(|e| panic!("{}: the report does not serialise: {e}", run.label()));
    let mut report: Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: the report is not JSON: {e}", run.label()));
    if let Value::Object(m) = &mut report {
        m.remove("wall_time_s");
    }
    let r = &outcome.report;
    let mut counters = json!({
        "solver": case.settings.solver.name(),
        "period_steps": r.period.period_steps,
        "steps": r.steps,
        "periods_simulated": r.periods_simulated,
        "steady_state_reached": r.steady_state_reached,
        "stats": outcome.stats,
        "trace_rows": rows.len(),
    });
    // the step control each solver runs with
    match case.settings.solver {
        Solver::Euler => counters["time_step_s"] = json!(case.settings.time_step),
        Solver::Adaptive => {
            counters["rtol"] = json!(case.settings.rtol);
            counters["atol"] = json!(case.settings.atol);
        }
    }

    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("golden-{}-{}.csv", run.stem, std::process::id()));
    write_trace_csv(&tmp, &rows, &case)
        .unwrap_or_else(|e| panic!("{}: cannot write the trace to {}: {e:#}", run.label(), tmp.display()));
    let trace_csv = std::fs::read_to_string(&tmp)
        .unwrap_or_else(|e| panic!("{}: cannot read the trace back from {}: {e}", run.label(), tmp.display()));
    let _ = std::fs::remove_file(&tmp);
    Fresh { counters, report, trace_csv }
}

fn pretty(v: &Value) -> String {
    serde_json::to_string_pretty(v).expect("a serde_json::Value always serialises") + "\n"
}

/// Floor of the absolute tolerance of a report field, from its unit suffix.
fn report_floor(key: &str) -> f64 {
    if key.ends_with("_j") {
        1e-9
    } else if key.ends_with("_pa") {
        1e-3
    } else if key.ends_with("_m3") {
        1e-15
    } else {
        1e-12 // _m, _s and fractions
    }
}

/// Floor of the absolute tolerance of a trace column, from its unit suffix.
fn trace_floor(column: &str) -> f64 {
    match column {
        "period" | "command" => 0.0,
        c if c.ends_with("_pa") => 1e-3,
        c if c.ends_with("_m2") => 1e-15,
        c if c.ends_with("_m3s") => 1e-15,
        c if c.ends_with("_ms") => 1e-9,
        _ => 1e-12, // _s and _m
    }
}

/// How floats are compared: within the stated tolerances, or bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Tolerant,
    Exact,
}

fn mode() -> Mode {
    if exact() { Mode::Exact } else { Mode::Tolerant }
}

fn close(new: f64, old: f64, floor: f64, mode: Mode) -> bool {
    match mode {
        Mode::Exact => new.to_bits() == old.to_bits(),
        Mode::Tolerant => (new - old).abs() <= REL * new.abs().max(old.abs()) + floor,
    }
}

/// `new (golden old, relative difference)` for a message.
fn describe(new: f64, old: f64) -> String {
    let rel = (new - old).abs() / new.abs().max(old.abs());
    if rel.is_finite() && rel > 0.0 {
        format!("{new:?} (golden {old:?}, {rel:.1e} relative)")
    } else {
        format!("{new:?} (golden {old:?})")
    }
}

fn compare_json(path: &str, key: &str, new: &Value, old: &Value, mode: Mode, diffs: &mut Vec<String>) {
    match (new, old) {
        (Value::Object(a), Value::Object(b)) => {
            for k in a.keys().chain(b.keys().filter(|k| !a.contains_key(*k))) {
                let sub = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => compare_json(&sub, k, x, y, mode, diffs),
                    (Some(_), None) => diffs.push(format!("{sub}: new field (not in golden)")),
                    (None, _) => diffs.push(format!("{sub}: missing (in golden)")),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                compare_json(&format!("{path}[{i}]"), key, x, y, mode, diffs);
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let whole = |n: &serde_json::Number| n.as_u64().or(n.as_i64().map(|v| v as u64));
            match (whole(a), whole(b)) {
                (Some(x), Some(y)) => {
                    if x != y {
                        diffs.push(format!("{path}: {a} (golden {b})"));
                    }
                }
                _ => match (a.as_f64(), b.as_f64()) {
                    (Some(x), Some(y)) => {
                        if !close(x, y, report_floor(key), mode) {
                            diffs.push(format!("{path}: {}", describe(x, y)));
                        }
                    }
                    _ => diffs.push(format!("{path}: {a} (golden {b})")),
                },
            }
        }
        _ => {
            if new != old {
                diffs.push(format!("{path}: {new} (golden {old})"));
            }
        }
    }
}

/// Header and rows of a trace CSV; an error names the line and column of a value that is no number.
fn parse_csv(text: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
        let mut row = Vec::new();
        for (j, v) in l.split(',').enumerate() {
            let col = header.get(j).map_or("(no such column)", String::as_str);
            row.push(v.parse::<f64>().map_err(|e| format!("line {} column {col}: `{v}` is no number ({e})", i + 2))?);
        }
        rows.push(row);
    }
    Ok((header, rows))
}

fn compare_trace(new: &str, old: &str, mode: Mode, diffs: &mut Vec<String>) {
    let (h_new, r_new) = match parse_csv(new) {
        Ok(t) => t,
        Err(e) => return diffs.push(format!("the new trace does not parse: {e}")),
    };
    let (h_old, r_old) = match parse_csv(old) {
        Ok(t) => t,
        Err(e) => return diffs.push(format!("the golden does not parse: {e}")),
    };
    if h_new != h_old {
        let at = h_new.iter().zip(&h_old).position(|(a, b)| a != b).unwrap_or(h_new.len().min(h_old.len()));
        let col = |h: &[String]| h.get(at).map_or("(none)".to_string(), |c| format!("`{c}`"));
        diffs.push(format!(
            "header differs from column {}: {} (golden {}); {} columns (golden {})",
            at + 1,
            col(&h_new),
            col(&h_old),
            h_new.len(),
            h_old.len()
        ));
        return;
    }
    if r_new.len() != r_old.len() {
        diffs.push(format!("{} rows (golden {})", r_new.len(), r_old.len()));
        return;
    }
    let mut worst: Vec<(usize, usize, f64, f64)> = Vec::new();
    for (i, (a, b)) in r_new.iter().zip(&r_old).enumerate() {
        if a.len() != b.len() {
            diffs.push(format!("row {}: {} values (golden {})", i + 1, a.len(), b.len()));
            continue;
        }
        for (j, col) in h_new.iter().enumerate() {
            let (x, y) = (a.get(j).copied().unwrap_or(f64::NAN), b.get(j).copied().unwrap_or(f64::NAN));
            if !close(x, y, trace_floor(col), mode) {
                worst.push((i, j, x, y));
            }
        }
    }
    for &(i, j, x, y) in worst.iter().take(10) {
        diffs.push(format!("row {} column {}: {}", i + 1, h_new[j], describe(x, y)));
    }
    if worst.len() > 10 {
        diffs.push(format!("... {} trace values differ in all", worst.len()));
    }
}

/// Compare preset `preset` (`presets/<preset>.toml`) run with `solver` with its golden files.
fn check(preset: &str, solver: Solver) {
    let run = Run::new(preset, solver);
    let started = Instant::now();
    let fresh = compute(&run);
    eprintln!("{}: simulated in {:.2} s", run.stem, started.elapsed().as_secs_f64());
    let dir = golden_dir();
    let name = |suffix: &str| format!("{}.{suffix}", run.stem);
    let texts = [pretty(&fresh.counters), pretty(&fresh.report), fresh.trace_csv.clone()];
    if updating() {
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
        for (suffix, text) in SUFFIXES.iter().zip(&texts) {
            let path = dir.join(name(suffix));
            std::fs::write(&path, text)
                .unwrap_or_else(|e| panic!("{}: cannot write {}: {e}", run.label(), path.display()));
        }
        eprintln!("golden files {}.* rewritten in {}", run.stem, dir.display());
        return;
    }
    let read = |f: &str| {
        std::fs::read_to_string(dir.join(f))
            .unwrap_or_else(|e| panic!("{}: cannot read tests/golden/{f} ({e}); create it with {REMINT}", run.label()))
    };
    let read_json = |f: &str, diffs: &mut Vec<String>| -> Option<Value> {
        serde_json::from_str(&read(f)).map_err(|e| diffs.push(format!("tests/golden/{f}: not JSON: {e}"))).ok()
    };
    let mode = mode();
    let mut diffs = Vec::new();
    let add = |file: &str, found: Vec<String>, diffs: &mut Vec<String>| {
        diffs.extend(found.into_iter().map(|d| format!("tests/golden/{file}: {d}")));
    };
    // Tier 1: counters, exact (whatever the mode).
    let file = name(SUFFIXES[0]);
    if let Some(old) = read_json(&file, &mut diffs) {
        let mut found = Vec::new();
        compare_json("", "", &fresh.counters, &old, Mode::Exact, &mut found);
        add(&file, found, &mut diffs);
    }
    // Tier 2: report, with tolerances or exact.
    let file = name(SUFFIXES[1]);
    if let Some(old) = read_json(&file, &mut diffs) {
        let mut found = Vec::new();
        compare_json("", "", &fresh.report, &old, mode, &mut found);
        add(&file, found, &mut diffs);
    }
    // Tier 3: trace, with tolerances or exact.
    let file = name(SUFFIXES[2]);
    let mut found = Vec::new();
    compare_trace(&fresh.trace_csv, &read(&file), mode, &mut found);
    add(&file, found, &mut diffs);
    if !diffs.is_empty() {
        let how = match mode {
            Mode::Exact => "bit for bit (GOLDEN_EXACT=1)",
            Mode::Tolerant => "within the stated tolerances",
        };
        let n = diffs.len();
        let what = if n == 1 { "difference" } else { "differences" };
        let mut msg = format!("{}: {n} {what} from its goldens, compared {how}:\n", run.label());
        for d in &diffs {
            let _ = writeln!(msg, "  {d}");
        }
        let _ = write!(msg, "if the model change is intended: {REMINT}, then review git diff tests/golden");
        panic!("{msg}");
    }
}

/// File stems of the case presets: the top-level `presets/*.toml` files.
fn preset_files() -> Vec<String> {
    let dir = root().join("presets");
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    let mut stems: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem().and_then(|s| s.to_str()).map(String::from))
        .collect();
    stems.sort();
    stems
}

/// A new preset cannot be forgotten: every case preset has tests and goldens for both solvers,
/// and every test and golden file belongs to a preset that exists.
#[test]
fn every_preset_has_goldens() {
    let files = preset_files();
    let mut problems = Vec::new();
    for p in &files {
        if !PRESETS.contains(&p.as_str()) {
            problems.push(format!(
                "presets/{p}.toml has no golden tests: add `{} => \"{p}\",` to golden_presets! in tests/golden.rs, \
                 then mint its goldens with {REMINT}",
                p.replace('-', "_")
            ));
        }
    }
    for p in PRESETS {
        if !files.iter().any(|f| f == p) {
            problems.push(format!(
                "golden_presets! in tests/golden.rs lists `{p}`, but presets/{p}.toml does not exist: remove it \
                 and its files tests/golden/{p}.* and tests/golden/{p}.adaptive.*"
            ));
        }
    }
    // Every file in tests/golden/ but the README is a golden of a preset that exists.
    let dir = golden_dir();
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    let mut golden: Vec<String> =
        entries.filter_map(|e| e.ok()).filter_map(|e| e.file_name().to_str().map(String::from)).collect();
    golden.sort();
    for f in golden.iter().filter(|f| *f != "README.md") {
        let stem = SUFFIXES.iter().find_map(|s| f.strip_suffix(&format!(".{s}")));
        let preset = stem.map(|s| s.strip_suffix(".adaptive").unwrap_or(s));
        match preset {
            Some(p) if files.iter().any(|x| x == p) => {}
            Some(p) => problems.push(format!(
                "tests/golden/{f} is the golden of preset `{p}`, but presets/{p}.toml does not exist: remove the file"
            )),
            None => problems.push(format!(
                "tests/golden/{f} is no golden file (<preset>[.adaptive].{{{}}}): remove it or name it so",
                SUFFIXES.join(",")
            )),
        }
    }
    // While minting, the per-preset tests are writing the files at the same time.
    if !updating() {
        for p in &files {
            for solver in [Solver::Euler, Solver::Adaptive] {
                for s in SUFFIXES {
                    let f = format!("{}.{s}", stem(p, solver));
                    if !golden.contains(&f) {
                        problems.push(format!(
                            "preset `{p}` (presets/{p}.toml) has no golden tests/golden/{f} ({} solver): mint it with {REMINT}",
                            solver.name()
                        ));
                    }
                }
            }
        }
    }
    assert!(problems.is_empty(), "{} problems with the golden set:\n  {}", problems.len(), problems.join("\n  "));
}

/// The text formats of the golden files hold every bit: serde_json's (with `float_roundtrip`)
/// and the trace's `{:?}`, over awkward values and a spread of bit patterns.
#[test]
fn formats_round_trip() {
    let mut values = vec![
        0.0,
        -0.0,
        1e-6,
        0.1 + 0.2,
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 3.0, // subnormal
        f64::MAX,
        f64::from_bits(0x000F_FFFF_FFFF_FFFF), // largest subnormal
        9007199254740994.0,                    // 2^53 + 2
        1.0 - f64::EPSILON / 2.0,
        6.316666666666667e-5,
    ];
    // a deterministic spread of finite bit patterns (xorshift)
    let mut s = 0x9E37_79B9_7F4A_7C15_u64;
    while values.len() < 20_000 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let v = f64::from_bits(s);
        if v.is_finite() {
            values.push(v);
        }
    }
    for v in values {
        let json = pretty(&json!({ "x": v }));
        let back: Value = serde_json::from_str(&json).expect("serde_json reads what it wrote");
        let b = back["x"].as_f64().expect("a number");
        assert_eq!(b.to_bits(), v.to_bits(), "serde_json: {v:?} written as {json} reads back as {b:?}");
        let text = fmt_f64(v);
        let b: f64 = text.parse().expect("the trace's text parses");
        assert_eq!(b.to_bits(), v.to_bits(), "trace: {v:?} written as {text} reads back as {b:?}");
    }
}

/// The comparison itself must be able to fail: a perturbed report and trace are caught, and a
/// change in the last bit passes the tolerances but not exact mode.
#[test]
fn comparison_detects_changes() {
    let old =
        json!({"efficiency": 0.7, "steps": 900000, "energy_pump_j": 18.0, "verdict": "proper", "unlock_time_s": null});
    for mode in [Mode::Tolerant, Mode::Exact] {
        let mut diffs = Vec::new();
        compare_json("", "", &old, &old, mode, &mut diffs);
        assert!(diffs.is_empty(), "{diffs:?}");
        for (k, v) in [
            ("efficiency", json!(0.7 * (1.0 + 1e-8))),
            ("steps", json!(900001)),
            ("energy_pump_j", json!(18.0 + 1e-6)),
            ("verdict", json!("early-unlock")),
            ("unlock_time_s", json!(0.1)),
        ] {
            let mut new = old.clone();
            new[k] = v;
            let mut diffs = Vec::new();
            compare_json("", "", &new, &old, mode, &mut diffs);
            assert_eq!(diffs.len(), 1, "{k}: {diffs:?}");
        }
    }
    let next = |x: f64| f64::from_bits(x.to_bits() + 1);
    let mut new = old.clone();
    new["efficiency"] = json!(next(0.7));
    let mut diffs = Vec::new();
    compare_json("", "", &new, &old, Mode::Tolerant, &mut diffs);
    assert!(diffs.is_empty(), "{diffs:?}");
    compare_json("", "", &new, &old, Mode::Exact, &mut diffs);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    assert!(diffs[0].starts_with("efficiency: "), "{diffs:?}");

    let header = TraceRow::COLUMNS.join(",");
    let row = |p: f64| {
        let mut v = vec!["0".to_string(); TraceRow::COLUMNS.len()];
        v[8] = format!("{p:?}");
        v.join(",")
    };
    let a = format!("{header}\n{}\n", row(5.0e6));
    let b = format!("{header}\n{}\n", row(5.0e6 + 1e-2));
    let c = format!("{header}\n{}\n", row(next(5.0e6)));
    for mode in [Mode::Tolerant, Mode::Exact] {
        let mut diffs = Vec::new();
        compare_trace(&a, &a, mode, &mut diffs);
        assert!(diffs.is_empty());
        compare_trace(&b, &a, mode, &mut diffs);
        assert_eq!(diffs.len(), 1, "{diffs:?}");
        assert!(diffs[0].contains(TraceRow::COLUMNS[8]), "{diffs:?}");
    }
    let mut diffs = Vec::new();
    compare_trace(&c, &a, Mode::Tolerant, &mut diffs);
    assert!(diffs.is_empty(), "{diffs:?}");
    compare_trace(&c, &a, Mode::Exact, &mut diffs);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    // -0.0 and 0.0 are the same within tolerance, not bit for bit
    let z = format!("{header}\n{}\n", row(-0.0));
    let mut diffs = Vec::new();
    compare_trace(&z, &format!("{header}\n{}\n", row(0.0)), Mode::Exact, &mut diffs);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    // a value that is no number is reported with its line and column, not read as NaN
    let bad = a.replace("5000000.0", "5e6x");
    let mut diffs = Vec::new();
    compare_trace(&a, &bad, Mode::Tolerant, &mut diffs);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    assert!(diffs[0].contains("line 2") && diffs[0].contains(TraceRow::COLUMNS[8]), "{diffs:?}");
}
