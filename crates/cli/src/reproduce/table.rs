//! Small string tables: written to CSV by the items, read back by the report.
//!
//! The report never formats a number itself: every table it shows is the CSV file an item wrote,
//! read back cell by cell, so the report and the CSV cannot disagree.

use anyhow::{Context, Result};
use std::path::Path;

/// A table of already formatted cells with a header row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names (with units).
    pub header: Vec<String>,
    /// Rows of cells, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these column names.
    pub fn new(header: &[&str]) -> Self {
        Table { header: header.iter().map(|s| s.to_string()).collect(), rows: Vec::new() }
    }

    /// Append a row (cells already formatted).
    pub fn push(&mut self, row: Vec<String>) {
        debug_assert_eq!(row.len(), self.header.len(), "row length must match the header");
        self.rows.push(row);
    }

    /// Write the table as CSV.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut w = csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
        w.write_record(&self.header)?;
        for r in &self.rows {
            w.write_record(r)?;
        }
        w.flush()?;
        Ok(())
    }

    /// Read a CSV file written by [`Table::write_csv`].
    pub fn read_csv(path: &Path) -> Result<Self> {
        let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
        let header = r.headers()?.iter().map(String::from).collect();
        let mut rows = Vec::new();
        for rec in r.records() {
            rows.push(rec?.iter().map(String::from).collect());
        }
        Ok(Table { header, rows })
    }
}

/// Write numeric columns (a trace) as CSV, each value with `sig` significant digits.
pub fn write_numeric_csv(path: &Path, header: &[&str], rows: &[Vec<f64>], sig: usize) -> Result<()> {
    let mut w = csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(header)?;
    for r in rows {
        w.write_record(r.iter().map(|v| sig_digits(*v, sig)))?;
    }
    w.flush()?;
    Ok(())
}

/// `v` with `sig` significant digits in plain decimal notation (no exponent), "0" for zero.
pub fn sig_digits(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i64;
    let decimals = (sig as i64 - 1 - mag).clamp(0, 15) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" { "0".into() } else { t.to_string() }
    } else {
        s
    }
}

/// `v` with a fixed number of decimals.
pub fn fixed(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

/// An optional value with fixed decimals, or "-" when absent.
pub fn fixed_opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| fixed(x, decimals))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig_digits(0.0, 6), "0");
        assert_eq!(sig_digits(1.234_567_89, 4), "1.235");
        assert_eq!(sig_digits(123_456.7, 4), "123457");
        assert_eq!(sig_digits(0.000_123_456, 3), "0.000123");
        assert_eq!(sig_digits(-2.5, 6), "-2.5");
    }

    #[test]
    fn csv_round_trip() {
        let dir = std::env::temp_dir().join(format!("softswitch-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.csv");
        let mut t = Table::new(&["a", "b, with comma"]);
        t.push(vec!["1.5".into(), "x \"quoted\"".into()]);
        t.write_csv(&p).unwrap();
        assert_eq!(Table::read_csv(&p).unwrap(), t);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
