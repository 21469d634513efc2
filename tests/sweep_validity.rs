//! Sweeps never pass off a result that fails a validity check as a trusted one: such a row has
//! status `invalid` (figures and `warnings` kept), the run exits 0 with one line on stderr, and
//! summary.md's best points and crossovers, the line charts and the heatmaps leave it out or
//! mark it (docs/sweep.md).
//!
//! The invalid rows come from a components' rating the peak pressure exceeds: on the baseline
//! preset, PWM without soft switch peaks at about 16.3, 17.4 and 18.4 MPa (gauge) at load
//! pressures of 5, 6 and 7 MPa, so with `pressure_rating_mpa = 18` only its 7 MPa row is invalid,
//! and that row has the highest efficiency of its curve.

mod common;
use common::{assert_same_files, csv_rows, sweep};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

/// The components' rating of these tests, MPa (gauge).
const RATING: &str = "pressure_rating_mpa = 18";

fn presets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets")
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    common::tmp("sweep-validity", name)
}

/// A sweep file on the baseline preset with the test rating (no period cap of its own).
fn sweep_file(dir: &Path, body: &str) -> PathBuf {
    let p = dir.join("sweep.toml");
    let text = format!("extends = {:?}\n{RATING}\n{body}", presets().join("baseline.toml").display().to_string());
    std::fs::write(&p, text).unwrap();
    p
}

const LOAD_LINE: &str = "[sweep.load]\ncircuits = [\"soft-switch\", \"none\", \"throttling\"]\n\
                         axes = [{ key = \"load_pressure_mpa\", values = [5, 6, 7] }]\n";

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Exit 0 and, on stderr, exactly the one line that counts the invalid rows (beside the note of a
/// thread count above the machine's, which is capped).
fn ok_with_invalid(o: &Output, n: usize, out: &Path) {
    let err: String = stderr(o).lines().filter(|l| !l.contains(": capped at")).map(|l| format!("{l}\n")).collect();
    assert_eq!(o.status.code(), Some(0), "stderr:\n{err}");
    let rows = if n == 1 { "row" } else { "rows" };
    let line =
        format!("{n} {rows} invalid: see the status and warnings columns of {}", out.join("points.csv").display());
    assert_eq!(err.lines().collect::<Vec<_>>(), [line.as_str()], "stderr:\n{err}");
}

/// The row of `circuit` whose `key` column reads `value`.
fn row<'a>(h: &[String], rows: &'a [Vec<String>], circuit: &str, key: &str, value: &str) -> &'a Vec<String> {
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    rows.iter().find(|r| r[col("circuit")] == circuit && r[col(key)] == value).unwrap()
}

#[test]
fn an_invalid_row_keeps_its_figures_and_is_left_out_of_best_points_and_crossovers() {
    let d = tmp("line");
    let out = d.join("out");
    let o = sweep(&sweep_file(&d, LOAD_LINE), &out, &[]);
    ok_with_invalid(&o, 1, &out);

    let (h, rows) = csv_rows(&out);
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    assert_eq!(rows.len(), 9);
    let bad = row(&h, &rows, "none", "load_pressure_mpa", "7");
    assert_eq!(bad[col("status")], "invalid");
    assert_eq!(bad[col("valid")], "false");
    assert_eq!(bad[col("error")], "");
    assert!(bad[col("warnings")].starts_with("check=pressure-rating value="), "{}", bad[col("warnings")]);
    assert!(bad[col("warnings")].ends_with("limit=18000000"), "{}", bad[col("warnings")]);
    assert!(!bad[col("efficiency")].is_empty(), "an invalid row keeps its figures");
    for r in rows.iter().filter(|r| !std::ptr::eq(*r, bad)) {
        assert_eq!(r[col("status")], "ok", "{r:?}");
        assert_eq!(r[col("warnings")], "", "{r:?}");
    }
    // the premise of the summary checks: counted as ok, the invalid row would be the best `none`
    // point and would make a crossover with the soft switch between 6 and 7 MPa
    let eff =
        |c: &str, p: &str| -> f64 { row(&h, &rows, c, "load_pressure_mpa", p)[col("efficiency")].parse().unwrap() };
    assert!(eff("none", "7") > eff("none", "6") && eff("none", "6") > eff("none", "5"));
    assert!(eff("none", "7") > eff("soft-switch", "7") && eff("none", "6") < eff("soft-switch", "6"));

    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("points.json")).unwrap()).unwrap();
    let statuses: Vec<&str> = json.as_array().unwrap().iter().map(|r| r["status"].as_str().unwrap()).collect();
    assert_eq!(statuses.iter().filter(|s| **s == "invalid").count(), 1, "{statuses:?}");

    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("9 rows (one per point and circuit): 8 ok, 1 invalid"), "{summary}");
    assert!(summary.contains("use the `ok` rows only"), "{summary}");
    let best_none = summary.lines().find(|l| l.starts_with("| none |")).unwrap();
    assert!(
        best_none.contains("| load_pressure_mpa = 6 |"),
        "best point of `none` must skip the invalid row: {best_none}"
    );
    let crossovers = summary.split("Crossovers").nth(1).unwrap();
    assert!(crossovers.contains("none found."), "no crossover through the invalid row: {summary}");
    let listed = summary.split("## Invalid rows").nth(1).expect("an Invalid rows section");
    assert!(
        listed.contains("- point 2 (`load`, load_pressure_mpa = 7), none: `pressure-rating`")
            && listed.contains("peak pressure above the components' rating"),
        "{summary}"
    );
    assert!(!summary.contains("## Failed rows"), "{summary}");

    // the line chart draws the invalid row apart and says so
    let svg = std::fs::read_to_string(out.join("load.svg")).unwrap();
    assert!(svg.contains("red square: an invalid row (a validity check failed), not joined"), "caption");
    assert!(svg.contains("PWM without soft switch: invalid row (see warnings), not joined"), "legend");
    assert!(!svg.contains("PWM with soft switch: invalid row"), "only circuits with invalid rows get the entry");
}

#[test]
fn a_sweep_without_invalid_rows_says_nothing_of_them() {
    let d = tmp("all-valid");
    let out = d.join("out");
    let f = sweep_file(&d, &LOAD_LINE.replace("[5, 6, 7]", "[5, 6]"));
    let o = sweep(&f, &out, &[]);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("6 ok, 0 invalid"), "{summary}");
    assert!(!summary.contains("## Invalid rows"), "{summary}");
    assert!(!std::fs::read_to_string(out.join("load.svg")).unwrap().contains("invalid row"));
}

#[test]
fn heatmaps_mark_invalid_cells() {
    let d = tmp("map");
    let out = d.join("out");
    let body = "[sweep.map]\ncircuits = [\"soft-switch\", \"none\"]\naxes = [\
                { key = \"load_pressure_mpa\", values = [6, 7] }, { key = \"duty\", values = [0.55, 0.6] }]\n";
    let o = sweep(&sweep_file(&d, body), &out, &[]);
    // PWM without soft switch at 7 MPa, both duties
    ok_with_invalid(&o, 2, &out);
    let key = "! and red outline, paled: invalid row (a validity check failed, see warnings in points.csv)";
    let none = std::fs::read_to_string(out.join("map-none.svg")).unwrap();
    assert!(none.contains(key), "the key explains the mark");
    // the `!` of the two invalid cells
    assert_eq!(none.lines().filter(|l| l.trim() == "!").count(), 2, "two cells marked");
    let ss = std::fs::read_to_string(out.join("map-soft-switch.svg")).unwrap();
    assert!(!ss.contains("invalid row"), "no invalid cell, no key line");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let best_none = summary.lines().find(|l| l.starts_with("| none |")).unwrap();
    assert!(best_none.contains("load_pressure_mpa = 6"), "{best_none}");
}

#[test]
fn the_row_a_target_flow_duty_search_finds_is_judged_by_its_report() {
    let d = tmp("target");
    let out = d.join("out");
    let body = "[sweep.t]\ncircuits = [\"none\", \"throttling\"]\n\
                axes = [{ key = \"load_pressure_mpa\", values = [6, 7] }]\n";
    let o = sweep(&sweep_file(&d, body), &out, &["--target-flow-duty", "0.3", "--target-tol", "0.002"]);
    ok_with_invalid(&o, 1, &out);
    let (h, rows) = csv_rows(&out);
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let found = row(&h, &rows, "none", "load_pressure_mpa", "7");
    assert_eq!(found[col("status")], "invalid");
    assert!(found[col("warnings")].contains("check=pressure-rating"), "{found:?}");
    let fd: f64 = found[col("flow_duty")].parse().unwrap();
    assert!((fd - 0.3).abs() <= 0.002, "the search still found its duty: flow duty {fd}");
    assert_eq!(row(&h, &rows, "none", "load_pressure_mpa", "6")[col("status")], "ok");
    // throttling rows are analytic and stay ok
    for r in rows.iter().filter(|r| r[col("circuit")] == "throttling") {
        assert_eq!(r[col("status")], "ok", "{r:?}");
    }
}

#[test]
fn invalid_rows_give_the_same_bytes_with_any_thread_count_and_through_shards_and_merge() {
    let d = tmp("bytes");
    let f = sweep_file(&d, LOAD_LINE);
    let one = d.join("threads-1");
    ok_with_invalid(&sweep(&f, &one, &["--threads", "1"]), 1, &one);
    let seven = d.join("threads-7");
    ok_with_invalid(&sweep(&f, &seven, &["--threads", "7"]), 1, &seven);
    assert_same_files(&one, &seven);
    let shards: Vec<PathBuf> = (0..2).map(|k| d.join(format!("shard-{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        let o = sweep(&f, s, &["--shard", &format!("{k}/2")]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let merged = d.join("merged");
    let o = Command::new(BIN).arg("merge").args(&shards).arg("--out").arg(&merged).arg("--quiet").output().unwrap();
    ok_with_invalid(&o, 1, &merged);
    assert_same_files(&one, &merged);
}

#[test]
fn journals_written_before_the_invalid_status_are_refused() {
    // version 2 journals wrote `ok` for rows that are `invalid` now
    let d = tmp("version");
    let f = sweep_file(&d, LOAD_LINE);
    let out = d.join("out");
    ok_with_invalid(&sweep(&f, &out, &[]), 1, &out);
    let journal = out.join("journal.jsonl");
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(text.starts_with("{\"plan\":{\"version\":3,"), "{}", &text[..40]);
    std::fs::write(&journal, text.replacen("\"version\":3,", "\"version\":2,", 1)).unwrap();
    for o in [
        sweep(&f, &out, &["--resume"]),
        Command::new(BIN).arg("merge").arg(&out).arg("--out").arg(d.join("merged")).output().unwrap(),
    ] {
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("format version 2") && err.contains("run that sweep again"), "{err}");
    }
}
