//! End-to-end tests of `optimize`'s robust objectives (`objective = "quantile"` over builds drawn
//! from `[tolerances]`, `objective = "worst"` over scenarios; docs/optimize.md, "Objectives") on
//! small files written here: 2 variables, a 2-point window at the fixed command duty, 3 periods
//! per run, 3 draws, budget 3. The quantile of zero-width builds and the worst of one scenario
//! must give the nominal run's scores; the outputs are the same bytes on 1 and 2 threads and after
//! a resume; a resume with another objective and bad tables are refused with file, line and key.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

fn baseline() -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml").canonicalize().unwrap();
    p.display().to_string()
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softswitch-optimize-robust-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The test problem with `objective` lines in `[optimize]` and `tail` after the window.
fn problem(objective: &str, tail: &str) -> String {
    format!(
        "extends = {:?}\nmax_periods = 3\n\n[optimize]\nbudget = 3\nseed = 3\n{objective}\nvariables = [\n  \
         {{ key = \"preload_n\", bounds = [20.0, 40.0] }},\n  {{ key = \"sleeve_shim_mm\", bounds = [1.5, 4.0] }},\n]\n\n\
         [optimize.window.tiny]\naxes = [\n  {{ key = \"load_pressure_mpa\", values = [5.0, 6.0] }},\n]\n{tail}",
        baseline()
    )
}

const TOLERANCES: &str = "\n[tolerances]\ngap_um = { uniform = 0.20, relative = true }\n\
                          preload_n = { uniform = 0.05, relative = true }\nsleeve_shim_mm = { uniform = 0.05 }\n";

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let f = d.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    f
}

fn optimize(preset: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .arg("optimize")
        .arg(preset)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .arg("--no-recheck")
        .args(extra)
        .output()
        .expect("run softswitch")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "exit {:?}\nstderr: {}", o.status.code(), String::from_utf8_lossy(&o.stderr));
}

/// The column `col` of `history.csv` in `out`, one cell per evaluation.
fn column(out: &Path, col: &str) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = head.iter().position(|h| *h == col).unwrap_or_else(|| panic!("no column {col} in {head:?}"));
    lines.map(|l| l.split(',').nth(i).unwrap().to_string()).collect()
}

const FILES: [&str; 4] = ["history.csv", "best.toml", "summary.md", "journal.jsonl"];

fn same_files(a: &Path, b: &Path) {
    for f in FILES {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between {} and {}", a.display(), b.display());
    }
}

#[test]
fn a_quantile_of_zero_width_builds_is_the_nominal_score() {
    let d = tmp("zero");
    let nominal = write(&d, "nominal", &problem("", ""));
    let zero = "\n[tolerances]\ngap_um = { uniform = 0.0, relative = true }\npreload_n = { uniform = 0.0 }\n";
    let quantile = write(&d, "quantile", &problem("objective = \"quantile\"\nquantile = 0.1\ndraws = 3", zero));
    ok(&optimize(&nominal, &d.join("n"), &[]));
    ok(&optimize(&quantile, &d.join("q"), &[]));
    for col in ["coverage", "objective", "margin", "preload_n", "sleeve_shim_mm"] {
        assert_eq!(column(&d.join("n"), col), column(&d.join("q"), col), "{col}");
    }
    // a nominal run's journal is the format earlier versions wrote: no `robust` header field,
    // no `per_run` in its lines
    let j = std::fs::read_to_string(d.join("n/journal.jsonl")).unwrap();
    let head: serde_json::Value = serde_json::from_str(j.lines().next().unwrap()).unwrap();
    let keys: Vec<&String> = head.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["base_case", "method", "overrides", "preset", "seed", "spec", "version"], "{head}");
    assert!(!j.contains("per_run"), "{j}");
    // the counts are over every build x point: 3 builds of the 2 points
    assert!(column(&d.join("q"), "points").iter().all(|p| p == "6"));
    let summary = std::fs::read_to_string(d.join("q/summary.md")).unwrap();
    assert!(summary.contains("## Objective: the 0.1 quantile over 3 builds"), "{summary}");
    assert!(summary.contains("Simulations in total:"), "{summary}");
}

#[test]
fn the_worst_of_one_scenario_is_a_nominal_run_with_that_key_set() {
    let d = tmp("worst");
    let nominal = write(&d, "nominal", &problem("", ""));
    let worst = write(&d, "worst", &problem("objective = \"worst\"\nscenarios = [ { gap_um = 12.7 } ]", ""));
    ok(&optimize(&nominal, &d.join("n"), &["--set", "gap_um=12.7"]));
    ok(&optimize(&worst, &d.join("w"), &[]));
    let (a, b) = (
        std::fs::read_to_string(d.join("n/history.csv")).unwrap(),
        std::fs::read_to_string(d.join("w/history.csv")).unwrap(),
    );
    assert_eq!(a, b, "every figure of every evaluation");
    // and the scenario changes something: the nominal run without it scores otherwise
    ok(&optimize(&nominal, &d.join("plain"), &[]));
    let plain = std::fs::read_to_string(d.join("plain/history.csv")).unwrap();
    assert_ne!(plain, b, "gap 12.7 um against the preset's");
    let summary = std::fs::read_to_string(d.join("w/summary.md")).unwrap();
    assert!(summary.contains("| coverage, scenario 1 (gap_um = 12.7) |"), "{summary}");
}

#[test]
fn robust_objectives_give_the_same_bytes_on_threads_and_after_a_resume() {
    let d = tmp("bytes");
    let wear = "\n[wear]\nkey = \"gap_um\"\nvalues = [12.7, 31.2]\n";
    let q =
        write(&d, "q", &problem("objective = \"quantile\"\nquantile = 0.1\ndraws = 3", &format!("{TOLERANCES}{wear}")));
    let (a, b) = (d.join("t1"), d.join("t2"));
    ok(&optimize(&q, &a, &["--threads", "1"]));
    ok(&optimize(&q, &b, &["--threads", "2"]));
    same_files(&a, &b);
    let summary = std::fs::read_to_string(a.join("summary.md")).unwrap();
    assert!(summary.contains("## Wear\n\nThe best design at its nominal values with `gap_um`"), "{summary}");
    // builds that differ: the zero-width run's coverage is not repeated by every build
    let j = std::fs::read_to_string(a.join("journal.jsonl")).unwrap();
    assert!(j.contains("\"per_run\":["), "{j}");
    // a cut last line, resumed
    let r = d.join("resumed");
    ok(&optimize(&q, &r, &["--budget", "2"]));
    let jr = r.join("journal.jsonl");
    let text = std::fs::read_to_string(&jr).unwrap();
    let keep = text.trim_end().rfind('\n').unwrap() + 40;
    std::fs::write(&jr, &text[..keep]).unwrap();
    ok(&optimize(&q, &r, &["--resume"]));
    same_files(&a, &r);
    // the worst objective on two threads too
    let w = write(&d, "w", &problem("objective = \"worst\"\nscenarios = [ { gap_um = 12.7 }, { gap_um = 31.2 } ]", ""));
    ok(&optimize(&w, &d.join("w1"), &["--threads", "1"]));
    ok(&optimize(&w, &d.join("w2"), &["--threads", "2"]));
    same_files(&d.join("w1"), &d.join("w2"));
    // a resume with another objective is refused, naming it
    let other =
        write(&d, "q", &problem("objective = \"quantile\"\nquantile = 0.2\ndraws = 3", &format!("{TOLERANCES}{wear}")));
    let o = optimize(&other, &a, &["--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("the objective"), "{err}");
    // and one with other tolerances
    let other = write(
        &d,
        "q",
        &problem(
            "objective = \"quantile\"\nquantile = 0.1\ndraws = 3",
            &format!("{}{wear}", TOLERANCES.replace("0.05 }", "0.04 }")),
        ),
    );
    let o = optimize(&other, &a, &["--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("the [tolerances] or [wear] table"), "{err}");
}

#[test]
fn bad_objective_tables_name_file_line_and_key() {
    let d = tmp("bad");
    let q = |lines: &str| problem(lines, TOLERANCES);
    // the [optimize] table starts on line 4: budget 5, seed 6, the objective lines from 7
    let cases: Vec<(&str, String, &str, &str)> = vec![
        ("unknown", q("objective = \"median\""), ":7: key `optimize.objective`", "unknown objective \"median\""),
        (
            "quantile-range",
            q("objective = \"quantile\"\nquantile = 1.5\ndraws = 3"),
            ":8: key `optimize.quantile`",
            "allowed 0 < quantile < 1",
        ),
        (
            "draws-range",
            q("objective = \"quantile\"\nquantile = 0.1\ndraws = 0"),
            ":9: key `optimize.draws`",
            "expected a whole number 1..65536",
        ),
        (
            "no-tolerances",
            problem("objective = \"quantile\"\nquantile = 0.1\ndraws = 3", ""),
            ":7: key `optimize.objective`",
            "[tolerances]",
        ),
        ("tolerances-nominal", q(""), ":18: key `tolerances`", "read only with objective = \"quantile\""),
        (
            "tolerance-axis",
            problem(
                "objective = \"quantile\"\nquantile = 0.1",
                "\n[tolerances]\nload_pressure_mpa = { uniform = 0.1 }\n",
            ),
            ":20: key `tolerances.load_pressure_mpa`",
            "is an axis of window `tiny`",
        ),
        (
            "empty-scenarios",
            problem("objective = \"worst\"\nscenarios = []", ""),
            ":8: key `optimize.scenarios`",
            "at least one",
        ),
        (
            "scenario-key",
            problem("objective = \"worst\"\nscenarios = [\n  { gap_um = 12.7 },\n  { gapp_um = 31.2 },\n]", ""),
            ":10: key `optimize.scenarios[1].gapp_um`",
            "unknown key `gapp_um`",
        ),
        (
            "scenario-range",
            problem("objective = \"worst\"\nscenarios = [\n  { gap_um = -1.0 },\n]", ""),
            ":9: key `optimize.scenarios[0].gap_um`",
            "-1 is out of range",
        ),
        (
            "scenario-axis",
            problem("objective = \"worst\"\nscenarios = [ { load_pressure_mpa = 5.5 } ]", ""),
            ":8: key `optimize.scenarios[0].load_pressure_mpa`",
            "is an axis of window `tiny`",
        ),
        (
            "field-of-another",
            problem("quantile = 0.1", ""),
            ":7: key `optimize.quantile`",
            "belongs to objective = \"quantile\"",
        ),
    ];
    for (name, text, at, what) in cases {
        let f = write(&d, name, &text);
        let o = optimize(&f, &d.join(format!("out-{name}")), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        let want = format!("{}{at}", f.display());
        assert!(err.contains(&want), "{name}: expected `{want}` in: {err}");
        assert!(err.contains(what), "{name}: expected `{what}` in: {err}");
    }
}
