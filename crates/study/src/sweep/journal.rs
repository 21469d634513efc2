//! The journal `journal.jsonl`: the plan on its first line, then one line per finished point,
//! appended and flushed as points finish, so an interrupted sweep keeps every finished point.
//!
//! Cells are stored as the exact text written to `points.csv`, so results read back from a
//! journal (`--resume`, `merge`) give the same bytes as results just computed.

use super::spec::Plan;
use crate::StudyError;
use crate::UsageError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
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
    /// Points it holds.
    pub records: Records,
    /// Line number (1-based) of a last line that was cut by an interruption and dropped.
    pub cut: Option<usize>,
}

/// Read a journal and check every line against its plan.
///
/// Only the last line may be incomplete: a kill while a point is appended leaves a line without
/// its newline, which is dropped (`cut`; that point runs again). Any other line that does not
/// parse, or that is not one point of this plan (and shard) whose rows are that point's, one per
/// circuit, or that repeats a point, makes the journal corrupt: a usage error (exit code 2)
/// naming the file and the line.
pub fn read(dir: &Path) -> Result<Loaded, StudyError> {
    let p = path(dir);
    let bytes = std::fs::read(&p).map_err(|e| anyhow::anyhow!("cannot open {}: {e}", p.display()))?;
    let mut lines: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
    // text that ends with a newline splits into an empty last piece; anything else there is a
    // line the writer did not finish
    let unterminated = lines.last().is_some_and(|l| !l.is_empty());
    if !unterminated {
        lines.pop();
    }
    let corrupt = |line: usize, reason: String| {
        anyhow::Error::new(UsageError(format!(
            "{}:{line}: corrupt sweep journal: {reason}. Only an incomplete last line is taken for an \
             interruption; delete that line to run its point again, or the journal to run everything again",
            p.display()
        )))
    };
    let Some(first) = lines.first() else {
        return Err(corrupt(1, "the file is empty".into()).into());
    };
    let header_line = String::from_utf8_lossy(first).into_owned();
    let header: Header = serde_json::from_str(&header_line).map_err(|e| {
        let v: Option<serde_json::Value> = serde_json::from_str(&header_line).ok();
        if v.as_ref().is_some_and(|v| v.get("spec").is_some() && v.get("method").is_some()) {
            anyhow::Error::new(UsageError(format!(
                "{}:1: this is an optimize journal (written by `softswitch optimize`), not a sweep journal; \
                 expected the journal of a sweep: choose another --out (or resume it with `softswitch optimize`)",
                p.display()
            )))
        } else {
            corrupt(1, format!("the first line is not a sweep journal header ({e})"))
        }
    })?;
    let mut records = Records::new();
    let mut line_of: BTreeMap<usize, usize> = BTreeMap::new();
    let mut cut = None;
    let last = lines.len() - 1;
    for (i, raw) in lines.iter().enumerate().skip(1) {
        let n = i + 1;
        if raw.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let parsed = std::str::from_utf8(raw)
            .map_err(|e| e.to_string())
            .and_then(|t| serde_json::from_str::<Record>(t).map_err(|e| e.to_string()));
        let r = match parsed {
            Ok(r) => r,
            Err(_) if i == last && unterminated => {
                cut = Some(n);
                continue;
            }
            Err(e) => return Err(corrupt(n, format!("not a point record ({e})")).into()),
        };
        check(&header, &r).map_err(|reason| corrupt(n, reason))?;
        if let Some(m) = line_of.insert(r.point, n) {
            return Err(corrupt(n, format!("point {} is already on line {m}", r.point)).into());
        }
        records.insert(r.point, r.rows);
    }
    Ok(Loaded { header, header_line, records, cut })
}

/// Why a record is not one point of the plan: its number, shard, row count, row widths, and the
/// sweep, point and circuit written in each row.
fn check(header: &Header, r: &Record) -> Result<(), String> {
    let plan = &header.plan;
    let p = r.point;
    let Some((sweep, _)) = plan.locate(p) else {
        return Err(format!("point {p} is not in this sweep (it has {} points, from 0)", plan.total_points));
    };
    if let Some((k, n)) = header.shard {
        if p % n != k {
            return Err(format!("point {p} does not belong to shard {k}/{n}"));
        }
    }
    if r.rows.len() != sweep.circuits.len() {
        return Err(format!(
            "point {p} has {} row(s), but sweep `{}` compares {} circuit(s)",
            r.rows.len(),
            sweep.name,
            sweep.circuits.len()
        ));
    }
    let width = plan.columns.len();
    let col = |name: &str| plan.columns.iter().position(|c| c == name);
    let point_text = p.to_string();
    for (row, kind) in r.rows.iter().zip(&sweep.circuits) {
        if row.len() != width {
            return Err(format!("a row of point {p} has {} cells, the sweep has {width} columns", row.len()));
        }
        let cell = |name: &str| col(name).map_or("", |i| row[i].as_str());
        if cell("sweep") != sweep.name || cell("point") != point_text || cell("circuit") != kind.name() {
            return Err(format!(
                "the line is point {p} (sweep `{}`, circuit `{}`), but its row is point {} of sweep `{}`, circuit `{}`",
                sweep.name,
                kind.name(),
                cell("point"),
                cell("sweep"),
                cell("circuit")
            ));
        }
        let status = cell("status");
        if super::exec::Status::from_name(status).is_none() {
            return Err(format!(
                "a row of point {p} (circuit `{}`) has status `{status}`: allowed ok, invalid, failed",
                kind.name()
            ));
        }
    }
    Ok(())
}

/// A journal open for appending.
pub struct Writer {
    file: File,
}

impl Writer {
    /// Start a journal at `dir` with `header_line` and the records already known (resume).
    pub fn create(dir: &Path, header_line: &str, records: &Records) -> Result<Self, StudyError> {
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
pub fn write_sorted(dir: &Path, header_line: &str, records: &Records) -> Result<(), StudyError> {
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
