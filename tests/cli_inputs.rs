//! Input handling end to end (issue 10, "Trustworthy results on any input"): every bad input
//! gives one line naming the file, line, key and what is allowed, exit code 2 and no panic; the
//! range checks accept their inclusive bounds; what the files and reports record is the input
//! that was used.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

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
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli_inputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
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

/// Every file under `dir` (recursively).
fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("folder readable") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[test]
fn committed_files_name_no_machine_paths() {
    // Files are named by their path in the repository and the thesis by section, table and
    // figure; an absolute path of a development machine means nothing anywhere else.
    let mut files = vec![root().join("README.md")];
    for d in ["data", "presets", "docs", "crates/core/src", "crates/cli/src", "crates/web/src"] {
        files_under(&root().join(d), &mut files);
    }
    let machine = ["/work/", "/home/", "/root/", "/Users/"];
    let mut found = Vec::new();
    for f in files.iter().filter(|f| f.extension().is_some_and(|e| e == "toml" || e == "md" || e == "rs")) {
        let text = std::fs::read_to_string(f).expect("text file");
        for (i, line) in text.lines().enumerate() {
            if machine.iter().any(|m| line.contains(m)) {
                found.push(format!("{}:{}: {line}", f.display(), i + 1));
            }
        }
    }
    assert!(found.is_empty(), "machine paths in committed files:\n{}", found.join("\n"));
}

#[test]
fn set_accepts_an_inclusive_maximum_and_refuses_just_above() {
    // 1000 um is 1e-3 m only up to rounding: the range check is exact in the key's units.
    for key in ["gap_um", "load_line_cv_cda_mm2"] {
        let at = format!("{key}=1000");
        let o = softswitch(&["simulate", "presets/design.toml", "--json", "--set", "max_periods=2", "--set", &at]);
        assert!(o.status.success(), "--set {at}: {}", stderr(&o));
        let above = format!("{key}=1000.0000000000001");
        let o = softswitch(&["simulate", "presets/design.toml", "--set", &above]);
        assert_usage_error(&o, &["--set", key, "1000.0000000000001", &format!("{key} <= 1000")]);
    }
}
