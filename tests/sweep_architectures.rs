//! Sweeps over every circuit architecture (docs/sweep.md): each row runs (status ok, or invalid
//! with its warnings), the names read from the file come back in every output, a misspelt name
//! is a usage error that lists the allowed ones, and the single-point breakdown accounts for
//! the pump energy (thesis section 4.2's ledger) with the same bytes on any thread count and
//! through shards and merge.

mod common;
use common::{assert_same_files, csv_rows, sweep};
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

/// The architectures in the order tests/sweep-architectures.toml lists them.
const ALL: [&str; 10] =
    ["soft-switch", "locked", "none", "passive", "dual", "check-valve", "relief", "twin", "accumulator", "throttling"];

fn sweep_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/sweep-architectures.toml")
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    common::tmp("sweep-arch", name)
}

fn run_ok(out: &Path, threads: &str) {
    let o = sweep(&sweep_file(), out, &["--threads", threads]);
    assert_eq!(o.status.code(), Some(0), "stderr:\n{}", String::from_utf8_lossy(&o.stderr));
}

/// Header and rows of a CSV file.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    (header, r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect())
}

fn col(h: &[String], name: &str) -> usize {
    h.iter().position(|x| x == name).unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn every_architecture_runs_and_its_name_round_trips() {
    let out = tmp("all");
    run_ok(&out, "1");
    let (h, rows) = csv_rows(&out);
    let (c, status, warnings, sw) = (col(&h, "circuit"), col(&h, "status"), col(&h, "warnings"), col(&h, "sweep"));
    let line: Vec<&Vec<String>> = rows.iter().filter(|r| r[sw] == "line").collect();
    assert_eq!(line.len(), 2 * ALL.len());
    for (i, r) in line.iter().enumerate() {
        assert_eq!(r[c], ALL[i % ALL.len()], "row {i}: circuits in file order");
    }
    let breakdown: Vec<&str> = rows.iter().filter(|r| r[sw] == "breakdown").map(|r| r[c].as_str()).collect();
    assert_eq!(breakdown, &ALL[..9]);
    for r in &rows {
        match r[status].as_str() {
            "ok" => {}
            "invalid" => assert!(!r[warnings].is_empty(), "an invalid row says why: {r:?}"),
            other => panic!("{} row has status {other}: {r:?}", r[c]),
        }
    }
    // the plan in the journal's first line stores the same names
    let journal = std::fs::read_to_string(out.join("journal.jsonl")).unwrap();
    let first = journal.lines().next().unwrap();
    let quoted: Vec<String> = ALL.iter().map(|n| format!("{n:?}")).collect();
    assert!(first.contains(&format!("\"circuits\":[{}]", quoted.join(","))), "{first}");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("Energy breakdown"), "{summary}");
    for f in ["line.png", "line.svg", "breakdown.png", "breakdown.svg", "breakdown.csv"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn a_misspelt_circuit_is_a_usage_error_listing_the_architectures() {
    let dir = tmp("bad");
    let file = dir.join("bad.toml");
    let base = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml");
    let text = format!(
        "extends = {:?}\n\n[sweep.s]\ncircuits = [\"soft-switch\", \"dula\"]\naxes = [{{ key = \"duty\", values = [0.5] }}]\n",
        base.display().to_string()
    );
    std::fs::write(&file, text).unwrap();
    let o = sweep(&file, &dir.join("out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.toml:4"), "file and line: {err}");
    assert!(err.contains("circuits") && err.contains("dula"), "key and value: {err}");
    for name in ALL {
        assert!(err.contains(&format!("\"{name}\"")), "{name} not listed: {err}");
    }
}

#[test]
fn the_breakdown_accounts_for_the_pump_energy_with_the_same_bytes_on_any_thread_count_and_merged() {
    let (one, two) = (tmp("t1"), tmp("t2"));
    run_ok(&one, "1");
    run_ok(&two, "2");
    assert_same_files(&one, &two);
    // and through two shards and a merge
    let (s0, s1, merged) = (tmp("s0"), tmp("s1"), tmp("merged"));
    for (k, dir) in [("0/2", &s0), ("1/2", &s1)] {
        let o = sweep(&sweep_file(), dir, &["--shard", k]);
        assert_eq!(o.status.code(), Some(0), "shard {k}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let o = Command::new(BIN).arg("merge").arg(&s0).arg(&s1).arg("--out").arg(&merged).arg("--quiet").output().unwrap();
    assert_eq!(o.status.code(), Some(0), "merge: {}", String::from_utf8_lossy(&o.stderr));
    assert_same_files(&one, &merged);
    let (h, rows) = read_csv(&one.join("breakdown.csv"));
    let (ph, prow) = csv_rows(&one);
    assert_eq!(rows.len(), 9);
    let num = |r: &Vec<String>, name: &str| -> f64 { r[col(&h, name)].parse().unwrap() };
    let losses = [
        "back_to_load",
        "valve_load_path",
        "valve_tank_port",
        "lock_port",
        "relief_valve",
        "accumulator_inlet",
        "piston_leakage",
        "back_check_valves",
        "friction_stops",
        "other",
    ];
    for r in &rows {
        let circuit = &r[col(&h, "circuit")];
        // the status is the row's status in points.csv: an invalid row stays marked
        let p =
            prow.iter().find(|p| p[col(&ph, "sweep")] == "breakdown" && &p[col(&ph, "circuit")] == circuit).unwrap();
        assert_eq!(r[col(&h, "status")], p[col(&ph, "status")], "{circuit}");
        let eff = num(r, "efficiency_pct");
        assert!((eff - 100.0 * p[col(&ph, "efficiency")].parse::<f64>().unwrap()).abs() < 1e-9, "{circuit}");
        assert!((num(r, "load_pct") - eff).abs() < 1e-9, "{circuit}: efficiency is the load share");
        let shares: f64 = losses.iter().map(|l| num(r, &format!("{l}_pct"))).sum();
        let closure = num(r, "closure_error_pct");
        let total = eff + shares;
        assert!((total + closure - 100.0).abs() < 1e-6, "{circuit}: {total} + closure {closure}");
        assert!((total - 100.0).abs() <= closure.abs() + 1e-6, "{circuit}: {total} % of pump energy");
        assert!((num(r, "pump_j") - p[col(&ph, "ledger.pump_j")].parse::<f64>().unwrap()).abs() == 0.0);
        // only the relief circuit has a relief valve to lose energy in
        if circuit != "relief" {
            assert_eq!(num(r, "relief_valve_j"), 0.0, "{circuit}");
        }
        // and only the accumulator circuit an accumulator inlet (0 in points.csv for the others)
        let inlet = p[col(&ph, "ledger.accumulator_inlet_j")].parse::<f64>().unwrap();
        assert_eq!(inlet == 0.0, circuit != "accumulator", "{circuit}: inlet {inlet}");
        assert_eq!(num(r, "accumulator_inlet_j"), inlet, "{circuit}");
    }
}
