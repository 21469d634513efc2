//! The defects of the 600-probe pass (issue 20), each checked end to end through the binary:
//! optimize on one-axis and single-point windows, the sweep's circuit rule, a window's `set` on
//! a design variable, the thread count, round-off at the bounds checks, a line break in `--set`,
//! keys of components the circuit lacks, a sample interval longer than the period, tampered or
//! foreign journals, `merge --out` onto a shard, and the messages.
//!
//! `SOFTSWITCH_TEST_BIN=PATH cargo test -p softswitch-cli --test reliability` runs the same
//! checks against another build (an older release binary fails them: the defects were real).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test: this build's, or `SOFTSWITCH_TEST_BIN`.
fn bin() -> PathBuf {
    std::env::var_os("SOFTSWITCH_TEST_BIN")
        .map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_softswitch")), PathBuf::from)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// Run the binary from the repository root.
fn run(args: &[&str]) -> Output {
    Command::new(bin()).args(args).current_dir(root()).output().expect("binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "exit {:?}\nstderr: {}", o.status.code(), stderr(o));
}

/// A usage error (exit code 2, no panic) whose message holds every needle.
fn refused(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr should contain {n:?}: {err}");
    }
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softswitch-reliability-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write `text` as `name` in `dir`, a preset extending `presets/<base>.toml` by absolute path.
fn preset_file(dir: &Path, name: &str, base: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    let base = root().join(format!("presets/{base}.toml"));
    std::fs::write(&p, format!("extends = {:?}\n{text}", base.display().to_string())).unwrap();
    p
}

/// A preset of one sweep `p` over `duties` on `presets/<base>.toml`, two periods a run.
fn duty_sweep(dir: &Path, name: &str, base: &str, duties: &str) -> PathBuf {
    preset_file(
        dir,
        name,
        base,
        &format!("max_periods = 2\n[sweep.p]\naxes = [{{ key = \"duty\", values = [{duties}] }}]\n"),
    )
}

/// The line number an error message gives after `file:`.
fn error_line(o: &Output, file: &str) -> String {
    stderr(o).split(&format!("{file}:")).nth(1).and_then(|r| r.split(':').next()).unwrap_or("").to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A two-evaluation optimize file of `windows` (fixed command duty: one simulation a point).
fn optimize_file(dir: &Path, windows: &str) -> PathBuf {
    preset_file(
        dir,
        "opt.toml",
        "baseline",
        &format!(
            "max_periods = 3\n\n[optimize]\nbudget = 2\nseed = 1\nvariables = [\n  {{ key = \"preload_n\", bounds = \
             [20.0, 40.0] }},\n]\n{windows}"
        ),
    )
}

fn optimize(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["optimize", s(file), "--out", s(out), "--quiet", "--no-recheck"];
    a.extend_from_slice(extra);
    run(&a)
}

#[test]
fn optimize_writes_every_output_for_one_axis_and_single_point_windows() {
    // item 2: a one-axis window gets a line plot, a single point a table; --resume too
    let d = tmp("opt-shapes");
    let f = optimize_file(
        &d,
        "[optimize.window.line]\naxes = [{ key = \"load_pressure_mpa\", linspace = [4.5, 6.5, 3] }]\n\n\
         [optimize.window.one]\naxes = [{ key = \"load_pressure_mpa\", values = [5.62] }]\n",
    );
    let out = d.join("out");
    ok(&optimize(&f, &out, &[]));
    for name in ["best.toml", "summary.md", "history.csv", "window-start-line.png", "window-best-line.svg"] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    assert!(!out.join("window-start-one.png").exists(), "a single point gets a table, not a plot");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("`one`: a single point, no plot"), "{summary}");
    assert!(summary.contains("| verdict |"), "{summary}");
    let first = std::fs::read(out.join("summary.md")).unwrap();
    ok(&optimize(&f, &out, &["--resume"]));
    assert_eq!(std::fs::read(out.join("summary.md")).unwrap(), first, "resume gives the same summary");
}

#[test]
fn a_sweep_runs_the_cases_own_circuit_unless_it_lists_circuits() {
    // item 3: the case's circuit without `circuits`; `--set circuit=` with a list is refused
    let d = tmp("circuit-rule");
    let f = duty_sweep(&d, "passive-sweep.toml", "passive", "0.5");
    let out = d.join("out");
    ok(&run(&["sweep", s(&f), "--out", s(&out), "--quiet"]));
    let csv = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let col = r.headers().unwrap().iter().position(|h| h == "circuit").unwrap();
    let circuits: Vec<String> = r.records().map(|x| x.unwrap()[col].to_string()).collect();
    assert_eq!(circuits, ["passive"], "{csv}");

    let o = run(&[
        "sweep",
        "presets/baseline.toml",
        "--only",
        "breakdown",
        "--set",
        "circuit=passive",
        "--out",
        s(&d.join("b")),
    ]);
    refused(&o, &["circuits", "--set circuit=passive", "presets/baseline.toml:"]);
}

#[test]
fn a_window_set_cannot_hold_a_design_variable() {
    // item 4: the searched value would be replaced by the window's
    let d = tmp("set-variable");
    let f = optimize_file(
        &d,
        "[optimize.window.w]\nset = { preload_n = 30 }\naxes = [{ key = \"load_pressure_mpa\", values = [5.0, 6.0] }]\n",
    );
    let o = optimize(&f, &d.join("out"), &[]);
    refused(&o, &["opt.toml:", "optimize.window.w.set.preload_n", "design variable"]);
    let line = error_line(&o, "opt.toml");
    assert_eq!(line, "11", "the line of the window's set: {}", stderr(&o));
}

#[test]
fn thread_counts_are_capped_and_bad_ones_refused() {
    // item 6
    let d = tmp("threads");
    let f = duty_sweep(&d, "one.toml", "baseline", "0.5");
    for bad in ["0", "-1", "2.5"] {
        let o = run(&["sweep", s(&f), "--out", s(&d.join("x")), "--quiet", "--threads", bad]);
        refused(&o, &["--threads", "whole number >= 1"]);
    }
    let o = run(&["sweep", s(&f), "--out", s(&d.join("many")), "--quiet", "--threads", "5000"]);
    ok(&o);
    assert!(stderr(&o).contains("--threads 5000: capped at"), "{}", stderr(&o));
    let o = run(&["optimize", "tests/optimize-tiny.toml", "--threads", "0", "--out", s(&d.join("o"))]);
    refused(&o, &["--threads"]);
}

#[test]
fn round_off_at_a_bound_is_not_a_failed_check() {
    // item 7: a circuit that delivers nothing gave efficiency_with_back_flow = -1.16e-14
    let o = run(&[
        "simulate",
        "presets/dual.toml",
        "--set",
        "passive_diameter_mm=46.34",
        "--set",
        "passive_spring_pressure_mpa=0.7573",
        "--set",
        "passive_spring_rate_kn_m=0.3372",
        "--set",
        "passive_stroke_mm=11.32",
        "--solver",
        "adaptive",
        "--json",
    ]);
    ok(&o);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = doc.get("report").unwrap_or(&doc);
    for k in ["efficiency", "efficiency_with_back_flow", "flow_duty", "flow_duty_with_back_flow"] {
        let v = r[k].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&v), "{k} = {v}");
    }
    assert_eq!(r["valid"], serde_json::Value::Bool(true));
}

#[test]
fn a_value_is_one_toml_value() {
    // item 9: a line break used to end the value and start an assignment that was dropped
    let o = run(&["simulate", "presets/baseline.toml", "--set", "duty=0.5\npreload_n=50"]);
    refused(&o, &["duty", "line break"]);
}

#[test]
fn keys_of_a_component_the_circuit_lacks_are_refused() {
    // item 10: as locked_displacement_mm already was
    for set in ["passive_diameter_mm=40", "relief_crack_pressure_mpa=5", "accumulator_precharge_mpa=7"] {
        let o = run(&["simulate", "presets/baseline.toml", "--set", set]);
        let key = set.split('=').next().unwrap();
        refused(&o, &[key, "has no effect", "soft-switch"]);
    }
    let d = tmp("lacks");
    // a sweep's set, an axis and --set against the circuits it runs
    let sw = preset_file(
        &d,
        "sw.toml",
        "baseline",
        "[sweep.a]\ncircuits = [\"soft-switch\", \"none\"]\nset = { passive_stroke_mm = 5.0 }\naxes = [{ key = \"duty\", values = [0.5] }]\n",
    );
    refused(&run(&["sweep", s(&sw), "--out", s(&d.join("o1"))]), &["sw.toml:4", "sweep.a.set.passive_stroke_mm"]);
    let o = run(&[
        "sweep",
        "presets/baseline.toml",
        "--only",
        "fig413",
        "--set",
        "passive_stroke_mm=5",
        "--out",
        s(&d.join("o2")),
    ]);
    refused(&o, &["passive_stroke_mm", "has no effect"]);
    // the architecture sweep runs passive circuits: its passive keys are accepted (planning only)
    let o = run(&[
        "sweep",
        "presets/baseline.toml",
        "--only",
        "breakdown",
        "--set",
        "passive_stroke_mm=5",
        "--shard",
        "0/1000",
        "--out",
        s(&d.join("o3")),
        "--quiet",
    ]);
    ok(&o);
    // an optimize window's set
    let f = optimize_file(
        &d,
        "[optimize.window.w]\nset = { passive_stroke_mm = 5.0 }\naxes = [{ key = \"duty\", values = [0.5] }]\n",
    );
    refused(&optimize(&f, &d.join("o4"), &[]), &["passive_stroke_mm", "has no effect"]);
}

#[test]
fn a_sample_interval_longer_than_the_period_is_refused() {
    // item 10: it gave a header-only trace.csv, empty plots and exit 0
    let d = tmp("interval");
    let o = run(&["simulate", "presets/baseline.toml", "--out", s(&d), "--sample-interval-us", "1000000"]);
    refused(&o, &["--sample-interval-us", "one row per period"]);
}

/// A finished two-evaluation optimize run in `dir/out` and its file.
fn optimize_run(dir: &Path) -> (PathBuf, PathBuf) {
    let f = optimize_file(dir, "[optimize.window.w]\naxes = [{ key = \"load_pressure_mpa\", values = [5.0, 6.0] }]\n");
    let out = dir.join("out");
    ok(&optimize(&f, &out, &[]));
    (f, out)
}

#[test]
fn journals_that_are_not_this_runs_are_refused() {
    // item 10 and the messages: a tampered score, an empty or foreign journal
    let d = tmp("journals");
    let (f, out) = optimize_run(&d);
    let j = out.join("journal.jsonl");
    let text = std::fs::read_to_string(&j).unwrap();
    assert!(text.contains("\"covered\":"), "{text}");
    let at = text.find("\"covered\":").unwrap() + "\"covered\":".len();
    let digits = text[at..].find(|c: char| !c.is_ascii_digit()).unwrap();
    let tampered = format!("{}9{}", &text[..at], &text[at + digits..]);
    assert_ne!(tampered, text);
    std::fs::write(&j, &tampered).unwrap();
    refused(&optimize(&f, &out, &["--resume"]), &["journal.jsonl:", "corrupt optimize journal", "edited"]);
    std::fs::write(&j, "").unwrap();
    refused(&optimize(&f, &out, &["--resume"]), &["journal.jsonl:1", "empty"]);
    std::fs::write(&j, &text).unwrap();
    // a sweep resumed on an optimize journal
    let o = run(&["sweep", "tests/sweep-small.toml", "--out", s(&out), "--resume", "--quiet"]);
    refused(&o, &["journal.jsonl:1", "optimize journal", "not a sweep journal"]);
    // an optimize resumed on a sweep journal
    let sw = d.join("sweep");
    let one = duty_sweep(&d, "one.toml", "baseline", "0.5, 0.6");
    ok(&run(&["sweep", s(&one), "--out", s(&sw), "--quiet"]));
    refused(&optimize(&f, &sw, &["--resume"]), &["sweep journal", "not an optimize journal"]);

    // a sweep journal row whose status is no status
    let sj = sw.join("journal.jsonl");
    let good = std::fs::read_to_string(&sj).unwrap();
    std::fs::write(&sj, good.replacen("\"ok\"", "\"okk\"", 1)).unwrap();
    let o = run(&["sweep", s(&one), "--out", s(&sw), "--resume", "--quiet"]);
    refused(&o, &["journal.jsonl:2", "corrupt sweep journal", "okk"]);
    std::fs::write(&sj, &good).unwrap();

    // merge --out onto one of its own shards
    let o = run(&["merge", s(&sw), "--out", s(&sw), "--quiet"]);
    refused(&o, &["--out", "one of the shard folders"]);
    assert_eq!(std::fs::read_to_string(&sj).unwrap(), good, "the shard's journal is untouched");
}

#[test]
fn optimize_names_the_line_of_a_duplicate_key() {
    // the messages: the same loader and message as simulate
    let d = tmp("duplicate");
    let f = optimize_file(&d, "[optimize.window.w]\naxes = [{ key = \"duty\", values = [0.5] }]\naxes = []\n");
    let o = optimize(&f, &d.join("out"), &[]);
    refused(&o, &["opt.toml:", "duplicate key"]);
    let line = error_line(&o, "opt.toml");
    assert!(line.parse::<usize>().is_ok(), "a line number: {}", stderr(&o));
}
