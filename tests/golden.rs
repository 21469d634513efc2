//! Golden traces, reports and solver counters of the `design`, `baseline` and `control` presets.
//!
//! Each test runs one preset to cyclic steady state with the default (Euler) solver, exactly as
//! `softswitch simulate` does, and compares three tiers with the files in `tests/golden/`;
//! `baseline.adaptive.*` are the same three for `baseline` with `--set solver=adaptive`, so a
//! change of the adaptive solver's work (steps, rejections, Jacobians, LU factorisations,
//! events) shows as a reviewed diff too:
//!
//! 1. `<preset>.counters.json`: the solver's work counters (steps per period, steps in the run,
//!    periods simulated, the whole `SolveStats`) and the number of trace rows. Compared
//!    **exactly**: an algorithm change shows up as a reviewed diff of this file.
//! 2. `<preset>.report.json`: the `--json` document (flattened `CycleReport` plus stats), minus
//!    `wall_time_s`. Strings, booleans, nulls and whole numbers must match exactly; every float
//!    must satisfy `|new - old| <= 1e-9 * max(|new|, |old|) + floor`, where the floor is set by
//!    the field's unit suffix: `_j` 1e-9 J, `_pa` 1e-3 Pa, `_m` 1e-12 m, `_s` 1e-12 s,
//!    `_m3` 1e-15 m^3, anything else (fractions) 1e-12.
//! 3. `<preset>.trace.csv`: the last period sampled every 200 us (columns of
//!    `TraceRow::COLUMNS`, full round-trip precision). Same header and row count; every value
//!    within `1e-9` relative plus the column's floor: time 1e-12 s, command exact, spool and
//!    positions 1e-12 m, areas 1e-15 m^2, pressures 1e-3 Pa, flows 1e-15 m^3/s, velocities
//!    1e-9 m/s.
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

use serde_json::{Value, json};
use softswitch_cli::simulate_cmd::{JsonReport, write_trace_csv};
use softswitch_core::params::Solver;
use softswitch_core::simulate::simulate_with;
use softswitch_core::trace::{TraceRecorder, TraceRow};

/// Trace sample interval of the golden traces, s.
const TRACE_INTERVAL_S: f64 = 200e-6;
/// Relative tolerance on every float.
const REL: f64 = 1e-9;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden_dir() -> PathBuf {
    root().join("tests/golden")
}

fn updating() -> bool {
    std::env::var_os("UPDATE_GOLDEN").is_some_and(|v| v != "0" && !v.is_empty())
}

/// What one preset produces now.
struct Fresh {
    counters: Value,
    report: Value,
    trace_csv: String,
}

fn compute(name: &str, stem: &str, sets: &[String]) -> Fresh {
    let rel = format!("presets/{name}.toml");
    let (preset, case) = softswitch_cli::load_case(&root().join(&rel), sets).expect("preset loads");
    let mut rec = TraceRecorder::new(TRACE_INTERVAL_S, 1);
    let outcome = simulate_with(&case, &mut rec).expect("preset simulates");
    let last = outcome.report.periods_simulated - 1;
    let rows: Vec<TraceRow> = rec.rows().into_iter().filter(|r| r.period == last).collect();

    let doc = JsonReport::new(&preset.name, Path::new(&rel), sets, &case, &outcome, 0.0);
    let mut report: Value = serde_json::from_str(&doc.to_json().expect("json")).expect("parses");
    if let Value::Object(m) = &mut report {
        m.remove("wall_time_s");
    }
    let r = &outcome.report;
    let mut counters = json!({
        "solver": case.settings.solver.name(),
        "period_steps": r.period_steps,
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

    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("golden-{stem}-{}.csv", std::process::id()));
    write_trace_csv(&tmp, &rows, &case.circuit).expect("trace written");
    let trace_csv = std::fs::read_to_string(&tmp).expect("trace read");
    let _ = std::fs::remove_file(&tmp);
    Fresh { counters, report, trace_csv }
}

fn pretty(v: &Value) -> String {
    serde_json::to_string_pretty(v).expect("json") + "\n"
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

fn close(new: f64, old: f64, floor: f64) -> bool {
    (new - old).abs() <= REL * new.abs().max(old.abs()) + floor
}

fn compare_json(path: &str, key: &str, new: &Value, old: &Value, diffs: &mut Vec<String>) {
    match (new, old) {
        (Value::Object(a), Value::Object(b)) => {
            for k in a.keys().chain(b.keys().filter(|k| !a.contains_key(*k))) {
                let sub = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => compare_json(&sub, k, x, y, diffs),
                    (Some(_), None) => diffs.push(format!("{sub}: new field (not in golden)")),
                    (None, _) => diffs.push(format!("{sub}: missing (in golden)")),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                compare_json(&format!("{path}[{i}]"), key, x, y, diffs);
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let whole = (a.as_u64().or(a.as_i64().map(|v| v as u64)), b.as_u64().or(b.as_i64().map(|v| v as u64)));
            let ok = match whole {
                (Some(x), Some(y)) => x == y,
                _ => match (a.as_f64(), b.as_f64()) {
                    (Some(x), Some(y)) => close(x, y, report_floor(key)),
                    _ => false,
                },
            };
            if !ok {
                diffs.push(format!("{path}: {a} (golden {b})"));
            }
        }
        _ => {
            if new != old {
                diffs.push(format!("{path}: {new} (golden {old})"));
            }
        }
    }
}

fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("").split(',').map(String::from).collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap_or(f64::NAN)).collect())
        .collect();
    (header, rows)
}

fn compare_trace(new: &str, old: &str, diffs: &mut Vec<String>) {
    let (h_new, r_new) = parse_csv(new);
    let (h_old, r_old) = parse_csv(old);
    if h_new != h_old {
        diffs.push(format!("trace header {h_new:?} (golden {h_old:?})"));
        return;
    }
    if r_new.len() != r_old.len() {
        diffs.push(format!("trace has {} rows (golden {})", r_new.len(), r_old.len()));
        return;
    }
    let mut worst: Vec<(usize, usize, f64, f64)> = Vec::new();
    for (i, (a, b)) in r_new.iter().zip(&r_old).enumerate() {
        for (j, col) in h_new.iter().enumerate() {
            let (x, y) = (a.get(j).copied().unwrap_or(f64::NAN), b.get(j).copied().unwrap_or(f64::NAN));
            if !close(x, y, trace_floor(col)) {
                worst.push((i, j, x, y));
            }
        }
    }
    for &(i, j, x, y) in worst.iter().take(10) {
        diffs.push(format!("trace row {} column {}: {x:e} (golden {y:e})", i + 1, h_new[j]));
    }
    if worst.len() > 10 {
        diffs.push(format!("... {} trace values differ in all", worst.len()));
    }
}

/// Compare preset `name`, run with the `sets` overrides, with the golden files `<stem>.*`.
fn check(name: &str, stem: &str, sets: &[String]) {
    let fresh = compute(name, stem, sets);
    let dir = golden_dir();
    let files = [
        (format!("{stem}.counters.json"), pretty(&fresh.counters)),
        (format!("{stem}.report.json"), pretty(&fresh.report)),
        (format!("{stem}.trace.csv"), fresh.trace_csv.clone()),
    ];
    if updating() {
        std::fs::create_dir_all(&dir).expect("golden folder");
        for (f, text) in &files {
            std::fs::write(dir.join(f), text).expect("golden written");
        }
        eprintln!("golden files {stem}.* rewritten in {}", dir.display());
        return;
    }
    let read = |f: &str| {
        std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| {
            panic!("cannot read tests/golden/{f} ({e}); create it with UPDATE_GOLDEN=1 cargo test -p softswitch-cli --test golden")
        })
    };
    let mut diffs = Vec::new();
    // Tier 1: counters, exact.
    let old_counters: Value = serde_json::from_str(&read(&files[0].0)).expect("counters parse");
    if fresh.counters != old_counters {
        diffs.push(format!("solver counters changed:\n  new    {}\n  golden {}", fresh.counters, old_counters));
    }
    // Tier 2: report with tolerances.
    let old_report: Value = serde_json::from_str(&read(&files[1].0)).expect("report parses");
    compare_json("", "", &fresh.report, &old_report, &mut diffs);
    // Tier 3: trace with tolerances.
    compare_trace(&fresh.trace_csv, &read(&files[2].0), &mut diffs);
    if !diffs.is_empty() {
        let mut msg = format!("{stem}: {} differences from tests/golden/:\n", diffs.len());
        for d in &diffs {
            let _ = writeln!(msg, "  {d}");
        }
        msg.push_str("if the model change is intended: UPDATE_GOLDEN=1 cargo test -p softswitch-cli --test golden");
        panic!("{msg}");
    }
}

#[test]
fn design_matches_golden() {
    check("design", "design", &[]);
}

#[test]
fn baseline_matches_golden() {
    check("baseline", "baseline", &[]);
}

/// The adaptive solver's work on the baseline: its counters exactly, its report and trace with
/// the same tolerances as the Euler goldens.
#[test]
fn baseline_adaptive_matches_golden() {
    check("baseline", "baseline.adaptive", &["solver=adaptive".to_string()]);
}

#[test]
fn control_matches_golden() {
    check("control", "control", &[]);
}

/// The comparison itself must be able to fail: a perturbed report and trace are caught.
#[test]
fn comparison_detects_changes() {
    let old =
        json!({"efficiency": 0.7, "steps": 900000, "energy_pump_j": 18.0, "verdict": "proper", "unlock_time_s": null});
    let mut diffs = Vec::new();
    compare_json("", "", &old, &old, &mut diffs);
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
        compare_json("", "", &new, &old, &mut diffs);
        assert_eq!(diffs.len(), 1, "{k}: {diffs:?}");
    }
    let header = TraceRow::COLUMNS.join(",");
    let row = |p: f64| {
        let mut v = vec!["0".to_string(); TraceRow::COLUMNS.len()];
        v[8] = format!("{p:?}");
        v.join(",")
    };
    let a = format!("{header}\n{}\n", row(5.0e6));
    let b = format!("{header}\n{}\n", row(5.0e6 + 1e-2));
    let mut diffs = Vec::new();
    compare_trace(&a, &a, &mut diffs);
    assert!(diffs.is_empty());
    compare_trace(&b, &a, &mut diffs);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
}
