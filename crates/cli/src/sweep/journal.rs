//! The journal `journal.jsonl`: the plan on its first line, then one line per finished point,
//! appended and flushed as points finish, so an interrupted sweep keeps every finished point.
//!
//! Cells are stored as the exact text written to `points.csv`, so results read back from a
//! journal (`--resume`, `merge`) give the same bytes as results just computed.

use super::spec::Plan;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// File name of the journal inside an output folder.
pub const JOURNAL: &str = "journal.jsonl";

/// First line of a journal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The plan the points belong to.
    pub plan: Plan,
    /// `(K, N)` for a shard, `None` for a whole sweep.
    pub shard: Option<(usize, usize)>,
}

/// One finished point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Global point index.
    pub point: usize,
    /// One row per circuit, cells in `plan.columns` order.
    pub rows: Vec<Vec<String>>,
}

/// Finished points by index.
pub type Records = BTreeMap<usize, Vec<Vec<String>>>;

/// Path of the journal in `dir`.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(JOURNAL)
}

/// What a journal holds.
pub struct Loaded {
    /// Its header.
    pub header: Header,
    /// The exact text of the header line.
    pub header_line: String,
    /// Points it holds (valid lines only).
    pub records: Records,
    /// Lines that could not be read (e.g. cut by a kill).
    pub skipped: usize,
}

/// Read a journal; lines that do not parse or do not fit the plan are skipped and counted.
pub fn read(dir: &Path) -> anyhow::Result<Loaded> {
    let p = path(dir);
    let f = File::open(&p).map_err(|e| anyhow::anyhow!("cannot open {}: {e}", p.display()))?;
    let mut lines = BufReader::new(f).lines();
    let header_line = match lines.next() {
        Some(l) => l?,
        None => anyhow::bail!("{} is empty", p.display()),
    };
    let header: Header = serde_json::from_str(&header_line)
        .map_err(|e| anyhow::anyhow!("{}: first line is not a sweep journal header: {e}", p.display()))?;
    let width = header.plan.columns.len();
    let mut records = Records::new();
    let mut skipped = 0;
    for line in lines {
        let Ok(line) = line else {
            skipped += 1;
            continue;
        };
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Record>(&line) {
            Ok(r) if fits(&header.plan, &r, width) => {
                records.insert(r.point, r.rows);
            }
            _ => skipped += 1,
        }
    }
    Ok(Loaded { header, header_line, records, skipped })
}

fn fits(plan: &Plan, r: &Record, width: usize) -> bool {
    plan.locate(r.point).is_some_and(|(s, _)| r.rows.len() == s.circuits.len())
        && r.rows.iter().all(|row| row.len() == width)
}

/// A journal open for appending.
pub struct Writer {
    file: File,
}

impl Writer {
    /// Start a journal at `dir` with `header_line` and the records already known (resume).
    pub fn create(dir: &Path, header_line: &str, records: &Records) -> anyhow::Result<Self> {
        write_sorted(dir, header_line, records)?;
        let p = path(dir);
        let file = OpenOptions::new()
            .append(true)
            .open(&p)
            .map_err(|e| anyhow::anyhow!("cannot open {}: {e}", p.display()))?;
        Ok(Writer { file })
    }

    /// Append one point and flush it to the file.
    pub fn append(&mut self, point: usize, rows: &[Vec<String>]) -> std::io::Result<()> {
        let line = record_line(point, rows);
        self.file.write_all(line.as_bytes())?;
        self.file.flush()
    }
}

fn record_line(point: usize, rows: &[Vec<String>]) -> String {
    let mut s = serde_json::to_string(&Record { point, rows: rows.to_vec() }).unwrap_or_default();
    s.push('\n');
    s
}

/// Write a whole journal, points in index order (atomically: temporary file, then rename).
pub fn write_sorted(dir: &Path, header_line: &str, records: &Records) -> anyhow::Result<()> {
    let p = path(dir);
    let tmp = dir.join(format!("{JOURNAL}.tmp"));
    let mut text = String::with_capacity(64 * 1024);
    text.push_str(header_line);
    text.push('\n');
    for (point, rows) in records {
        text.push_str(&record_line(*point, rows));
    }
    std::fs::write(&tmp, text).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &p).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", p.display()))?;
    Ok(())
}
