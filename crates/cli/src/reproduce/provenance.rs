//! The provenance block: version, git commit, solver and step, SHA-256 of every input file,
//! wall time per item. Written as CSV like every other table of the report.

use anyhow::Result;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::table::{Table, fixed, sig_digits};
use super::{Ctx, ItemDoc, TableRef};

/// SHA-256 of a file, lower-case hex (what `sha256sum` prints).
pub fn sha256_file(path: &Path) -> Result<(String, u64)> {
    let bytes = std::fs::read(path)?;
    let digest = Sha256::digest(&bytes);
    Ok((digest.iter().map(|b| format!("{b:02x}")).collect(), bytes.len() as u64))
}

fn git(args: &[&str], dir: &Path) -> Option<String> {
    let out = std::process::Command::new("git").args(args).current_dir(dir).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The commit of the repository holding `dir`, with "+modified" if tracked files changed.
pub fn git_commit(dir: &Path) -> String {
    match git(&["rev-parse", "HEAD"], dir) {
        Some(c) if !c.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"], dir).is_some_and(|s| !s.is_empty());
            if dirty { format!("{c}+modified") } else { c }
        }
        _ => "unknown".into(),
    }
}

/// How an input file is named in the report: by its path in this repository when it is one of
/// the repository's files (`presets/design.toml`, `data/thesis-measured.toml`), else by the path
/// it was read from (`--presets DIR`, `--measured FILE`, an `extends` target), so the name and
/// the hash beside it are always those of the file used.
pub fn display_path(p: &Path) -> String {
    let canon = |q: &Path| q.canonicalize().ok();
    let repo = canon(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
    match (canon(p), repo) {
        (Some(file), Some(repo)) if file.starts_with(&repo) => match file.strip_prefix(&repo) {
            Ok(rel) => rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/"),
            Err(_) => p.display().to_string(),
        },
        _ => p.display().to_string(),
    }
}

/// Write `provenance.csv`, `inputs.csv` and `timing.csv`; return them as report tables.
pub fn write(ctx: &Ctx, docs: &[ItemDoc], threads: usize, total_s: f64) -> Result<Vec<TableRef>> {
    let mut files: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut steps: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for d in docs {
        for f in &d.preset_files {
            files.insert(display_path(f), f.clone());
        }
        for name in &d.presets {
            let s = ctx.preset(name)?.case.settings;
            let key = format!(
                "dt = {} s, at most {} periods, steady when the period-to-period change < {}",
                sig_digits(s.time_step, 6),
                s.max_periods,
                sig_digits(s.steady_tolerance, 6)
            );
            let v = steps.entry(key).or_default();
            if !v.contains(name) {
                v.push(name.clone());
            }
        }
    }
    let mut t = Table::new(&["field", "value"]);
    t.push(vec!["softswitch version".into(), env!("CARGO_PKG_VERSION").into()]);
    t.push(vec!["git commit".into(), git_commit(&ctx.inputs.presets)]);
    t.push(vec![
        "solver".into(),
        "explicit Euler, fixed step, thesis section 2.3 (softswitch-core solver::euler)".into(),
    ]);
    for (k, names) in &steps {
        t.push(vec!["step and steady state".into(), format!("{k} ({})", names.join(", "))]);
    }
    t.push(vec!["threads".into(), threads.to_string()]);
    t.push(vec!["total wall time (s)".into(), fixed(total_s, 2)]);
    t.write_csv(&ctx.out.join("provenance.csv"))?;

    let mut h = Table::new(&["file", "bytes", "sha256"]);
    for (shown, p) in &files {
        let (hash, n) = sha256_file(p)?;
        h.push(vec![shown.clone(), n.to_string(), hash]);
    }
    let (hash, n) = sha256_file(&ctx.inputs.measured_path)?;
    h.push(vec![display_path(&ctx.inputs.measured_path), n.to_string(), hash]);
    h.write_csv(&ctx.out.join("inputs.csv"))?;

    let mut w = Table::new(&["item", "wall_time_s"]);
    for d in docs {
        w.push(vec![d.id.clone(), fixed(d.wall_s, 2)]);
    }
    w.write_csv(&ctx.out.join("timing.csv"))?;
    Ok(vec![
        TableRef { caption: "Run".into(), csv: "provenance.csv".into() },
        TableRef { caption: "Input files (SHA-256, as `sha256sum` prints it)".into(), csv: "inputs.csv".into() },
        TableRef { caption: "Wall time per item".into(), csv: "timing.csv".into() },
    ])
}
