//! End-to-end tests of `softswitch robust` on `tests/robust-tiny.toml` (3 toleranced keys, a
//! 2-value wear curve, a 2-point and a 2 x 2 window at the fixed command duty, at most 3 periods per run):
//! bad `[tolerances]`/`[wear]` tables, zero-width tolerances giving the nominal design, a single
//! scenario giving a plain sweep's rows, the same bytes with 1 and 2 threads, `--resume`
//! after a cut journal line giving the bytes of a straight run, and `--shard` runs merged by
//! `softswitch merge` giving them too (bad shards and merges refused).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

fn tiny() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/robust-tiny.toml")
}

fn baseline() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../presets/baseline.toml")
        .canonicalize()
        .unwrap()
        .display()
        .to_string()
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softswitch-robust-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn robust(preset: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(BIN).arg("robust").arg(preset).arg("--out").arg(out).arg("--quiet").args(extra).output().unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "exit {:?}\nstderr: {}", o.status.code(), String::from_utf8_lossy(&o.stderr));
}

const FILES: [&str; 13] = [
    "summary.md",
    "draws.csv",
    "points.csv",
    "sensitivity.csv",
    "wear.csv",
    "coverage-histogram.svg",
    "sensitivity-tornado.svg",
    "wear-curve.svg",
    "coverage-histogram.png",
    "share-tiny.svg",
    "share-grid.svg",
    "share-grid.png",
    "journal.jsonl",
];

fn same_files(a: &Path, b: &Path) {
    for f in FILES {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between {} and {}", a.display(), b.display());
    }
}

/// Rows of a CSV file as (header, rows of cells).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    let header = lines.next().unwrap();
    (header, lines.collect())
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

const WINDOW: &str = "\n[optimize.window.tiny]\naxes = [\n  { key = \"load_pressure_mpa\", values = [5.0, 6.0] },\n]\n";

/// A plain sweep of [`WINDOW`]'s axes on the baseline at `max_periods`, with `extra` flags, into
/// `d/sweep`; the folder.
fn plain_sweep(d: &Path, max_periods: u32, extra: &[&str]) -> PathBuf {
    let sweep_file = d.join("sweep.toml");
    let axes = WINDOW.replace("optimize.window.", "sweep.");
    std::fs::write(&sweep_file, format!("extends = {:?}\nmax_periods = {max_periods}\n{axes}", baseline())).unwrap();
    let sweep_out = d.join("sweep");
    let o = Command::new(BIN)
        .args(["sweep", sweep_file.to_str().unwrap(), "--quiet"])
        .args(extra)
        .arg("--out")
        .arg(&sweep_out)
        .output()
        .unwrap();
    ok(&o);
    sweep_out
}

fn study(d: &Path, name: &str, body: &str) -> PathBuf {
    let f = d.join(format!("{name}.toml"));
    std::fs::write(&f, format!("extends = {:?}\nmax_periods = 3\n{body}{WINDOW}", baseline())).unwrap();
    f
}

#[test]
fn bad_tables_name_file_line_and_key() {
    let d = tmp("bad");
    let cases: [(&str, &str, &str, &str); 10] = [
        (
            "unknown",
            "[tolerances]\npreloadd_n = { uniform = 0.1 }\n",
            ":4: key `tolerances.preloadd_n`",
            "did you mean preload_n",
        ),
        (
            "run-key",
            "[tolerances]\nmax_periods = { uniform = 1.0 }\n",
            ":4: key `tolerances.max_periods`",
            "cannot be toleranced",
        ),
        (
            "axis",
            "[tolerances]\nload_pressure_mpa = { uniform = 0.1 }\n",
            ":4: key `tolerances.load_pressure_mpa`",
            "is an axis of window `tiny`",
        ),
        (
            "distribution",
            "[tolerances]\npreload_n = { triangular = 0.1 }\n",
            ":4: key `tolerances.preload_n`",
            "unknown distribution",
        ),
        (
            "negative",
            "\n[tolerances]\n\npreload_n = { uniform = -0.1 }\n",
            ":6: key `tolerances.preload_n`",
            "width must be",
        ),
        (
            "range",
            "[tolerances]\npiston_mass_g = { uniform = 0.1 }\npreload_n = { uniform = 30.0 }\n",
            ":5: key `tolerances.preload_n`",
            "leaves the key's range",
        ),
        (
            "empty-values",
            "[tolerances]\npreload_n = { values = [] }\n",
            ":4: key `tolerances.preload_n`",
            "empty `values`",
        ),
        (
            "wear-key",
            "[tolerances]\npreload_n = { uniform = 0.1 }\n[wear]\nkey = \"gapp_um\"\nvalues = [10.0, 20.0]\n",
            ":6: key `wear.key (gapp_um)`",
            "did you mean gap_um",
        ),
        (
            "wear-one",
            "[tolerances]\npreload_n = { uniform = 0.1 }\n[wear]\nkey = \"gap_um\"\nvalues = [10.0]\n",
            ":7: key `wear.values`",
            "at least 2",
        ),
        (
            "robust-field",
            "[tolerances]\npreload_n = { uniform = 0.1 }\n[robust]\ndraw = 3\n",
            ":6: key `robust.draw`",
            "unknown field",
        ),
    ];
    for (name, body, at, what) in cases {
        let f = study(&d, name, body);
        let o = robust(&f, &d.join(format!("out-{name}")), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(&format!("{}{at}", f.display())), "{name}: expected `{at}` in {err}");
        assert!(err.contains(what), "{name}: expected `{what}` in {err}");
        assert!(!d.join(format!("out-{name}")).join("journal.jsonl").exists(), "{name}: nothing runs");
    }
}

#[test]
fn zero_width_tolerances_give_the_nominal_design_for_every_build() {
    let d = tmp("zero");
    let f = study(
        &d,
        "zero",
        "[tolerances]\npreload_n = { uniform = 0.0, relative = true }\nsleeve_shim_mm = { uniform = 0 }\n\
         piston_mass_g = { normal = 0.0 }\n[robust]\ndraws = 3\n",
    );
    let out = d.join("out");
    ok(&robust(&f, &out, &["--window", tiny().to_str().unwrap()]));
    let (h, rows) = csv(&out.join("draws.csv"));
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(
            (&r[col(&h, "piston_mass_g")][..], &r[col(&h, "preload_n")][..], &r[col(&h, "sleeve_shim_mm")][..]),
            ("17", "27.3", "2.54")
        );
    }
    // every build's coverage is the nominal design's, and its points are the same bytes
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let nominal = summary.lines().find(|l| l.starts_with("| nominal design |")).unwrap();
    for r in &rows {
        let want = format!("| nominal design | {}/{} ", r[col(&h, "covered")], r[col(&h, "points")]);
        assert!(nominal.starts_with(&want), "{nominal} vs {want}");
    }
    let (ph, pts) = csv(&out.join("points.csv"));
    let strip = |b: &str| -> Vec<Vec<String>> { pts.iter().filter(|r| r[0] == b).map(|r| r[1..].to_vec()).collect() };
    assert_eq!(strip("0").len().to_string(), rows[0][col(&h, "points")], "{ph:?}");
    assert_eq!(strip("0"), strip("1"));
    assert_eq!(strip("0"), strip("2"));
}

#[test]
fn a_single_scenario_gives_the_rows_of_a_plain_sweep() {
    let d = tmp("scenario");
    let f = study(&d, "one", "[tolerances]\nsleeve_shim_mm = { values = [2.2] }\n[robust]\ndraws = 1\n");
    let out = d.join("robust");
    ok(&robust(&f, &out, &[]));
    let sweep_out = plain_sweep(&d, 3, &["--set", "sleeve_shim_mm=2.2"]);
    let (rh, rrows) = csv(&out.join("points.csv"));
    let (sh, srows) = csv(&sweep_out.join("points.csv"));
    assert_eq!(rrows.len(), srows.len());
    assert_eq!(rrows.len(), 2);
    let mut proper = 0;
    for (r, s) in rrows.iter().zip(&srows) {
        for c in ["load_pressure_mpa", "status", "verdict", "valid", "efficiency", "flow_duty"] {
            assert_eq!(r[col(&rh, c)], s[col(&sh, c)], "column {c}");
        }
        proper += usize::from(
            s[col(&sh, "status")] == "ok" && s[col(&sh, "valid")] == "true" && s[col(&sh, "verdict")] == "proper",
        );
    }
    let (dh, drows) = csv(&out.join("draws.csv"));
    assert_eq!(drows[0][col(&dh, "sleeve_shim_mm")], "2.2");
    assert_eq!(drows[0][col(&dh, "covered")], proper.to_string());
    // a fixed command duty runs each point once: the summary counts one simulation per run x point
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let line = summary.lines().find(|l| l.starts_with("Simulations: ")).expect("a Simulations line");
    let words: Vec<&str> = line.split_whitespace().collect();
    let (sims, runs, points): (usize, usize, usize) =
        (words[1].parse().unwrap(), words[3].parse().unwrap(), words[6].parse().unwrap());
    assert_eq!((points, sims), (2, runs * 2), "{line}");
    assert!(line.contains("(1 per point;"), "{line}");
}

/// At a target flow duty, a build's duty searches start where the nominal design's found them,
/// and still land on the duty a plain sweep of that build finds from its own (kinematic) start:
/// the same duty, efficiency and flow duty in every row.
#[test]
fn a_build_searching_from_the_nominal_duties_finds_the_plain_sweeps_duties() {
    let d = tmp("target");
    let window = "\n[optimize.window.tiny]\ntarget_flow_duty = 0.3\naxes = [\n  { key = \"load_pressure_mpa\", values = [5.0, 6.0] },\n]\n";
    let f = d.join("target.toml");
    let body = "[tolerances]\nsleeve_shim_mm = { values = [2.4] }\n[robust]\ndraws = 1\n";
    std::fs::write(&f, format!("extends = {:?}\nmax_periods = 4\n{body}{window}", baseline())).unwrap();
    let out = d.join("robust");
    ok(&robust(&f, &out, &[]));
    let sweep_out = plain_sweep(&d, 4, &["--set", "sleeve_shim_mm=2.4", "--target-flow-duty", "0.3"]);
    let (rh, rrows) = csv(&out.join("points.csv"));
    let (sh, srows) = csv(&sweep_out.join("points.csv"));
    // the build's rows
    let build: Vec<&Vec<String>> = rrows.iter().filter(|r| r[0] == "0").collect();
    assert_eq!(build.len(), srows.len(), "{rh:?}");
    for (r, s) in build.iter().zip(&srows) {
        for c in ["load_pressure_mpa", "status", "duty", "efficiency", "flow_duty"] {
            assert_eq!(r[col(&rh, c)], s[col(&sh, c)], "column {c}");
        }
    }
}

#[test]
fn same_bytes_with_one_and_two_threads() {
    let d = tmp("threads");
    ok(&robust(&tiny(), &d.join("t1"), &["--threads", "1"]));
    ok(&robust(&tiny(), &d.join("t2"), &["--threads", "2"]));
    same_files(&d.join("t1"), &d.join("t2"));
    // the builds are spread: not every build is the nominal design
    let (h, rows) = csv(&d.join("t1").join("draws.csv"));
    assert!(rows.iter().any(|r| r[col(&h, "preload_n")] != "27.3"));
}

#[test]
fn resume_after_a_cut_line_gives_the_bytes_of_a_straight_run() {
    let d = tmp("resume");
    let straight = d.join("straight");
    ok(&robust(&tiny(), &straight, &[]));
    let r = d.join("resumed");
    ok(&robust(&tiny(), &r, &[]));
    // cut the last line mid-way and drop two more: an interrupted run
    let j = r.join("journal.jsonl");
    let text = std::fs::read_to_string(&j).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let keep = lines.len() - 3;
    let mut cut = lines[..keep].join("\n");
    cut.push('\n');
    cut.push_str(&lines[keep][..lines[keep].len() / 2]);
    std::fs::write(&j, cut).unwrap();
    for f in FILES.iter().filter(|f| **f != "journal.jsonl") {
        std::fs::remove_file(r.join(f)).unwrap();
    }
    let o = robust(&tiny(), &r, &["--resume"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("dropped line"), "{}", String::from_utf8_lossy(&o.stderr));
    same_files(&straight, &r);
    assert_eq!(std::fs::read_to_string(&j).unwrap().lines().count(), lines.len());
    // a journal of another run (another seed) is refused
    let o = robust(&tiny(), &r, &["--resume", "--seed", "9"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("different run") && err.contains("seed 5 (this run: 9)"), "{err}");
}

/// Common random numbers: two designs (another preload, the entries listed in another order) with
/// the same seed and toleranced keys draw the same builds relative to their own nominal values.
#[test]
fn two_designs_see_the_same_builds_relative_to_their_nominal_values() {
    let d = tmp("crn");
    let a = study(
        &d,
        "a",
        "[tolerances]\npreload_n = { uniform = 0.1, relative = true }\nsleeve_shim_mm = { uniform = 0.2 }\n[robust]\ndraws = 5\n",
    );
    let b = study(
        &d,
        "b",
        "[tolerances]\nsleeve_shim_mm = { uniform = 0.2 }\npreload_n = { uniform = 0.1, relative = true }\n[robust]\ndraws = 5\n",
    );
    ok(&robust(&a, &d.join("oa"), &[]));
    ok(&robust(&b, &d.join("ob"), &["--set", "preload_n=30", "--set", "sleeve_shim_mm=3"]));
    let (ha, ra) = csv(&d.join("oa").join("draws.csv"));
    let (hb, rb) = csv(&d.join("ob").join("draws.csv"));
    assert_eq!(ha[..3], hb[..3]);
    for (x, y) in ra.iter().zip(&rb) {
        let f = |r: &[String], h: &[String], k: &str| r[col(h, k)].parse::<f64>().unwrap();
        let (pa, pb) = (f(x, &ha, "preload_n") / 27.3, f(y, &hb, "preload_n") / 30.0);
        assert!((pa - pb).abs() < 1e-12, "{pa} vs {pb}");
        let (sa, sb) = (f(x, &ha, "sleeve_shim_mm") - 2.54, f(y, &hb, "sleeve_shim_mm") - 3.0);
        assert!((sa - sb).abs() < 1e-12, "{sa} vs {sb}");
    }
}

fn merge(dirs: &[&Path], out: &Path) -> Output {
    Command::new(BIN).arg("merge").args(dirs).arg("--out").arg(out).arg("--quiet").output().unwrap()
}

fn refused(o: &Output, what: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for w in what {
        assert!(err.contains(w), "expected `{w}` in {err}");
    }
}

/// Shards 0/2 and 1/2 write only their journals; merged, they give every file of the unsharded
/// run, the same bytes (journal too, which `--resume` then accepts); a shard cut by an
/// interruption is refused until `--resume` finishes it, and a shard's journal is not resumed
/// as another shard.
#[test]
fn merged_shards_give_the_bytes_of_an_unsharded_run() {
    let d = tmp("shards");
    let straight = d.join("straight");
    ok(&robust(&tiny(), &straight, &[]));
    let (s0, s1) = (d.join("s0"), d.join("s1"));
    ok(&robust(&tiny(), &s0, &["--shard", "0/2"]));
    ok(&robust(&tiny(), &s1, &["--shard", "1/2", "--threads", "1"]));
    let names = |p: &Path| -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(p).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    assert_eq!(names(&s0), ["journal.jsonl"], "a shard writes only its journal");
    // cut shard 1's last line: the merge asks to finish it first
    let j = s1.join("journal.jsonl");
    let text = std::fs::read_to_string(&j).unwrap();
    std::fs::write(&j, &text[..text.len() - 40]).unwrap();
    let merged = d.join("merged");
    refused(&merge(&[&s0, &s1], &merged), &["was cut by an interruption", "finish that shard with --resume first"]);
    refused(&robust(&tiny(), &s1, &["--shard", "0/2", "--resume"]), &["shard 1/2 (this run: 0/2)"]);
    ok(&robust(&tiny(), &s1, &["--shard", "1/2", "--resume"]));
    assert_eq!(std::fs::read_to_string(&j).unwrap(), text, "the resumed shard's journal");
    ok(&merge(&[&s1, &s0], &merged));
    assert_eq!(names(&straight), names(&merged), "the same files");
    for f in names(&straight) {
        assert!(std::fs::read(straight.join(&f)).unwrap() == std::fs::read(merged.join(&f)).unwrap(), "{f} differs");
    }
    // the merged journal is the unsharded run's: resuming it runs nothing and keeps the bytes
    let o = Command::new(BIN).arg("robust").arg(tiny()).arg("--out").arg(&merged).arg("--resume").output().unwrap();
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("(13 in the journal)"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    same_files(&straight, &merged);
}

/// Bad `--shard` values, a missing shard, a shard given twice, shards of different studies and
/// an `--out` that is a shard are refused with exit code 2 and say why.
#[test]
fn bad_shards_and_merges_are_refused() {
    let d = tmp("bad-shards");
    for bad in ["2/2", "1/0", "a/2", "3", "0/x"] {
        let out = d.join(format!("bad-{}", bad.replace('/', "-")));
        refused(&robust(&tiny(), &out, &[&format!("--shard={bad}")]), &["--shard"]);
        assert!(!out.join("journal.jsonl").exists(), "{bad}: nothing runs");
    }
    refused(&robust(&tiny(), &d.join("bad-neg"), &["--shard=-1/2"]), &["--shard: K must be a whole number"]);
    let (a0, a1, b1) = (d.join("a0"), d.join("a1"), d.join("b1"));
    ok(&robust(&tiny(), &a0, &["--draws", "1", "--shard", "0/2"]));
    ok(&robust(&tiny(), &a1, &["--draws", "1", "--shard", "1/2"]));
    ok(&robust(&tiny(), &b1, &["--draws", "1", "--shard", "1/2", "--seed", "9"]));
    let c1 = d.join("c1");
    ok(&robust(&tiny(), &c1, &["--draws", "2", "--shard", "1/2"]));
    let out = d.join("merged");
    refused(&merge(&[&a0], &out), &["5 of 10 runs missing", "run 1 (build 0)", "shard(s) 1/2 not given"]);
    refused(&merge(&[&a0, &b1], &out), &["belongs to a different robust study", "seed 9"]);
    refused(&merge(&[&a0, &c1], &out), &["belongs to a different robust study", "draws 2"]);
    refused(&merge(&[&a0, &a1, &a0], &out), &["are both shard 0/2", "give each shard once"]);
    refused(&merge(&[&a0, &a1], &a1), &["is one of the shard folders"]);
    assert!(!out.exists(), "nothing is written");
    ok(&merge(&[&a0, &a1], &out));
    assert!(out.join("summary.md").exists());
}
