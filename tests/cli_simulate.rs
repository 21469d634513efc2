//! `softswitch simulate` end to end: bad input gives one clear line and exit code 2, a numerical
//! blow-up exit code 1, and a good run prints and writes what the docs promise.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Run the binary from the repository root.
fn softswitch(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_softswitch")).args(args).current_dir(root()).output().expect("binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli_simulate-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

/// A preset file extending the baseline with extra lines (line 1 is `extends`).
fn preset_with(name: &str, lines: &str) -> PathBuf {
    let d = scratch(name);
    let base = root().join("presets/baseline.toml");
    let p = d.join(format!("{name}.toml"));
    let text = format!("extends = {:?}\n{lines}", base.display().to_string());
    std::fs::write(&p, text).expect("preset written");
    p
}

/// Exit code 2, exactly one line on stderr, no panic, and every `needle` in that line.
fn assert_usage_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line expected: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr should contain {n:?}: {err}");
    }
    assert!(o.stdout.is_empty(), "nothing on stdout: {}", stdout(o));
}

#[test]
fn missing_file() {
    let o = softswitch(&["simulate", "presets/no-such-preset.toml"]);
    assert_usage_error(&o, &["presets/no-such-preset.toml", "cannot read"]);
}

#[test]
fn malformed_toml_names_file_and_line() {
    let p = preset_with("malformed", "duty = 0.5\nperiod_s = = 0.1\n");
    let o = softswitch(&["simulate", p.to_str().unwrap()]);
    assert_usage_error(&o, &[&format!("{}:3", p.display()), "malformed TOML"]);
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let p = preset_with("unknown", "duty = 0.5\nbogus_pressure_mpa = 1.0\n");
    let o = softswitch(&["simulate", p.to_str().unwrap()]);
    assert_usage_error(&o, &[&format!("{}:3", p.display()), "bogus_pressure_mpa", "unknown key"]);
}

#[test]
fn out_of_range_names_key_and_range() {
    let p = preset_with("range", "duty = 1.5\n");
    let o = softswitch(&["simulate", p.to_str().unwrap()]);
    assert_usage_error(&o, &[&format!("{}:2", p.display()), "duty", "allowed", "1.5"]);
}

#[test]
fn wrong_type_names_key_and_expected_type() {
    let p = preset_with("type", "preload_n = \"strong\"\n");
    let o = softswitch(&["simulate", p.to_str().unwrap()]);
    assert_usage_error(&o, &[&format!("{}:2", p.display()), "preload_n", "expected a number"]);
}

#[test]
fn bad_extends_names_the_missing_file() {
    let d = scratch("extends");
    let p = d.join("child.toml");
    std::fs::write(&p, "extends = \"nowhere.toml\"\n").unwrap();
    let o = softswitch(&["simulate", p.to_str().unwrap()]);
    assert_usage_error(&o, &["nowhere.toml", "cannot read"]);
}

#[test]
fn bad_set_without_equals() {
    let o = softswitch(&["simulate", "presets/baseline.toml", "--set", "duty"]);
    assert_usage_error(&o, &["--set", "KEY=VALUE"]);
}

#[test]
fn bad_set_unknown_key() {
    let o = softswitch(&["simulate", "presets/baseline.toml", "--set", "dutty=0.5"]);
    assert_usage_error(&o, &["--set", "dutty", "unknown key"]);
}

#[test]
fn bad_set_out_of_range() {
    let o = softswitch(&["simulate", "presets/baseline.toml", "--set", "load_pressure_mpa=-3"]);
    assert_usage_error(&o, &["--set", "load_pressure_mpa", "allowed", "MPa"]);
}

#[test]
fn bad_set_wrong_type() {
    let o = softswitch(&["simulate", "presets/baseline.toml", "--set", "period_s=slow"]);
    assert_usage_error(&o, &["--set", "period_s", "expected a number"]);
}

#[test]
fn bad_dt_flag_is_a_usage_error() {
    let o = softswitch(&["simulate", "presets/baseline.toml", "--dt", "0.5"]);
    assert_usage_error(&o, &["--dt", "time_step_s", "allowed"]);
}

#[test]
fn bad_sample_interval() {
    let o = softswitch(&["simulate", "presets/baseline.toml", "--sample-interval-us", "0"]);
    assert_usage_error(&o, &["--sample-interval-us", "allowed"]);
}

#[test]
fn bad_solver_name_is_rejected_by_clap() {
    let o = softswitch(&["simulate", "presets/baseline.toml", "--solver", "rk4"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("rk4"));
}

#[test]
fn blow_up_names_time_and_state_exit_1() {
    // The switched volume must exceed load pressure to deliver, so a pressure limit just above
    // it stops the run as a "blow-up" within the first period.
    let o = softswitch(&["simulate", "presets/baseline.toml", "--set", "pressure_limit_mpa=5.7"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    for n in ["presets/baseline.toml", "t = ", "p_switch", "p_back", "x_piston", "Pa"] {
        assert!(err.contains(n), "stderr should contain {n:?}: {err}");
    }
}

fn json_of(args: &[&str]) -> Value {
    json_with_code(args, 0)
}

/// The JSON report of a run expected to exit with `code` (4: written but not valid).
fn json_with_code(args: &[&str], code: i32) -> Value {
    let o = softswitch(args);
    assert_eq!(o.status.code(), Some(code), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", stdout(&o)))
}

/// The report of a run cut at the period cap before steady state: written, flagged, exit 4.
fn json_capped(args: &[&str]) -> Value {
    let j = json_with_code(args, 4);
    assert_eq!(j["valid"], false);
    assert_eq!(j["steady_state_reached"], false);
    let checks: Vec<&str> = j["warnings"].as_array().unwrap().iter().map(|w| w["check"].as_str().unwrap()).collect();
    assert!(checks.contains(&"not-steady"), "{checks:?}");
    j
}

const REQUIRED: [&str; 16] = [
    "efficiency",
    "efficiency_absolute",
    "flow_duty",
    "control_valve_duty",
    "energy_load_j",
    "energy_pump_j",
    "peak_switch_pressure_pa",
    "peak_back_pressure_pa",
    "max_piston_displacement_m",
    "unlock_time_s",
    "reseat_time_s",
    "hits_stop",
    "verdict",
    "periods_simulated",
    "steps",
    "wall_time_s",
];

#[test]
fn json_has_the_fields_and_set_changes_the_result() {
    let base = json_of(&["simulate", "presets/baseline.toml", "--json"]);
    for k in REQUIRED {
        assert!(base.get(k).is_some(), "missing field {k}: {base}");
    }
    assert_eq!(base["preset"], "baseline");
    assert_eq!(base["circuit"], "soft-switch");
    let eff = base["efficiency"].as_f64().unwrap();
    assert!(eff > 0.0 && eff < 1.0, "{eff}");
    assert!(base["efficiency_absolute"].as_f64().unwrap() < eff, "absolute pressures give a lower ratio");
    assert!(base["verdict"].is_string());
    assert!(base["unlock_time_s"].is_number() || base["unlock_time_s"].is_null());
    assert!(base["stats"]["steps"].as_u64().unwrap() == base["steps"].as_u64().unwrap());

    let other = json_of(&["simulate", "presets/baseline.toml", "--json", "--set", "duty=0.5"]);
    assert_eq!(other["overrides"][0], "duty=0.5");
    assert_ne!(other["flow_duty"], base["flow_duty"], "--set duty must change the flow duty");
    assert_ne!(other["efficiency"], base["efficiency"]);
}

/// The instrument model (docs/model.md "Instrument model"): off, the JSON has no `as_measured`;
/// on, it carries the three figures `softswitch calibrate` reads, and the table prints them
/// beside the model's.
#[test]
fn instrument_adds_the_as_measured_figures() {
    let off = json_of(&["simulate", "presets/baseline.toml", "--json"]);
    assert!(off.get("as_measured").is_none(), "{off}");
    let on = json_of(&["simulate", "presets/baseline.toml", "--json", "--set", "instrument=true"]);
    let m = &on["as_measured"];
    for k in ["efficiency", "flow_duty", "pressure_spike_pa"] {
        assert!(m[k].is_number(), "missing as_measured.{k}: {m}");
    }
    assert_eq!(on["efficiency"], off["efficiency"], "the instruments only read");
    assert!(m["efficiency"].as_f64().unwrap() < on["efficiency"].as_f64().unwrap());
    let o = softswitch(&["simulate", "presets/baseline.toml", "--set", "instrument=true"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("As measured (instrument model"), "{}", stdout(&o));
}

/// `--set load_line=true` (docs/model.md "Rig load line") adds `load_line` to the JSON, a
/// "Load line" block to the table and the line's two columns to trace.csv; off, none of them.
/// Its mean pressure sits above the load pressure (the relief valve's override).
#[test]
fn load_line_adds_its_figures_and_trace_columns() {
    let off = json_of(&["simulate", "presets/baseline.toml", "--json"]);
    assert!(off.get("load_line").is_none(), "{off}");
    let on = json_of(&["simulate", "presets/baseline.toml", "--json", "--set", "load_line=true"]);
    let ll = &on["load_line"];
    for k in ["mean_pressure_pa", "min_pressure_pa", "max_pressure_pa", "ripple_pa", "volume_relief_m3"] {
        assert!(ll[k].is_number(), "missing load_line.{k}: {ll}");
    }
    let mean = ll["mean_pressure_pa"].as_f64().unwrap();
    assert!(mean > 5.62e6 && mean < 5.62e6 + 0.1e6, "{mean}");
    assert_eq!(on["ledger"]["load_via_back_cv_j"].as_f64(), Some(0.0), "the relief valve delivers");
    assert_ne!(on["efficiency"], off["efficiency"]);
    let d = scratch("load-line");
    let o = softswitch(&["simulate", "presets/baseline.toml", "--set", "load_line=true", "--out", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("Load line (rig option load_line"), "{}", stdout(&o));
    assert!(stdout(&o).contains("to load via load relief valve"), "{}", stdout(&o));
    let trace = std::fs::read_to_string(d.join("trace.csv")).unwrap();
    let header = trace.lines().next().unwrap();
    assert!(header.ends_with(",p_load_line_pa,q_load_relief_m3s"), "{header}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn dt_flag_maps_to_time_step() {
    // two periods are not enough for steady state on the design model: the report says so
    let j = json_capped(&["simulate", "presets/design.toml", "--json", "--dt", "2e-6", "--set", "max_periods=2"]);
    assert_eq!(j["overrides"][1], "time_step_s=2e-6");
    let period = 0.15;
    assert_eq!(j["period_steps"].as_u64().unwrap(), (period / 2e-6_f64).round() as u64);
    assert_eq!(j["periods_simulated"], 2);
}

#[test]
fn locked_control_reports_not_applicable_and_no_unlock() {
    let j = json_of(&["simulate", "presets/control.toml", "--json"]);
    assert_eq!(j["circuit"], "locked");
    assert_eq!(j["verdict"], "not-applicable");
    assert!(j["unlock_time_s"].is_null(), "a locked piston never unlocks: {}", j["unlock_time_s"]);
    assert_eq!(j["max_piston_displacement_m"].as_f64(), Some(0.0));
}

#[test]
fn out_writes_every_file() {
    let d = scratch("out");
    let o = softswitch(&["simulate", "presets/baseline.toml", "--out", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let table = stdout(&o);
    for n in ["efficiency", "closure error", "MPa", "mm", "ms", "verdict", "periods simulated", "wall time"] {
        assert!(table.contains(n), "table should mention {n:?}:\n{table}");
    }
    for f in ["report.json", "case.toml", "trace.csv", "valve.png", "valve.svg", "piston.png", "piston.svg"] {
        let len = std::fs::metadata(d.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} missing or empty");
    }
    for f in ["valve.png", "piston.png"] {
        let bytes = std::fs::read(d.join(f)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f} is a PNG");
    }
    for f in ["valve.svg", "piston.svg"] {
        let text = std::fs::read_to_string(d.join(f)).unwrap();
        assert!(text.contains("<svg") && text.contains("</svg>"), "{f} is an SVG");
        assert!(text.contains("P_switch") || text.contains("spool"), "{f} has its labels as text");
    }
    let report: Value = serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
    for k in REQUIRED {
        assert!(report.get(k).is_some(), "report.json lacks {k}");
    }
    let csv = std::fs::read_to_string(d.join("trace.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let circuit = softswitch_core::Circuit::SoftSwitch.components();
    assert_eq!(header, softswitch_core::trace::TraceRow::column_names_for(&circuit).join(","));
    let rows: Vec<&str> = lines.collect();
    // Two periods of 0.15 s every 10 us: 30 000 rows, far fewer than a million.
    assert!(rows.len() > 1000 && rows.len() < 100_000, "{} rows", rows.len());
    let t: Vec<f64> = rows.iter().map(|r| r.split(',').next().unwrap().parse().unwrap()).collect();
    assert!(t.windows(2).all(|w| w[1] > w[0]), "time increases");
    let span = t[t.len() - 1] - t[0];
    assert!((span - 0.3).abs() < 1e-3, "two periods: {span}");
    // The resolved case loads back and gives the same case.
    let (_, again) = softswitch_cli::load_case(&d.join("case.toml"), &[]).expect("case.toml loads");
    let (_, orig) = softswitch_cli::load_case(&root().join("presets/baseline.toml"), &[]).unwrap();
    assert_eq!(again.circuit, orig.circuit);
    for s in softswitch_core::keys::PARAM_SPECS {
        let (a, b) = ((s.get)(&again), (s.get)(&orig));
        assert!((a - b).abs() <= 1e-12 * a.abs().max(b.abs()), "{}: {a} vs {b}", s.key);
    }
}

#[test]
fn sample_interval_controls_the_trace_rows() {
    let d = scratch("interval");
    let o = softswitch(&[
        "simulate",
        "presets/design.toml",
        "--set",
        "max_periods=2",
        "--sample-interval-us",
        "1000",
        "--json",
        "--out",
        d.to_str().unwrap(),
    ]);
    // capped at two periods before steady state: flagged (exit 4), files still written
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let _: Value = serde_json::from_str(&stdout(&o)).expect("--json with --out prints only JSON");
    assert!(d.join("report.json").exists());
    let rows = std::fs::read_to_string(d.join("trace.csv")).unwrap().lines().count() - 1;
    // Two periods of 150 ms every 1 ms; the run's very first step (t = 1 us) is also sampled
    // because only two periods were run.
    assert!((300..=301).contains(&rows), "two periods of 150 ms every 1 ms: {rows} rows");
}

/// A twin's JSON report names its second switch's own criteria beside the circuit's verdict; a
/// circuit with one locking switch has no such field (its JSON keeps the fields it had).
#[test]
fn the_twin_reports_its_second_switch() {
    let twin = json_of(&["simulate", "presets/twin.toml", "--json", "--solver", "adaptive"]);
    let s2 = &twin["second_switch"];
    assert!(s2.is_object(), "{twin}");
    for key in ["verdict", "failures", "unlock_time_s", "unlock_relative_s", "reseat_time_s", "max_displacement_m"] {
        assert!(s2.get(key).is_some(), "second_switch lacks {key}: {s2}");
    }
    assert!(s2["max_displacement_m"].as_f64().is_some_and(|x| x > 0.0), "{s2}");
    let one = json_of(&["simulate", "presets/baseline.toml", "--json", "--solver", "adaptive"]);
    assert!(one.get("second_switch").is_none(), "{one}");
}

/// The driven spool runs with either solver and prints its flow forces.
#[test]
fn driven_spool_runs_with_either_solver() {
    let set = ["--set", "spool_flow_force_coefficient=0.72"];
    for solver in ["euler", "adaptive"] {
        let o = softswitch(&[&["simulate", "presets/baseline.toml", "--solver", solver][..], &set[..]].concat());
        assert_eq!(o.status.code(), Some(0), "{solver}: {}", stderr(&o));
        let out = stdout(&o);
        assert!(out.contains("Driven spool flow forces") && out.contains("peak tank port force"), "{solver}: {out}");
    }
}
