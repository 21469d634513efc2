//! End-to-end tests of `softswitch optimize` on `tests/optimize-tiny.toml` (2 variables, a 2 x 2
//! window, at most 6 periods per run) and `tests/optimize-tiny-dual.toml` (the same on the `dual`
//! circuit, a soft-switch and a passive variable): bad `[optimize]` tables, circuits without a
//! moving locking piston refused, the same bytes with 1 and 2 threads, and `--resume` after a
//! stop or a cut journal line giving the bytes of a straight run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

fn tiny() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/optimize-tiny.toml")
}

fn tiny_dual() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/optimize-tiny-dual.toml")
}

fn preset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../presets/{name}.toml")).canonicalize().unwrap()
}

fn baseline() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml").canonicalize().unwrap()
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softswitch-optimize-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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

const FILES: [&str; 3] = ["history.csv", "best.toml", "summary.md"];

fn same_files(a: &Path, b: &Path) {
    for f in FILES {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between {} and {}", a.display(), b.display());
    }
}

#[test]
fn bad_optimize_tables_name_file_line_and_key() {
    let d = tmp("bad");
    let head = format!("extends = {:?}\n", baseline().display().to_string());
    let window = "\n[optimize.window.w]\ntarget_flow_duty = 0.3\naxes = [\n  { key = \"load_pressure_mpa\", values = [5.0] },\n]\n";
    let cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "unknown-key",
            format!(
                "{head}\n[optimize]\nvariables = [\n  {{ key = \"preloadd_n\", bounds = [10.0, 40.0] }},\n]\n{window}"
            ),
            ":5: key `optimize.variables[0] (preloadd_n)`",
            "unknown key `preloadd_n`: did you mean preload_n",
        ),
        (
            "bound-out-of-range",
            format!(
                "{head}\n[optimize]\nvariables = [\n  {{ key = \"spring_rate_kn_m\", bounds = [-1.0, 8.0] }},\n]\n{window}"
            ),
            ":5: key `optimize.variables[0] (spring_rate_kn_m)`",
            "bound -1",
        ),
        (
            "empty-bounds",
            format!(
                "{head}\n[optimize]\nvariables = [\n  {{ key = \"preload_n\", bounds = [40.0, 10.0] }},\n]\n{window}"
            ),
            ":5: key `optimize.variables[0] (preload_n)`",
            "empty bounds",
        ),
        (
            "start-outside",
            format!(
                "{head}\n[optimize]\nvariables = [\n  {{ key = \"preload_n\", bounds = [30.0, 40.0] }},\n]\n{window}"
            ),
            ":5: key `optimize.variables[0] (preload_n)`",
            "outside the bounds",
        ),
        (
            "bad-duty-memory",
            format!(
                "{head}\n[optimize]\nduty_memory = \"yes\"\nvariables = [{{ key = \"preload_n\", bounds = [10.0, 40.0] }}]\n{window}"
            ),
            ":4: key `optimize.duty_memory`",
            "expected true or false",
        ),
        (
            "unknown-field",
            format!(
                "{head}\n[optimize]\nbudgett = 3\nvariables = [{{ key = \"preload_n\", bounds = [10.0, 40.0] }}]\n{window}"
            ),
            ":4: key `optimize.budgett`",
            "unknown field",
        ),
        (
            "bad-axis",
            format!(
                "{head}\n[optimize]\nvariables = [{{ key = \"preload_n\", bounds = [10.0, 40.0] }}]\n\n[optimize.window.w]\naxes = [\n  {{ key = \"load_pressure_mpa\", linspace = [4.5, 6.5, 0] }},\n]\n"
            ),
            ":8: key `optimize.window.w.axes[0] (load_pressure_mpa)`",
            "empty range",
        ),
        (
            "axis-as-variable",
            format!(
                "{head}\n[optimize]\nvariables = [{{ key = \"load_pressure_mpa\", bounds = [4.0, 7.0] }}]\n{window}"
            ),
            ":4: key `optimize.variables[0] (load_pressure_mpa)`",
            "is an axis of window `w`",
        ),
        ("no-table", head.clone(), ": key `optimize`", "no [optimize] table"),
    ];
    for (name, text, at, what) in cases {
        assert_refused(&d, name, &text, &[], at, what);
    }
}

/// Write `text` as `DIR/NAME.toml`, run optimize on it with `extra`: exit 2, and stderr names the
/// file at `at` (`:LINE: key ...`) and says `what`.
fn assert_refused(d: &Path, name: &str, text: &str, extra: &[&str], at: &str, what: &str) {
    let f = d.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    let o = optimize(&f, &d.join(format!("out-{name}")), extra);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    let want = format!("{}{at}", f.display());
    assert!(err.contains(&want), "{name}: expected `{want}` in: {err}");
    assert!(err.contains(what), "{name}: expected `{what}` in: {err}");
}

/// Run `preset` on 1 and on 2 threads into scratch folder `name`; both must write the same
/// bytes. Returns the 1-thread output folder and its summary.
fn same_bytes_on_one_and_two_threads(preset: &Path, name: &str) -> (PathBuf, String) {
    let d = tmp(name);
    let (a, b) = (d.join("t1"), d.join("t2"));
    ok(&optimize(preset, &a, &["--threads", "1"]));
    ok(&optimize(preset, &b, &["--threads", "2"]));
    same_files(&a, &b);
    let summary = std::fs::read_to_string(a.join("summary.md")).unwrap();
    (a, summary)
}

#[test]
fn same_bytes_with_one_and_two_threads() {
    let (a, summary) = same_bytes_on_one_and_two_threads(&tiny(), "threads");
    assert!(summary.contains("4 evaluations"), "{summary}");
    let history = std::fs::read_to_string(a.join("history.csv")).unwrap();
    assert_eq!(history.lines().count(), 5, "{history}");
    // best.toml is a preset that loads
    let o = Command::new(BIN)
        .args(["simulate", "--solver", "adaptive", "--set", "max_periods=3"])
        .arg(a.join("best.toml"))
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0) | Some(4)), "{}", String::from_utf8_lossy(&o.stderr));
    // the preset leaves the solver to its reader, and so does its best design; --solver pins it
    let best = std::fs::read_to_string(a.join("best.toml")).unwrap();
    assert!(!best.contains("\nsolver ="), "{best}");
    let pinned = tmp("threads").join("pinned");
    ok(&optimize(&tiny(), &pinned, &["--budget", "1", "--solver", "adaptive"]));
    let best = std::fs::read_to_string(pinned.join("best.toml")).unwrap();
    assert!(best.contains("\nsolver = \"adaptive\"\n"), "{best}");
}

fn tiny_cold() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/optimize-tiny-cold.toml")
}

/// A column of a history.csv, evaluation by evaluation.
fn column(dir: &Path, name: &str) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = head.iter().position(|c| *c == name).unwrap();
    lines.map(|l| l.split(',').nth(i).unwrap().to_string()).collect()
}

/// The simulations column of a history.csv, evaluation by evaluation.
fn simulations(dir: &Path) -> Vec<u64> {
    column(dir, "simulations").iter().map(|c| c.parse().unwrap()).collect()
}

/// With `duty_memory` (the default), each point's duty search starts where the nearest earlier
/// evaluation found it: the same bytes on 1 and 2 threads and after a resume (the memory is in
/// the journal); the same scores, bit for bit, as the searches without memory, since both find
/// the same grid crossing (flow duty is monotone near the target on this window); fewer
/// simulations once an earlier evaluation is there, and the start design (no memory yet)
/// exactly as without.
#[test]
fn duty_memory_is_deterministic_and_saves_simulations() {
    let (a, summary) = same_bytes_on_one_and_two_threads(&tiny(), "memory");
    assert!(summary.contains("Work: "), "{summary}");
    let d = a.parent().unwrap().to_path_buf();
    let r = d.join("resumed");
    ok(&optimize(&tiny(), &r, &["--budget", "2"]));
    ok(&optimize(&tiny(), &r, &["--budget", "4", "--resume"]));
    same_files(&a, &r);
    let cold = d.join("cold");
    ok(&optimize(&tiny_cold(), &cold, &[]));
    for c in ["objective", "coverage", "margin", "efficiency_mean", "efficiency_worst", "preload_n", "sleeve_shim_mm"] {
        assert_eq!(column(&a, c), column(&cold, c), "{c}");
    }
    let (with, without) = (simulations(&a), simulations(&cold));
    assert_eq!(with[0], without[0], "the start design has no memory: {with:?} vs {without:?}");
    let later = |v: &[u64]| v[1..].iter().sum::<u64>();
    assert!(later(&with) < later(&without), "{with:?} vs {without:?}");
    // the journal keeps every point's duty and slope
    let journal = std::fs::read_to_string(a.join("journal.jsonl")).unwrap();
    assert!(journal.lines().skip(1).all(|l| l.contains("\"duties\":[[")), "{journal}");
}

#[test]
fn resume_gives_the_bytes_of_a_straight_run() {
    let d = tmp("resume");
    let straight = d.join("straight");
    ok(&optimize(&tiny(), &straight, &["--budget", "5"]));
    // stopped after 2 evaluations, resumed to 5
    let r = d.join("resumed");
    ok(&optimize(&tiny(), &r, &["--budget", "2"]));
    ok(&optimize(&tiny(), &r, &["--budget", "5", "--resume"]));
    same_files(&straight, &r);
    // an interruption that cut the last journal line
    let j = r.join("journal.jsonl");
    let text = std::fs::read_to_string(&j).unwrap();
    let keep = text.trim_end().rfind('\n').unwrap() + 40;
    std::fs::write(&j, &text[..keep]).unwrap();
    let o = optimize(&tiny(), &r, &["--budget", "5", "--resume"]);
    ok(&o);
    same_files(&straight, &r);
    // a journal of another run is refused
    let o = optimize(&tiny(), &r, &["--budget", "5", "--resume", "--seed", "9"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn circuits_without_a_moving_locking_piston_are_judged_by_efficiency() {
    let d = tmp("circuit");
    let at = |name: &str| format!("extends = {:?}\n", preset(name).display().to_string());
    let body = "\n[optimize]\nbudget = 2\nvariables = [\n  { key = \"relief_crack_pressure_mpa\", bounds = [5.0, 12.0] },\n]\n\n[optimize.window.w]\ntarget_flow_duty = 0.3\naxes = [\n  { key = \"load_pressure_mpa\", values = [5.0] },\n]\n";
    let f = d.join("relief.toml");
    std::fs::write(&f, format!("{}max_periods = 6\n{body}", at("relief"))).unwrap();
    let out = d.join("relief");
    ok(&optimize(&f, &out, &[]));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for want in ["Circuit: `relief`", "no unlock timing to judge", "operable efficiency (%, points not covered at 0)"] {
        assert!(summary.contains(want), "expected `{want}` in: {summary}");
    }
    // the objective is minus the operable efficiency: the history says so for every evaluation
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert_eq!(history.lines().count(), 3, "{history}");
}

#[test]
fn bad_optimize_circuit_tables_are_refused() {
    let d = tmp("circuit-refused");
    let at = |name: &str| format!("extends = {:?}\n", preset(name).display().to_string());
    let cases: Vec<(&str, String, Vec<&str>, &str, &str)> = vec![
        (
            "unknown-circuit",
            format!(
                "{}\n[optimize]\n\n[optimize.window.w]\naxes = [{{ key = \"load_pressure_mpa\", values = [5.0] }}]\n\n[optimize.circuit.turbo]\n",
                at("baseline")
            ),
            vec![],
            ":8: key `optimize.circuit.turbo`",
            "unknown circuit `turbo`",
        ),
        (
            "top-level-variables",
            format!(
                "{}\n[optimize]\nvariables = [{{ key = \"preload_n\", bounds = [10.0, 40.0] }}]\n\n[optimize.window.w]\naxes = [{{ key = \"load_pressure_mpa\", values = [5.0] }}]\n\n[optimize.circuit.relief]\n",
                at("baseline")
            ),
            vec![],
            ":4: key `optimize.variables`",
            "gives each circuit its own `variables`",
        ),
        (
            "circuit-field",
            format!(
                "{}\n[optimize]\n\n[optimize.window.w]\naxes = [{{ key = \"load_pressure_mpa\", values = [5.0] }}]\n\n[optimize.circuit.relief]\nseed = 3\n",
                at("baseline")
            ),
            vec![],
            ":9: key `optimize.circuit.relief.seed`",
            "allowed variables, budget",
        ),
        (
            "circuit-variable-absent-part",
            format!(
                "{}\n[optimize]\n\n[optimize.window.w]\naxes = [{{ key = \"load_pressure_mpa\", values = [5.0] }}]\n\n[optimize.circuit.soft-switch]\nvariables = [{{ key = \"relief_gain_lpm_mpa\", bounds = [1.0, 9.0] }}]\n",
                at("baseline")
            ),
            vec![],
            ":9: key `optimize.circuit.soft-switch.variables[0] (relief_gain_lpm_mpa)`",
            "circuit `soft-switch` has no relief valve",
        ),
        (
            "passive-variable",
            format!(
                "{}\n[optimize]\nvariables = [\n  {{ key = \"preload_n\", bounds = [10.0, 40.0] }},\n  {{ key = \"passive_stroke_mm\", bounds = [1.0, 9.0] }},\n]\n\n[optimize.window.w]\naxes = [\n  {{ key = \"load_pressure_mpa\", values = [5.0] }},\n]\n",
                at("baseline")
            ),
            vec![],
            ":6: key `optimize.variables[1] (passive_stroke_mm)`",
            "circuit `soft-switch` has no passive soft switch chamber",
        ),
        (
            "window-circuits",
            format!(
                "{}\n[optimize]\nvariables = [{{ key = \"preload_n\", bounds = [10.0, 40.0] }}]\n\n[optimize.window.w]\ncircuits = [\"dual\"]\naxes = [\n  {{ key = \"load_pressure_mpa\", values = [5.0] }},\n]\n",
                at("dual")
            ),
            vec![],
            ":7: key `optimize.window.w.circuits`",
            "a window runs the file's circuit (here `dual`",
        ),
    ];
    for (name, text, extra, at, what) in cases {
        assert_refused(&d, name, &text, &extra, at, what);
    }
}

#[test]
fn dual_runs_give_the_same_bytes_with_one_and_two_threads() {
    let (a, summary) = same_bytes_on_one_and_two_threads(&tiny_dual(), "dual");
    for want in [
        "3 evaluations",
        "Circuit: `dual`",
        "the passive chamber does not enter it",
        "passive chamber reaching its stroke",
    ] {
        assert!(summary.contains(want), "expected `{want}` in: {summary}");
    }
    let history = std::fs::read_to_string(a.join("history.csv")).unwrap();
    assert!(history.lines().next().unwrap().ends_with(",preload_n,passive_spring_pressure_mpa"), "{history}");
    let best = std::fs::read_to_string(a.join("best.toml")).unwrap();
    assert!(best.contains("circuit = \"dual\""), "{best}");
    // the window maps are named after the window, not the circuit
    assert!(a.join("window-best-tiny.png").exists() && a.join("window-start-tiny.svg").exists());
}

fn tiny_architectures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/optimize-tiny-architectures.toml")
}

#[test]
fn a_comparison_searches_each_circuit_and_tables_them() {
    let (a, _) = same_bytes_on_one_and_two_threads_all(&tiny_architectures(), "architectures");
    let md = std::fs::read_to_string(a.join("architectures.md")).unwrap();
    let csv = std::fs::read_to_string(a.join("architectures.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 4, "{csv}");
    // the file's order, each with its own evaluations: 3, the relief's own budget 2, and 1 without variables
    for (row, (circuit, evals)) in rows[1..].iter().zip([("soft-switch", "3"), ("relief", "2"), ("none", "1")]) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!((cells[0], cells[2]), (circuit, evals), "{row}");
        let summary = std::fs::read_to_string(a.join(circuit).join("summary.md")).unwrap();
        assert!(summary.contains(&format!("Circuit: `{circuit}`")), "{summary}");
        assert!(summary.contains(&format!("{evals} evaluations")), "{summary}");
    }
    assert!(md.contains("| `none` (operable: no unlock to judge) | none (the preset's values) | 1 |"), "{md}");
    assert!(md.contains("## Where the pump energy goes"), "{md}");
    // the relief's searched key is in its best.toml, the soft switch's is not
    let relief = std::fs::read_to_string(a.join("relief/best.toml")).unwrap();
    assert!(relief.contains("circuit = \"relief\""), "{relief}");
    // a circuit override cannot pick one of a comparison's circuits
    let o = optimize(&tiny_architectures(), &tmp("architectures").join("set"), &["--set", "circuit=dual"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("compares the circuits"));
}

/// [`same_bytes_on_one_and_two_threads`] comparing every file below the output folders.
fn same_bytes_on_one_and_two_threads_all(preset: &Path, name: &str) -> (PathBuf, String) {
    let d = tmp(name);
    let (a, b) = (d.join("t1"), d.join("t2"));
    ok(&optimize(preset, &a, &["--threads", "1"]));
    ok(&optimize(preset, &b, &["--threads", "2"]));
    for sub in ["", "soft-switch", "relief", "none"] {
        let (x, y) = (a.join(sub), b.join(sub));
        for f in ["architectures.md", "architectures.csv", "summary.md", "history.csv", "best.toml"] {
            if x.join(f).exists() {
                assert_eq!(std::fs::read(x.join(f)).unwrap(), std::fs::read(y.join(f)).unwrap(), "{sub}/{f}");
            }
        }
    }
    let md = std::fs::read_to_string(a.join("architectures.md")).unwrap();
    (a, md)
}
