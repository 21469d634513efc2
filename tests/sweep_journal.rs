//! What a sweep folder can be trusted with: the journal checks of `--resume` and `merge` (only an
//! incomplete last line counts as an interruption; any other bad line, a line whose rows are
//! another point's, a repeated point or a point of another shard make the journal corrupt) and
//! the lock file that keeps a second `sweep` or `merge` out of a folder in use. On
//! `tests/sweep-small.toml` (7 points: line = points 0-2 with 3 circuits, map = points 3-6 with 1).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_softswitch");

fn small() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/sweep-small.toml")
}

/// A fresh, empty temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softswitch-journal-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sweep(out: &Path, extra: &[&str]) -> Output {
    Command::new(BIN).arg("sweep").arg(small()).arg("--out").arg(out).arg("--quiet").args(extra).output().unwrap()
}

fn merge(dirs: &[PathBuf], out: &Path) -> Output {
    Command::new(BIN).arg("merge").args(dirs).arg("--out").arg(out).arg("--quiet").output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "exit {:?}\nstderr:\n{}", o.status.code(), stderr(o));
}

/// Exit code 2 with a message that holds every needle.
fn refused(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr:\n{err}");
    for n in needles {
        assert!(err.contains(n), "message lacks `{n}`:\n{err}");
    }
}

/// Every file of a folder, by name.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().to_string(), std::fs::read(&p).unwrap()))
        .collect()
}

/// The finished sweep every test starts from (not modified by the tests).
fn reference() -> &'static PathBuf {
    static REF: OnceLock<PathBuf> = OnceLock::new();
    REF.get_or_init(|| {
        let d = tmp("reference");
        ok(&sweep(&d, &[]));
        d
    })
}

/// A copy of the reference folder with its journal's lines passed through `edit` (lines without
/// their newlines; `terminated` says whether the edited text ends with one) and the outputs
/// removed, ready for `--resume`.
fn edited(name: &str, terminated: bool, edit: impl FnOnce(&mut Vec<String>)) -> PathBuf {
    let d = tmp(name);
    let text = std::fs::read_to_string(reference().join("journal.jsonl")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    assert_eq!(lines.len(), 1 + 7);
    edit(&mut lines);
    let mut text = lines.join("\n");
    if terminated {
        text.push('\n');
    }
    std::fs::write(d.join("journal.jsonl"), text).unwrap();
    d
}

fn assert_same_outputs(d: &Path) {
    let (a, b) = (files(reference()), files(d));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(bytes == &b[name], "{name} differs from the uninterrupted run");
    }
}

#[test]
fn an_incomplete_last_line_is_an_interruption_and_its_point_runs_again() {
    let d = edited("cut-last", false, |l| {
        let half = l[7].len() / 2;
        l[7].truncate(half);
    });
    let o = sweep(&d, &["--resume"]);
    ok(&o);
    assert!(stderr(&o).contains("dropped line 8 of"), "{}", stderr(&o));
    assert!(stderr(&o).contains("cut by an interruption"), "{}", stderr(&o));
    assert_same_outputs(&d);
}

#[test]
fn a_line_whose_rows_are_another_points_is_refused() {
    // line 5 (point 3) replaced by point 4's rows under the number 3: before the check, resume
    // accepted it and the outputs held point 4 twice and no point 3
    let d = edited("renumbered", true, |l| {
        assert!(l[4].starts_with("{\"point\":3,") && l[5].starts_with("{\"point\":4,"));
        l[4] = l[5].replacen("{\"point\":4,", "{\"point\":3,", 1);
    });
    let before = files(&d);
    let o = sweep(&d, &["--resume"]);
    refused(&o, &["journal.jsonl:5", "corrupt sweep journal", "point 3", "row is point 4"]);
    assert_eq!(files(&d), before, "the folder was touched");
    // a line with too few rows for its point (one circuit of three)
    let d = edited("short", true, |l| {
        let v: serde_json::Value = serde_json::from_str(&l[2]).unwrap();
        let one = serde_json::json!({ "point": 1, "rows": [v["rows"][0]] });
        l[2] = one.to_string();
    });
    refused(&sweep(&d, &["--resume"]), &["journal.jsonl:3", "point 1 has 1 row(s)", "3 circuit(s)"]);
    // a point outside the sweep
    let d = edited("outside", true, |l| {
        l[7] = l[7].replacen("{\"point\":6,", "{\"point\":60,", 1);
    });
    refused(&sweep(&d, &["--resume"]), &["journal.jsonl:8", "point 60 is not in this sweep"]);
}

#[test]
fn garbage_before_the_last_line_is_a_corrupt_journal() {
    // before the check, each of these was reported as "cut by an interruption" and dropped
    for (name, line) in [("garbage", "garbage".to_string()), ("half", String::from("{\"point\":2,\"rows\":[[\"li"))] {
        let d = edited(name, true, |l| l[3] = line.clone());
        let before = files(&d);
        let o = sweep(&d, &["--resume"]);
        refused(&o, &["journal.jsonl:4", "corrupt sweep journal", "not a point record", "delete that line"]);
        assert!(!stderr(&o).contains("cut by an interruption"), "{}", stderr(&o));
        assert_eq!(files(&d), before, "the folder was touched");
    }
    // a complete (newline-terminated) last line is not a cut line either
    let d = edited("garbage-last", true, |l| l[7] = "garbage".into());
    refused(&sweep(&d, &["--resume"]), &["journal.jsonl:8", "not a point record"]);
}

#[test]
fn a_repeated_point_is_refused() {
    let d = edited("twice", true, |l| {
        let again = l[2].clone();
        l.insert(5, again);
    });
    refused(&sweep(&d, &["--resume"]), &["journal.jsonl:6", "point 1 is already on line 3"]);
}

#[test]
fn a_point_of_another_shard_is_refused() {
    let d = tmp("shard");
    ok(&sweep(&d, &["--shard", "0/3"]));
    // shard 0/3 holds points 0, 3, 6; add point 1 of the whole run
    let whole = std::fs::read_to_string(reference().join("journal.jsonl")).unwrap();
    let point1 = whole.lines().nth(2).unwrap();
    let mine = std::fs::read_to_string(d.join("journal.jsonl")).unwrap();
    std::fs::write(d.join("journal.jsonl"), format!("{mine}{point1}\n")).unwrap();
    refused(&sweep(&d, &["--shard", "0/3", "--resume"]), &["journal.jsonl:5", "point 1 does not belong to shard 0/3"]);
    // merge reads the journals with the same checks
    refused(&merge(std::slice::from_ref(&d), &d.join("merged")), &["merge:", "journal.jsonl:5", "shard 0/3"]);
    assert!(!d.join("merged").exists());
}

#[test]
fn merge_refuses_corrupt_interrupted_and_conflicting_shards() {
    let base = tmp("merge");
    let shards: Vec<PathBuf> = (0..2).map(|k| base.join(format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        ok(&sweep(d, &["--shard", &format!("{k}/2")]));
    }
    let journal = |d: &Path| std::fs::read_to_string(d.join("journal.jsonl")).unwrap();
    let original = journal(&shards[1]);
    let lines: Vec<&str> = original.lines().collect();
    // a garbage line in the middle of shard 1
    let mut bad = lines.clone();
    bad[2] = "garbage";
    std::fs::write(shards[1].join("journal.jsonl"), bad.join("\n") + "\n").unwrap();
    refused(&merge(&shards, &base.join("m1")), &["merge:", "s1", "journal.jsonl:3", "corrupt sweep journal"]);
    // an interrupted shard 1: its last line cut
    let cut = &original[..original.len() - 20];
    std::fs::write(shards[1].join("journal.jsonl"), cut).unwrap();
    refused(&merge(&shards, &base.join("m2")), &["merge:", "cut by an interruption", "--resume"]);
    std::fs::write(shards[1].join("journal.jsonl"), &original).unwrap();
    // a point in two folders with different results: a copy of shard 1 with its rows marked
    let other = base.join("other");
    std::fs::create_dir_all(&other).unwrap();
    // (the error cell of each row's first circuit; a status that is no status is corruption)
    let marked: Vec<String> = lines.iter().skip(1).map(|l| l.replacen("\"ok\",\"\"", "\"ok\",\"other\"", 1)).collect();
    assert_ne!(marked.join("\n"), lines[1..].join("\n"));
    std::fs::write(other.join("journal.jsonl"), format!("{}\n{}\n", lines[0], marked.join("\n"))).unwrap();
    refused(&merge(&[shards[0].clone(), shards[1].clone(), other], &base.join("m3")), &["with different results"]);
    // the same folder twice is harmless
    ok(&merge(&[shards[0].clone(), shards[1].clone(), shards[1].clone()], &base.join("m4")));
    assert_same_outputs(&base.join("m4"));
}

// --- the lock file ---

#[cfg(target_os = "linux")]
mod lock {
    use super::*;

    fn host() -> String {
        std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap().trim().to_string()
    }

    /// Write the lock a running `softswitch sweep` with this pid on this host would hold.
    fn hold(dir: &Path, pid: u32, host: &str) {
        let owner = serde_json::json!({ "pid": pid, "host": host, "command": "sweep" });
        std::fs::write(dir.join("sweep.lock"), format!("{owner}\n")).unwrap();
    }

    #[test]
    fn a_second_sweep_or_merge_refuses_a_folder_in_use() {
        // the folder of a finished sweep, locked by a live process (this test)
        let d = tmp("locked");
        for (name, bytes) in files(reference()) {
            std::fs::write(d.join(name), bytes).unwrap();
        }
        let me = std::process::id();
        hold(&d, me, &host());
        let before = files(&d);
        for extra in [&[][..], &["--resume"], &["--shard", "1/2"], &["--check-reference", "--only", "map"]] {
            let o = sweep(&d, extra);
            refused(&o, &["is in use by `softswitch sweep`", &format!("pid {me} on {}", host()), "sweep.lock"]);
            assert_eq!(files(&d), before, "{extra:?}: the folder was touched");
        }
        let o = merge(&[reference().clone()], &d);
        refused(&o, &["is in use by `softswitch sweep`", "sweep.lock"]);
        assert_eq!(files(&d), before, "merge: the folder was touched");
        // a lock of another host cannot be checked: refused, with the file to delete
        hold(&d, 1, "elsewhere.invalid");
        let o = sweep(&d, &["--resume"]);
        refused(&o, &["locked by `softswitch sweep` (pid 1 on elsewhere.invalid)", "delete", "sweep.lock"]);
    }

    #[test]
    fn a_stale_lock_is_taken_over_and_every_run_removes_its_lock() {
        // a pid that has ended: a child that ran and was waited for
        let mut child = Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let d = tmp("stale");
        hold(&d, dead, &host());
        let o = sweep(&d, &[]);
        ok(&o);
        assert!(
            stderr(&o).contains(&format!("taking over the lock of `softswitch sweep` (pid {dead} on")),
            "{}",
            stderr(&o)
        );
        assert_same_outputs(&d); // the lock is gone
        // an error (a journal of another sweep) removes the lock too
        let o = sweep(&d, &["--resume", "--only", "map"]);
        refused(&o, &["different sweep"]);
        assert!(!d.join("sweep.lock").exists());
        // and a merge
        ok(&merge(std::slice::from_ref(&d), &d.join("merged")));
        assert!(!d.join("merged").join("sweep.lock").exists());
    }

    #[test]
    fn ctrl_c_removes_the_lock() {
        use std::os::unix::process::ExitStatusExt;
        let d = tmp("sigint");
        // Euler with one thread: a few seconds, long enough to be interrupted
        let mut child = Command::new(BIN)
            .arg("sweep")
            .arg(small())
            .arg("--out")
            .arg(&d)
            .args(["--quiet", "--threads", "1", "--solver", "euler"])
            .spawn()
            .unwrap();
        let lock = d.join("sweep.lock");
        let owner = loop {
            if let Ok(t) = std::fs::read_to_string(&lock) {
                if t.ends_with('\n') {
                    break t;
                }
            }
            assert!(child.try_wait().unwrap().is_none(), "the sweep ended before it could be interrupted");
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        let owner: serde_json::Value = serde_json::from_str(&owner).unwrap();
        assert_eq!(owner["pid"], child.id());
        assert_eq!(owner["host"], host());
        let k = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
        assert!(k.success());
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(2), "ended by SIGINT as without the handler: {status:?}");
        assert!(!lock.exists(), "the lock survived Ctrl-C");
        // and the interrupted sweep resumes
        ok(&sweep(&d, &["--resume", "--solver", "euler"]));
    }
}
