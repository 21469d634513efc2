//! End-to-end tests of `softswitch sweep` and `softswitch merge` on `tests/sweep-small.toml`:
//! row count and columns, byte-identical outputs across thread counts, resume, shard + merge,
//! a failing point, bad axis definitions, the target flow duty search, the validity of the
//! small sweep's rows (invalid rows in general: tests/sweep_validity.rs).

mod common;
use common::{assert_same_files, csv_rows, sweep};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

fn small() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/sweep-small.toml")
}

fn presets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets")
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    common::tmp("sweep-test", name)
}

fn ok(o: &Output) {
    assert!(o.status.success(), "exit {:?}\nstderr:\n{}", o.status.code(), String::from_utf8_lossy(&o.stderr));
}

/// The reference run (2 threads), shared by the tests that compare against it.
fn reference() -> &'static PathBuf {
    static REF: OnceLock<PathBuf> = OnceLock::new();
    REF.get_or_init(|| {
        let d = tmp("reference");
        ok(&sweep(&small(), &d, &["--threads", "2"]));
        d
    })
}

fn flat_keys(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flat_keys(x, &p, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

#[test]
fn rows_columns_and_plots() {
    let d = reference();
    let (header, rows) = csv_rows(d);
    // 3 duty points x 3 circuits + 2 x 2 map points x 1 circuit
    assert_eq!(rows.len(), 3 * 3 + 2 * 2);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("points.json")).unwrap()).unwrap();
    assert_eq!(json.as_array().unwrap().len(), rows.len());
    // every RunReport field is a column
    let mut case = softswitch_core::Case::default();
    case.settings.max_periods = 2;
    let rep = softswitch_core::simulate::simulate(&case).unwrap().report;
    let mut keys = Vec::new();
    flat_keys(&serde_json::to_value(rep).unwrap(), "", &mut keys);
    assert!(keys.len() > 40);
    for k in keys {
        assert!(header.contains(&k), "column {k} missing");
    }
    for k in ["sweep", "point", "circuit", "duty", "preload_n", "sleeve_shim_mm", "unlock_distance_mm", "status"] {
        assert!(header.contains(&k.to_string()), "column {k} missing");
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    // two periods suffice for the adaptive solver: every simulated row is steady and valid
    for r in &rows {
        assert_eq!(r[col("status")], "ok", "{r:?}");
        let simulated = r[col("circuit")] != "throttling";
        assert_eq!(r[col("valid")], if simulated { "true" } else { "" }, "{r:?}");
        assert_eq!(r[col("warnings")], "", "{r:?}");
    }
    // the axis values are in the rows, the unlock distance derived from the shim
    let shims: Vec<&str> = rows.iter().filter(|r| r[0] == "map").map(|r| r[col("sleeve_shim_mm")].as_str()).collect();
    assert_eq!(shims, ["2", "2.54", "2", "2.54"]);
    let ud: f64 = rows.iter().find(|r| r[0] == "map").unwrap()[col("unlock_distance_mm")].parse().unwrap();
    assert!((ud - 4.29).abs() < 1e-9, "{ud}");
    // throttling: efficiency equals the flow fraction, no simulation
    for r in rows.iter().filter(|r| r[col("circuit")] == "throttling") {
        assert_eq!(r[col("efficiency")], r[col("flow_duty")]);
        assert_eq!(r[col("periods_simulated")], "");
        let f: f64 = r[col("efficiency")].parse().unwrap();
        assert!(f > 0.0 && f < 1.0);
    }
    // the throttle is open as long as the valve's load port: its duty from the valve kinematics
    // equals the control valve duty the simulation measured
    for (p, q) in rows
        .iter()
        .filter(|r| r[col("circuit")] == "throttling")
        .zip(rows.iter().filter(|r| r[col("circuit")] == "none"))
    {
        let a: f64 = p[col("control_valve_duty")].parse().unwrap();
        let b: f64 = q[col("control_valve_duty")].parse().unwrap();
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    for f in ["summary.md", "line.png", "line.svg", "map-soft-switch.png", "map-soft-switch.svg", "journal.jsonl"] {
        assert!(d.join(f).is_file(), "{f} missing");
    }
    let summary = std::fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(summary.contains("Crossovers"), "{summary}");
    assert!(summary.contains("13 rows (one per point and circuit): 13 ok, 0 invalid"), "{summary}");
}

#[test]
fn same_bytes_with_1_2_and_7_threads() {
    let r = reference();
    for n in ["1", "7"] {
        let d = tmp(&format!("threads-{n}"));
        ok(&sweep(&small(), &d, &["--threads", n]));
        assert_same_files(r, &d);
    }
}

#[test]
fn resume_after_interruption_gives_the_same_files() {
    let r = reference();
    let d = tmp("resume");
    ok(&sweep(&small(), &d, &["--threads", "2"]));
    // simulate a kill: keep the header and two finished points, cut the third line in half
    let j = std::fs::read_to_string(d.join("journal.jsonl")).unwrap();
    let lines: Vec<&str> = j.lines().collect();
    assert_eq!(lines.len(), 1 + 7);
    let cut = format!("{}\n{}\n{}\n{}", lines[0], lines[1], lines[2], &lines[3][..lines[3].len() / 2]);
    std::fs::write(d.join("journal.jsonl"), cut).unwrap();
    for f in ["points.csv", "points.json", "summary.md"] {
        std::fs::remove_file(d.join(f)).unwrap();
    }
    let o = sweep(&small(), &d, &["--threads", "2", "--resume"]);
    ok(&o);
    assert_same_files(r, &d);

    // resume really skips finished points: a marked cell in a kept point survives (the first
    // figure after the status and error cells; a status that is no status is corruption)
    let j = std::fs::read_to_string(d.join("journal.jsonl")).unwrap();
    let lines: Vec<&str> = j.lines().collect();
    let at = lines[1].find("\"ok\",\"\",\"").unwrap() + "\"ok\",\"\",\"".len();
    let end = at + lines[1][at..].find('"').unwrap();
    let marked = format!("{}0.123456789{}", &lines[1][..at], &lines[1][end..]);
    assert_ne!(marked, lines[1]);
    std::fs::write(d.join("journal.jsonl"), format!("{}\n{}\n", lines[0], marked)).unwrap();
    let o = sweep(&small(), &d, &["--resume"]);
    ok(&o);
    assert!(std::fs::read_to_string(d.join("points.csv")).unwrap().contains("0.123456789"));
}

#[test]
fn resume_refuses_a_journal_of_another_sweep() {
    let d = tmp("resume-other");
    ok(&sweep(&small(), &d, &["--only", "map"]));
    let o = sweep(&small(), &d, &["--resume"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("different sweep"));
    // same sweep table, but a base parameter changed in the file
    let body = "[sweep.p]\naxes = [{ key = \"duty\", values = [0.6] }]\n";
    let f = sweep_file(&d, body);
    let out = d.join("edited");
    ok(&sweep(&f, &out, &[]));
    std::fs::write(
        &f,
        std::fs::read_to_string(&f).unwrap().replace("max_periods = 2", "max_periods = 2\npreload_n = 25"),
    )
    .unwrap();
    let o = sweep(&f, &out, &["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn shards_merge_to_the_unsharded_files() {
    let r = reference();
    let base = tmp("shards");
    let mut dirs = Vec::new();
    for k in 0..3 {
        let d = base.join(format!("shard-{k}"));
        ok(&sweep(&small(), &d, &["--shard", &format!("{k}/3"), "--threads", "1"]));
        let (_, rows) = csv_rows(&d);
        assert!(!rows.is_empty() && rows.len() < 13, "shard {k} has {} rows", rows.len());
        dirs.push(d);
    }
    let merged = base.join("merged");
    let o = Command::new(BIN).arg("merge").args(&dirs).arg("--out").arg(&merged).arg("--quiet").output().unwrap();
    ok(&o);
    assert_same_files(r, &merged);
    // a missing shard is an error naming the missing points
    let o = Command::new(BIN).arg("merge").args(&dirs[..2]).arg("--out").arg(base.join("partial")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
}

/// Write a sweep file next to the presets' folder level (so `extends` can be absolute).
fn sweep_file(dir: &Path, body: &str) -> PathBuf {
    let p = dir.join("sweep.toml");
    let text =
        format!("extends = {:?}\nmax_periods = 2\n{body}", presets().join("baseline.toml").display().to_string());
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn failing_point_is_recorded_and_the_sweep_goes_on() {
    let d = tmp("failing");
    // 0.5 MPa load is below the 827 kPa tank pressure: that point cannot be simulated
    let f = sweep_file(&d, "[sweep.p]\naxes = [{ key = \"load_pressure_mpa\", values = [0.5, 5.62] }]\n");
    let out = d.join("out");
    let o = sweep(&f, &out, &[]);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 2 rows failed"));
    let (h, rows) = csv_rows(&out);
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][col("status")], "failed");
    assert!(rows[0][col("error")].contains("tank_pressure"), "{}", rows[0][col("error")]);
    assert_eq!(rows[1][col("status")], "ok");
    assert!(!rows[1][col("efficiency")].is_empty());
    assert!(std::fs::read_to_string(out.join("summary.md")).unwrap().contains("Failed rows"));
}

#[test]
fn bad_axis_definitions_exit_2_with_clear_messages() {
    let d = tmp("bad");
    let cases: [(&str, &[&str]); 7] = [
        ("{ key = \"dutyy\", values = [0.5] }", &["sweep.toml", "dutyy", "unknown key", "duty"]),
        ("{ key = \"duty\", linspace = [0.1, 0.9, 0] }", &["sweep.toml", "duty", "empty range"]),
        ("{ key = \"duty\", values = [] }", &["sweep.toml", "duty", "empty range"]),
        ("{ key = \"duty\", values = [0.5, 1.5] }", &["sweep.toml", "duty", "1.5", "0 <= duty <= 1"]),
        ("{ key = \"preload_n\", linspace = [-5.0, 20.0, 3] }", &["preload_n", "out of range", "<= preload_n <="]),
        ("{ key = \"duty\", values = [\"half\"] }", &["duty", "numbers"]),
        ("{ key = \"sleeve_hole_count\", values = [2.5] }", &["sleeve_hole_count", "whole number"]),
    ];
    for (axis, needles) in cases {
        let f = sweep_file(&d, &format!("[sweep.bad]\naxes = [{axis}]\n"));
        let o = sweep(&f, &d.join("out"), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{axis}: {err}");
        for n in needles {
            assert!(err.contains(n), "{axis}: message lacks `{n}`: {err}");
        }
        assert!(err.contains("sweep.toml:4"), "{axis}: message lacks the line number: {err}");
        assert_eq!(err.lines().count(), 1, "{axis}: one clear line expected: {err}");
    }
    // and nothing was simulated
    assert!(!d.join("out").join("points.csv").exists());
}

#[test]
fn target_flow_duty_finds_the_duty() {
    let d = tmp("target");
    let f = sweep_file(
        &d,
        "[sweep.t]\ncircuits = [\"none\", \"throttling\"]\naxes = [{ key = \"preload_n\", values = [27.3] }]\n",
    );
    let out = d.join("out");
    ok(&sweep(&f, &out, &["--target-flow-duty", "0.3", "--target-tol", "0.002"]));
    let (h, rows) = csv_rows(&out);
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    let none = &rows[0];
    let fd: f64 = none[col("flow_duty")].parse().unwrap();
    assert!((fd - 0.3).abs() <= 0.002, "flow duty {fd}");
    let duty: f64 = none[col("duty")].parse().unwrap();
    assert!(duty > 0.3 && duty < 0.9, "duty {duty}");
    assert!(none[col("target_evaluations")].parse::<u32>().unwrap() >= 3);
    assert_eq!(rows[1][col("efficiency")], "0.3");
    // duty as an axis conflicts with the search
    let o = sweep(&small(), &d.join("out2"), &["--target-flow-duty", "0.3"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn resume_after_a_real_kill_gives_the_same_files() {
    let r = reference();
    let d = tmp("kill");
    let mut child = Command::new(BIN)
        .arg("sweep")
        .arg(small())
        .arg("--out")
        .arg(&d)
        .args(["--quiet", "--threads", "1"])
        .spawn()
        .expect("spawn softswitch");
    // wait for the first finished point in the journal (no timing assumption: poll until it is
    // there or the run has ended), then kill the process
    let journal = d.join("journal.jsonl");
    let lines = || std::fs::read_to_string(&journal).map(|s| s.lines().count()).unwrap_or(0);
    loop {
        if lines() >= 2 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    let kept = lines();
    assert!(kept >= 2, "the journal keeps the finished points");
    // the kill came within ~20 ms of the first point; the six others take far longer
    assert!(kept < 1 + 7, "the run was not interrupted ({kept} journal lines)");
    let o = sweep(&small(), &d, &["--threads", "2", "--resume"]);
    ok(&o);
    assert_same_files(r, &d);
}

#[test]
fn sweeps_default_to_the_adaptive_solver_and_euler_is_selectable() {
    let (a, e) = (tmp("solver-adaptive"), tmp("solver-euler"));
    let o = sweep(&small(), &a, &["--only", "line"]);
    ok(&o);
    assert!(o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
    // two periods are not enough for Euler's soft-switch rows to reach cyclic steady state: they
    // are `invalid` (not steady), keep their figures, and the sweep still exits 0
    let o = sweep(&small(), &e, &["--only", "line", "--solver", "euler"]);
    ok(&o);
    let points = e.join("points.csv");
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim(),
        format!("3 rows invalid: see the status and warnings columns of {}", points.display())
    );
    let (h, rows) = csv_rows(&e);
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    for r in &rows {
        let soft = r[col("circuit")] == "soft-switch";
        assert_eq!(r[col("status")], if soft { "invalid" } else { "ok" }, "{r:?}");
        if soft {
            assert!(r[col("warnings")].starts_with("check=not-steady "), "{r:?}");
            assert_eq!(r[col("steady_state_reached")], "false", "{r:?}");
        }
    }
    // so the soft switch has no ok point to be the best of
    let summary_e = std::fs::read_to_string(e.join("summary.md")).unwrap();
    assert!(summary_e.contains("| soft-switch | - | no ok point |"), "{summary_e}");
    let summary = |d: &Path| std::fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(summary(&a).contains("Solver: adaptive Rosenbrock"), "{}", summary(&a));
    assert!(summary(&e).contains("Solver: thesis explicit Euler, time step 1e-6 s"), "{}", summary(&e));
    // the Euler rows are the thesis solver's: the same efficiency as `simulate` prints
    let out = Command::new(BIN)
        .args(["simulate", "--json", "--set", "duty=0.6"])
        .arg(small())
        .output()
        .expect("run softswitch");
    // two periods (the small sweep's cap) are not steady: the report is written and flagged
    assert_eq!(out.status.code(), Some(4), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["valid"], false);
    let eta = json["efficiency"].as_f64().unwrap();
    // the efficiency of the soft-switch row at duty 0.6 in a sweep folder
    let efficiency_at = |d: &Path| -> f64 {
        let csv = std::fs::read_to_string(d.join("points.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
        let row: Vec<&str> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .find(|r| r[col("circuit")] == "soft-switch" && r[col("duty")] == "0.6")
            .unwrap();
        row[col("efficiency")].parse().unwrap()
    };
    assert_eq!(efficiency_at(&e), eta);
    // and the adaptive rows differ from them, but by little
    let eta_a = efficiency_at(&a);
    assert!(eta_a != eta && (eta_a - eta).abs() < 2e-3, "{eta_a} vs {eta}");
}

#[test]
fn fig413_subset_is_inside_the_accuracy_bar() {
    let d = tmp("check");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/fig413-subset.toml");
    ok(&sweep(&file, &d, &["--check-reference", "--threads", "2"]));
    // the same bytes with one thread
    let d1 = tmp("check-1");
    ok(&sweep(&file, &d1, &["--check-reference", "--threads", "1"]));
    assert_same_files(&d, &d1);
    let csv = std::fs::read_to_string(d.join("reference-check.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // three duties, two simulated circuits (throttling is not simulated)
    assert_eq!(rows.len(), 6);
    for r in &rows {
        assert_eq!(r[col("within_bar")], "true", "{r:?}");
        assert_eq!(r[col("check")], "inside", "{r:?}");
        assert_eq!((r[col("valid")], r[col("warnings")]), ("true", ""), "{r:?}");
        let d_eta: f64 = r[col("d_efficiency_pp")].parse().unwrap();
        assert!(d_eta <= 0.1, "{r:?}");
        let work: f64 = r[col("rhs_evals_per_period")].parse().unwrap();
        assert!(work > 0.0 && work * 20.0 < 150_000.0, "{r:?}");
    }
    let md = std::fs::read_to_string(d.join("reference-check.md")).unwrap();
    assert!(md.contains("6 inside the bar, 0 outside it"), "{md}");
    assert!(md.contains("6 valid, 0 not valid"), "{md}");
}

#[test]
fn a_reference_check_outside_the_bar_exits_3() {
    // the loosest tolerance allowed cannot meet the bar at the bouncing duty
    let d = tmp("check-loose");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/fig413-subset.toml");
    let o = sweep(&file, &d, &["--check-reference", "--rtol", "1e-3", "--atol", "1e-4"]);
    assert_eq!(o.status.code(), Some(3), "stderr:\n{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(d.join("reference-check.csv")).unwrap();
    // outside the bar, confirmed against the reference at half its step
    assert!(csv.contains(",false,outside,true,"), "{csv}");
    // and every row says that its report is not valid at that tolerance (the exit code is the
    // bar's, as before)
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    for line in csv.lines().skip(1) {
        let r: Vec<&str> = line.split(',').collect();
        assert_eq!(r[col("valid")], "false", "{line}");
        assert!(r[col("warnings")].starts_with("check=loose-tolerance value=0.001 "), "{line}");
    }
}
