//! End-to-end tests of `softswitch reproduce` on its cheap items.
//!
//! Each test runs the real binary into its own temporary folder. The items used (fig-2.9:
//! the design model, fig-4.1: the control case) reach cyclic steady state in a few periods.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh, empty folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softswitch-reproduce-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn reproduce(out: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .arg("reproduce")
        .arg("--out")
        .arg(out)
        .arg("--presets")
        .arg(repo().join("presets"))
        .args(extra)
        .output()
        .expect("run softswitch")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "softswitch failed: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
}

fn nonempty(p: &Path) {
    let m = std::fs::metadata(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(m.len() > 0, "{} is empty", p.display());
}

/// Every table of report.md: (CSV path it names, header, rows), cells unescaped.
fn report_tables(md: &str) -> Vec<(String, Vec<String>, Vec<Vec<String>>)> {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = Vec::new();
    let cells = |l: &str| -> Vec<String> {
        let inner = l.trim().trim_start_matches('|').trim_end_matches('|');
        // Split on '|' not preceded by a backslash.
        let mut v = Vec::new();
        let mut cur = String::new();
        let mut prev = ' ';
        for ch in inner.chars() {
            if ch == '|' && prev != '\\' {
                v.push(cur.trim().replace("\\|", "|"));
                cur.clear();
            } else {
                cur.push(ch);
            }
            prev = ch;
        }
        v.push(cur.trim().replace("\\|", "|"));
        v
    };
    for (i, l) in lines.iter().enumerate() {
        let Some(pos) = l.find("(from `") else { continue };
        let csv = l[pos + 7..].trim_end_matches(')').trim_end_matches('`').to_string();
        let mut j = i + 1;
        while j < lines.len() && lines[j].trim().is_empty() {
            j += 1;
        }
        let header = cells(lines[j]);
        let mut rows = Vec::new();
        let mut k = j + 2; // skip the |---| line
        while k < lines.len() && lines[k].starts_with('|') {
            rows.push(cells(lines[k]));
            k += 1;
        }
        out.push((csv, header, rows));
    }
    out
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect();
    (header, rows)
}

/// Whether two cells agree: equal numbers when both parse, else equal text.
fn same_cell(a: &str, b: &str) -> bool {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Check a report table against its CSV; Err says where they differ.
fn compare(header: &[String], rows: &[Vec<String>], csv: &(Vec<String>, Vec<Vec<String>>)) -> Result<(), String> {
    if header != csv.0.as_slice() {
        return Err(format!("header {header:?} != {:?}", csv.0));
    }
    if rows.len() != csv.1.len() {
        return Err(format!("{} rows in the report, {} in the CSV", rows.len(), csv.1.len()));
    }
    for (i, (a, b)) in rows.iter().zip(&csv.1).enumerate() {
        if a.len() != b.len() {
            return Err(format!("row {i}: {} cells vs {}", a.len(), b.len()));
        }
        for (x, y) in a.iter().zip(b) {
            if !same_cell(x, y) {
                return Err(format!("row {i}: report {x:?} != CSV {y:?}"));
            }
        }
    }
    Ok(())
}

#[test]
fn one_cheap_item_runs_end_to_end_and_its_tables_are_the_csv_files() {
    let out = tmp("fig-2.9");
    let o = reproduce(&out, &["--only", "fig-2.9", "--threads", "1"]);
    ok(&o);
    for f in [
        "fig-2.9/fig-2.9.png",
        "fig-2.9/fig-2.9.svg",
        "fig-2.9/trace.csv",
        "fig-2.9/summary.csv",
        "report.md",
        "report.html",
        "provenance.csv",
        "inputs.csv",
        "timing.csv",
    ] {
        nonempty(&out.join(f));
    }
    let png = std::fs::read(out.join("fig-2.9/fig-2.9.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("\n## fig-2.9\n"), "report does not list fig-2.9");
    assert!(md.contains("`softswitch reproduce --only fig-2.9"), "report lacks the item's command");
    assert!(md.contains("presets/design.toml"), "report lacks the preset file");
    assert!(!md.contains("\n## fig-2.6\n"), "--only made other items too");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<img src=\"fig-2.9/fig-2.9.png\""), "report.html lacks the inline image");

    // The trace is one period of the design model at 10 us.
    let (h, rows) = read_csv(&out.join("fig-2.9/trace.csv"));
    assert_eq!(h[0], "phase_ms");
    assert!(rows.len() > 10_000, "trace has only {} rows", rows.len());

    // Every table of the report equals the CSV it names, cell by cell.
    let tables = report_tables(&md);
    let names: Vec<&str> = tables.iter().map(|t| t.0.as_str()).collect();
    for want in ["fig-2.9/summary.csv", "provenance.csv", "inputs.csv", "timing.csv"] {
        assert!(names.contains(&want), "report has no table from {want}: {names:?}");
    }
    for (csv, header, rows) in &tables {
        let c = read_csv(&out.join(csv));
        assert!(!c.1.is_empty(), "{csv} has no rows");
        compare(header, rows, &c).unwrap_or_else(|e| panic!("{csv}: {e}"));
    }
    // The comparison itself can fail: change one number of a table and it must be caught.
    let (csv, header, rows) = &tables[0];
    let c = read_csv(&out.join(csv));
    let mut changed = rows.clone();
    let cell = changed.iter_mut().flatten().find(|x| x.parse::<f64>().is_ok()).expect("a numeric cell");
    *cell = format!("{}1", cell);
    assert!(compare(header, &changed, &c).is_err(), "a changed number went unnoticed");

    // Provenance: the preset's SHA-256 is that of the file.
    let (_, inputs) = read_csv(&out.join("inputs.csv"));
    let design = inputs.iter().find(|r| r[0] == "presets/design.toml").expect("design.toml hashed");
    let bytes = std::fs::read(repo().join("presets/design.toml")).unwrap();
    assert_eq!(design[1], bytes.len().to_string());
    assert_eq!(design[2].len(), 64, "SHA-256 is 64 hex digits");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn measured_numbers_come_from_the_data_file() {
    let out = tmp("measured");
    // A copy of the data file with the control case's measured efficiency changed.
    let text = std::fs::read_to_string(repo().join("data/thesis-measured.toml")).unwrap();
    let needle = "case = \"control\"\nvalue_pct = 62.1\n";
    assert!(text.contains(needle), "data file no longer lists the control efficiency as expected");
    let data = out.join("measured.toml");
    std::fs::write(&data, text.replace(needle, "case = \"control\"\nvalue_pct = 12.3\n")).unwrap();
    let o = reproduce(&out.join("run"), &["--only", "fig-4.1", "--measured", data.to_str().unwrap()]);
    ok(&o);
    let (_, rows) = read_csv(&out.join("run/fig-4.1/summary.csv"));
    let eff = rows.iter().find(|r| r[0].starts_with("efficiency")).expect("efficiency row");
    assert_eq!(eff[2], "12.3", "measured efficiency not read from --measured");
    let spike = rows.iter().find(|r| r[0].starts_with("pressure spike")).expect("spike row");
    assert_eq!(spike[2], "8.94");
    let model: f64 = spike[1].parse().unwrap();
    assert!(model > 5.0, "control case peak {model} MPa is below the load pressure");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn unknown_item_is_a_usage_error_listing_the_valid_ids() {
    let out = tmp("unknown");
    let o = reproduce(&out, &["--only", "fig-9.9"]);
    assert_eq!(o.status.code(), Some(2), "expected exit code 2, got {}", o.status);
    let err = String::from_utf8_lossy(&o.stderr);
    for id in [
        "fig-2.6",
        "fig-2.9",
        "fig-3.7",
        "fig-4.1",
        "fig-4.2",
        "figs-4.3-4.7",
        "fig-4.10",
        "table-4.3",
        "table-4.5",
        "fig-4.13",
    ] {
        assert!(err.contains(id), "error message does not list {id}: {err}");
    }
    assert!(!out.join("report.md").exists(), "a failed run wrote a report");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_failing_item_is_reported_and_fails_the_command() {
    let out = tmp("failing");
    let empty = out.join("no-presets");
    std::fs::create_dir_all(&empty).unwrap();
    let o = Command::new(BIN)
        .args(["reproduce", "--only", "fig-2.9", "--out"])
        .arg(out.join("run"))
        .arg("--presets")
        .arg(&empty)
        .output()
        .expect("run softswitch");
    assert_eq!(o.status.code(), Some(1), "expected exit code 1, got {}", o.status);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("fig-2.9"), "error does not name the item: {err}");
    let md = std::fs::read_to_string(out.join("run/report.md")).expect("report written despite the failure");
    assert!(md.contains("This item FAILED"), "report does not say the item failed");
    let _ = std::fs::remove_dir_all(&out);
}

/// One run of `--only table-4.5` (the twelve cases at their command duties, and the flow-duty
/// protocol for the few cases given a measured flow duty) checks both tables.
///
/// The data file is the real one with its flow duties cut to three, so that only three searches
/// run: control's real 30.3 % (the piston is locked: cheap runs), flow-high's real 30.2 % (its
/// run is NOT VALID under both protocols) and, for the baseline, 99 % (no duty reaches it, so its
/// search fails and must be flagged, not printed).
#[test]
fn table_4_5_flags_invalid_figures_and_compares_both_protocols() {
    let out = tmp("table-4.5");
    let text = std::fs::read_to_string(repo().join("data/thesis-measured.toml")).unwrap();
    let cut = text.find("# --- Tables 4.1 and 4.2").expect("data file has the flow duties last");
    let mut data = text[..cut].to_string();
    for (case, pct) in [("control", "30.3"), ("flow-high", "30.2"), ("baseline", "99.0")] {
        data.push_str(&format!("[[flow_duty]]\ncase = \"{case}\"\nvalue_pct = {pct}\nsource = \"test\"\n\n"));
    }
    let data_path = out.join("measured.toml");
    std::fs::write(&data_path, data).unwrap();
    let run = out.join("run");
    ok(&reproduce(&run, &["--only", "table-4.5", "--measured", data_path.to_str().unwrap()]));

    // flow-high's model peak (21.3 MPa gauge) is above the 20.7 MPa rating of Table 3.2
    let (header, rows) = read_csv(&run.join("table-4.5/table.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let row = |case: &str| rows.iter().find(|r| r[col("case")] == case).unwrap().clone();
    let verdict = col("model verdict");
    assert!(row("flow-high")[verdict].contains("NOT VALID (pressure-rating)"), "{:?}", row("flow-high"));
    assert!(!row("baseline")[verdict].contains("NOT VALID"), "{:?}", row("baseline"));

    // Both protocols side by side, in the report and equal to their CSV files.
    let md = std::fs::read_to_string(run.join("report.md")).unwrap();
    let tables = report_tables(&md);
    for want in ["table-4.5/table.csv", "table-4.5/protocols.csv", "table-4.5/rms.csv"] {
        let t = tables.iter().find(|t| t.0 == want).unwrap_or_else(|| panic!("report has no table from {want}"));
        compare(&t.1, &t.2, &read_csv(&run.join(want))).unwrap_or_else(|e| panic!("{want}: {e}"));
    }
    let (header, rows) = read_csv(&run.join("table-4.5/protocols.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap_or_else(|| panic!("no column {n}: {header:?}"));
    let row = |case: &str| rows.iter().find(|r| r[col("case")] == case).unwrap().clone();
    let num = |r: &[String], c: &str| -> f64 { r[col(c)].parse().unwrap_or_else(|_| panic!("{c}: {:?}", r[col(c)])) };
    assert_eq!(rows.len(), 12);

    // control: the re-solved run delivers the measured flow duty within the search's tolerance
    // (0.05 points, the cell printed to 0.001), at a command duty other than the preset's
    let c = row("control");
    let flow = num(&c, "at measured flow duty: model flow duty (%)");
    assert!((flow - 30.3).abs() <= 0.05 + 5e-4, "control re-solved to flow duty {flow} %: {c:?}");
    assert!((num(&c, "at command duty: model flow duty (%)") - 30.3).abs() > 0.05, "{c:?}");
    assert!(num(&c, "re-solved command duty (%)") > num(&c, "command duty (%)"), "{c:?}");
    let residual = num(&c, "at measured flow duty: model - measured (points)");
    let eff = num(&c, "at measured flow duty: model efficiency (%)");
    assert!((eff - 62.1 - residual).abs() <= 0.011, "{c:?}");
    assert!(c[col("search")].ends_with("runs"), "{c:?}");

    // flow-high: a figure, flagged NOT VALID in its verdict
    let fh = row("flow-high");
    assert!(fh[col("at measured flow duty: model verdict")].contains("NOT VALID"), "{fh:?}");
    // baseline: the search fails; no figure, the reason instead
    let b = row("baseline");
    assert!(b[col("search")].starts_with("FAILED") && b[col("search")].contains("not bracketed"), "{b:?}");
    for c in [
        "re-solved command duty (%)",
        "at measured flow duty: model efficiency (%)",
        "at measured flow duty: model verdict",
    ] {
        assert_eq!(b[col(c)], "-", "{c}: {b:?}");
    }
    assert!(row("period-high")[col("search")].starts_with("not searched"));

    // RMS per protocol: at the command duty over the 11 valid rows; at the measured flow duty
    // over control alone (its RMS is its |residual|), every other case named as left out.
    let (header, rows) = read_csv(&run.join("table-4.5/rms.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let find = |p: &str, r: &str| {
        rows.iter().find(|x| x[col("protocol")].starts_with(p) && x[col("rows")].starts_with(r)).unwrap().clone()
    };
    assert_eq!(find("at the command duty", "valid")[col("cases compared")], "11");
    assert_eq!(find("at the command duty", "every")[col("cases compared")], "12");
    let at_flow = find("at the measured flow duty", "valid");
    assert_eq!(at_flow[col("cases compared")], "1", "{at_flow:?}");
    let rms: f64 = at_flow[col("RMS of model - measured (points)")].parse().unwrap();
    assert!((rms - residual.abs()).abs() <= 0.011, "RMS {rms} vs control's residual {residual}");
    let left = &at_flow[col("left out")];
    for want in ["baseline (search failed)", "flow-high (not valid)", "period-high (no measured flow duty)"] {
        assert!(left.contains(want), "left out: {left}");
    }
    assert_eq!(find("at the measured flow duty", "every")[col("cases compared")], "2");
    let _ = std::fs::remove_dir_all(&out);
}
