//! The `[calibrate]` table of a calibration file (docs/calibrate.md).
//!
//! ```toml
//! [calibrate]
//! data = "../../data/thesis-measured.toml"  # measured scalars, relative to this file
//! presets = ".."                           # folder of the case presets the data names
//! protocol = "flow-duty"                   # or "command-duty" (thesis section 4.1)
//! efficiency_sigma_pct = 1.0               # sigma of an efficiency residual, points
//! spike_sigma_mpa = 0.0                    # 0: spikes are reported, not fitted
//! set = { solver = "adaptive" }            # applied to every case first (option keys too)
//!
//! [[calibrate.parameter]]
//! key = "discharge_coefficient"
//! min = 0.5
//! max = 0.8
//! source = "thesis section 4.2: Cd of sharp-edged orifices"
//!
//! [[calibrate.series]]                     # a rig's time series, optional
//! file = "rig-baseline.csv"                # columns time_s and any of SIGNALS
//! case = "baseline"
//! sigma = { switch_pressure_mpa = 0.2, piston_position_mm = 0.05 }
//! ```
//!
//! Errors name the file, line and key ([`PresetError`]) and stop before anything runs.

use crate::measured::Measured;
use crate::tables::{line_of, number};
use softswitch_core::Case;
use softswitch_core::keys::spec;
use softswitch_core::params::{Group, Kind, ParamSpec};
use softswitch_core::preset::PresetError;
use std::path::{Path, PathBuf};

/// How a case is run against its measurements (thesis section 4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// At the command duty of the case's preset (Table 4.2's settings).
    CommandDuty,
    /// At the command duty re-solved so that the model delivers the measured flow duty
    /// (section 4.1's own protocol; a case without a measured flow duty runs at its command duty).
    FlowDuty,
}

impl Protocol {
    /// The protocol of a name as the file writes it.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "flow-duty" => Some(Protocol::FlowDuty),
            "command-duty" => Some(Protocol::CommandDuty),
            _ => None,
        }
    }

    /// The name in the file.
    pub fn name(&self) -> &'static str {
        match self {
            Protocol::CommandDuty => "command-duty",
            Protocol::FlowDuty => "flow-duty",
        }
    }
}

/// A simulated signal a time series may hold: (CSV column, unit scale to SI).
pub const SIGNALS: [(&str, f64); 4] = [
    ("switch_pressure_mpa", 1e6),
    ("piston_position_mm", 1e-3),
    ("pump_flow_lpm", 1e-3 / 60.0),
    ("load_flow_lpm", 1e-3 / 60.0),
];

/// One fitted parameter: a real-valued circuit key, one value for every case.
#[derive(Clone, Debug)]
pub struct Parameter {
    /// Preset key.
    pub key: String,
    /// Its spec.
    pub spec: &'static ParamSpec,
    /// Lower bound, key units.
    pub min: f64,
    /// Upper bound, key units.
    pub max: f64,
    /// Starting value, key units (default: the cases' value, clamped into the bounds).
    pub start: f64,
    /// Where the bounds come from.
    pub source: String,
}

impl Parameter {
    /// The key's value in key units for a fraction `u` of the bounds (0: `min`, 1: `max`).
    pub fn value(&self, u: f64) -> f64 {
        self.min + u.clamp(0.0, 1.0) * (self.max - self.min)
    }

    /// The fraction of the bounds of a value in key units.
    pub fn fraction(&self, v: f64) -> f64 {
        (v - self.min) / (self.max - self.min)
    }
}

/// One measured case: its preset and what was measured on it.
#[derive(Clone, Debug)]
pub struct CaseData {
    /// Case name (a preset file stem).
    pub name: String,
    /// The case as loaded, with the file's `set` applied.
    pub case: Case,
    /// Measured efficiency (Table 4.5), %.
    pub efficiency_pct: Option<f64>,
    /// Measured pressure spike (Table 4.3), MPa.
    pub spike_mpa: Option<f64>,
    /// Measured flow duty (Tables 4.1, 4.2), fraction.
    pub flow_duty: Option<f64>,
    /// Table 4.3's row of the case (its operation as the thesis reads it), if any.
    pub thesis_row: Option<String>,
}

/// A measured time series of one case over one period.
#[derive(Clone, Debug)]
pub struct Series {
    /// The CSV file.
    pub file: PathBuf,
    /// Index of its case in [`CalibrateSpec::cases`].
    pub case: usize,
    /// Sample times within the period, s (from the period's start, as the model's phase).
    pub phase_s: Vec<f64>,
    /// Per fitted column: (index into [`SIGNALS`], sigma in the column's units, values in SI).
    pub columns: Vec<(usize, f64, Vec<f64>)>,
}

/// A calibration.
#[derive(Clone, Debug)]
pub struct CalibrateSpec {
    /// The file's path.
    pub file: PathBuf,
    /// The measured scalars' file.
    pub data: PathBuf,
    /// The cases, in the data file's order of efficiencies (then spikes).
    pub cases: Vec<CaseData>,
    /// The protocol.
    pub protocol: Protocol,
    /// Sigma of an efficiency residual, points (0: not fitted).
    pub efficiency_sigma_pct: f64,
    /// Sigma of a spike residual, MPa (0: not fitted, still reported).
    pub spike_sigma_mpa: f64,
    /// The fitted parameters.
    pub parameters: Vec<Parameter>,
    /// The time series.
    pub series: Vec<Series>,
    /// The case written as `calibrated.toml`.
    pub reference: usize,
    /// Cap on model evaluations of one fit (each runs every case).
    pub max_evaluations: usize,
    /// The `set` assignments applied to every case, as written.
    pub set: Vec<String>,
    /// The file's text (recorded in the journal and the summary).
    pub text: String,
}

/// Default cap on the evaluations of one fit.
pub const DEFAULT_MAX_EVALUATIONS: usize = 60;

fn err(file: &str, text: &str, needle: &str, key: &str, message: String) -> PresetError {
    PresetError {
        file: file.to_string(),
        line: line_of(text, "calibrate", needle),
        key: Some(key.to_string()),
        message,
    }
}

/// Line (1-based) of `needle = ..` in the `[[calibrate.<array>]]` entry that names `anchor` (its
/// `key` or `file`), or of the anchor when the needle is not in that entry.
fn entry_line(text: &str, array: &str, anchor: &str, needle: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let header = format!("[[calibrate.{array}]]");
    let quoted = format!("\"{anchor}\"");
    let mut start = None;
    for (i, l) in lines.iter().enumerate() {
        if l.trim_start().starts_with(&header) {
            start = Some(i);
        } else if let Some(s) = start {
            if l.contains(&quoted) {
                let end = (i + 1..lines.len()).find(|&j| lines[j].trim_start().starts_with('[')).unwrap_or(lines.len());
                let found = (s + 1..end).find(|&j| {
                    let t = lines[j].trim_start();
                    t.strip_prefix(needle).is_some_and(|r| r.trim_start().starts_with('='))
                });
                return Some(found.unwrap_or(i) + 1);
            }
        }
    }
    None
}

/// An error in the `[[calibrate.<array>]]` entry that names `anchor`, at the line of `needle`.
fn entry_err(file: &str, text: &str, array: &str, anchor: &str, needle: &str, message: String) -> PresetError {
    PresetError {
        file: file.to_string(),
        line: entry_line(text, array, anchor, needle).or_else(|| line_of(text, "calibrate", "")),
        key: Some(needle.to_string()),
        message,
    }
}

/// Read a calibration file.
pub fn load(path: &Path) -> Result<CalibrateSpec, PresetError> {
    load_with(path, &[])
}

/// Read a calibration file, with `extra` assignments (`KEY=VALUE`, the command line's `--set`)
/// applied to every case after the file's own `set`.
pub fn load_with(path: &Path, extra: &[String]) -> Result<CalibrateSpec, PresetError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| PresetError {
        file: file.clone(),
        line: None,
        key: None,
        message: format!("cannot read: {e}"),
    })?;
    parse_with(path, &text, extra)
}

/// Parse the text `text` of the calibration file `path` (relative paths in it are read from the
/// file's folder).
pub fn parse(path: &Path, text: &str) -> Result<CalibrateSpec, PresetError> {
    parse_with(path, text, &[])
}

/// [`parse`] with `extra` assignments applied to every case after the file's `set`.
pub fn parse_with(path: &Path, text: &str, extra: &[String]) -> Result<CalibrateSpec, PresetError> {
    let file = path.display().to_string();
    let whole = softswitch_core::preset::parse_table(&file, text)?;
    let here = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let e = |needle: &str, key: &str, message: String| err(&file, text, needle, key, message);
    let table = whole
        .get("calibrate")
        .and_then(|v| v.as_table())
        .ok_or_else(|| e("", "calibrate", "no [calibrate] table: see docs/calibrate.md".into()))?;
    const KNOWN: [&str; 11] = [
        "data",
        "presets",
        "protocol",
        "cases",
        "reference",
        "efficiency_sigma_pct",
        "spike_sigma_mpa",
        "max_evaluations",
        "set",
        "parameter",
        "series",
    ];
    if let Some(k) = table.keys().find(|k| !KNOWN.contains(&k.as_str())) {
        return Err(e(k, k, format!("unknown key in [calibrate]: the keys are {}", KNOWN.join(", "))));
    }
    let string = |key: &str| -> Result<Option<String>, PresetError> {
        match table.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(_) => Err(e(key, key, format!("`{key}` must be a string"))),
        }
    };
    let data = here
        .join(string("data")?.ok_or_else(|| e("", "data", "`data` is missing: the measured scalars' file".into()))?);
    let measured = Measured::load(&data).map_err(|x| e("data", "data", format!("{x:#}")))?;
    let presets = here.join(string("presets")?.unwrap_or_else(|| ".".into()));
    let protocol = match string("protocol")?.as_deref() {
        None | Some("flow-duty") => Protocol::FlowDuty,
        Some("command-duty") => Protocol::CommandDuty,
        Some(p) => {
            return Err(e(
                "protocol",
                "protocol",
                format!("protocol \"{p}\": allowed are \"flow-duty\", \"command-duty\""),
            ));
        }
    };
    let positive = |key: &str, default: f64| -> Result<f64, PresetError> {
        match table.get(key) {
            None => Ok(default),
            Some(v) => match number(v) {
                Some(x) if x.is_finite() && x >= 0.0 => Ok(x),
                _ => Err(e(key, key, format!("`{key}` must be a number >= 0"))),
            },
        }
    };
    let efficiency_sigma_pct = positive("efficiency_sigma_pct", 1.0)?;
    let spike_sigma_mpa = positive("spike_sigma_mpa", 0.0)?;
    let max_evaluations = match table.get("max_evaluations") {
        None => DEFAULT_MAX_EVALUATIONS,
        Some(toml::Value::Integer(n)) if (1..=10_000).contains(n) => *n as usize,
        Some(_) => return Err(e("max_evaluations", "max_evaluations", "`max_evaluations` must be 1-10000".into())),
    };
    let mut set: Vec<String> = match table.get("set") {
        None => Vec::new(),
        Some(toml::Value::Table(t)) => t.iter().map(|(k, v)| format!("{k}={v}")).collect(),
        Some(_) => return Err(e("set", "set", "`set` must be a table of preset keys".into())),
    };

    // the cases: named, or every case with a measured efficiency (then every case with a spike)
    let named: Option<Vec<String>> = match table.get("cases") {
        None => None,
        Some(toml::Value::Array(a)) => {
            let mut v = Vec::new();
            for x in a {
                match x.as_str() {
                    Some(s) if !v.iter().any(|y: &String| y == s) => v.push(s.to_string()),
                    Some(s) => return Err(e("cases", "cases", format!("case \"{s}\" is listed twice"))),
                    None => return Err(e("cases", "cases", "`cases` must be a list of preset names".into())),
                }
            }
            Some(v)
        }
        Some(_) => return Err(e("cases", "cases", "`cases` must be a list of preset names".into())),
    };
    let names = named.unwrap_or_else(|| {
        let mut v: Vec<String> = measured.efficiency.iter().map(|x| x.case.clone()).collect();
        if spike_sigma_mpa > 0.0 {
            for s in &measured.pressure_spike {
                if !v.contains(&s.case) {
                    v.push(s.case.clone());
                }
            }
        }
        v
    });
    if names.is_empty() {
        return Err(e("data", "data", format!("{} holds no measured efficiency", data.display())));
    }
    let mut cases = Vec::new();
    for n in &names {
        softswitch_core::preset::check_name(n).map_err(|m| e(n, "cases", m))?;
        let p = presets.join(format!("{n}.toml"));
        let preset =
            softswitch_core::preset::load(&p).map_err(|x| e("presets", "presets", format!("case {n}: {x}")))?;
        let mut case = preset.case_preferring(softswitch_core::params::Solver::Adaptive);
        softswitch_core::preset::apply_overrides(&mut case, &set).map_err(|x| e("set", "set", x.message))?;
        softswitch_core::preset::apply_overrides(&mut case, extra)?;
        let efficiency_pct = measured.efficiency(n).map(|x| x.value_pct);
        let spike_mpa = measured.spike(n).map(|x| x.value_mpa);
        if efficiency_pct.is_none() && spike_mpa.is_none() {
            return Err(e(n, "cases", format!("case {n} has no measurement in {}", data.display())));
        }
        cases.push(CaseData {
            name: n.clone(),
            case,
            efficiency_pct,
            spike_mpa,
            flow_duty: measured.flow_duty(n).map(|x| x.value_pct / 100.0),
            thesis_row: measured.spike(n).map(|x| x.thesis_row.clone()),
        });
    }
    let reference = match string("reference")? {
        None => cases.iter().position(|c| c.name == "baseline").unwrap_or(0),
        Some(r) => cases
            .iter()
            .position(|c| c.name == r)
            .ok_or_else(|| e("reference", "reference", format!("reference \"{r}\" is not one of the cases")))?,
    };
    // the command line's assignments are part of what the calibration ran (summary, journal)
    set.extend(extra.iter().cloned());
    let parameters = parse_parameters(&file, text, table, &cases)?;
    let series = parse_series(&file, text, table, &here, &cases)?;
    Ok(CalibrateSpec {
        file: path.to_path_buf(),
        data,
        cases,
        protocol,
        efficiency_sigma_pct,
        spike_sigma_mpa,
        parameters,
        series,
        reference,
        max_evaluations,
        set,
        text: text.to_string(),
    })
}

fn parse_parameters(
    file: &str,
    text: &str,
    table: &toml::Table,
    cases: &[CaseData],
) -> Result<Vec<Parameter>, PresetError> {
    // `e(anchor, needle, message)`: in the entry naming `anchor`, at its `needle = ..` line
    let e = |anchor: &str, needle: &str, message: String| entry_err(file, text, "parameter", anchor, needle, message);
    let list = match table.get("parameter") {
        Some(toml::Value::Array(a)) if !a.is_empty() => a,
        _ => return Err(e("", "parameter", "no [[calibrate.parameter]] entry: name the keys to fit".into())),
    };
    let mut out: Vec<Parameter> = Vec::new();
    for entry in list {
        let t = entry.as_table().ok_or_else(|| e("parameter", "parameter", "a parameter must be a table".into()))?;
        let key = t
            .get("key")
            .and_then(|v| v.as_str())
            .ok_or_else(|| e("[[calibrate.parameter]]", "parameter", "a parameter needs `key`".into()))?;
        if let Some(k) = t.keys().find(|k| !["key", "min", "max", "start", "source"].contains(&k.as_str())) {
            return Err(e(
                key,
                k,
                format!("unknown key `{k}` in parameter {key}: allowed are key, min, max, start, source"),
            ));
        }
        let ps = spec(key).ok_or_else(|| e(key, key, format!("unknown key `{key}`: see `softswitch keys`")))?;
        if ps.kind != Kind::Real || ps.group == Group::Run {
            return Err(e(key, key, format!("`{key}` cannot be fitted: only real-valued circuit keys can")));
        }
        if out.iter().any(|p| p.key == key) {
            return Err(e(key, key, format!("`{key}` is fitted twice")));
        }
        if key == "duty" {
            return Err(e(
                key,
                key,
                "`duty` is each case's setting (the protocol re-solves it); it cannot be fitted".into(),
            ));
        }
        let values: Vec<f64> = cases.iter().map(|c| (ps.get)(&c.case) / ps.scale).collect();
        if values.iter().any(|v| *v != values[0]) {
            return Err(e(
                key,
                key,
                format!(
                    "`{key}` differs between the cases ({}); one fitted value for all would erase what makes them different cases",
                    cases.iter().zip(&values).map(|(c, v)| format!("{} {v}", c.name)).collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        let bound = |name: &str| -> Result<f64, PresetError> {
            let v = t.get(name).and_then(number).ok_or_else(|| {
                e(key, name, format!("parameter {key} needs a number `{name}` ({} {})", ps.allowed(), ps.unit))
            })?;
            ps.check_value(v)
                .map_err(|_| e(key, name, format!("{name} = {v} of {key} is out of range: {}", ps.allowed())))?;
            Ok(v)
        };
        let (min, max) = (bound("min")?, bound("max")?);
        if min >= max {
            return Err(e(key, "min", format!("parameter {key}: min {min} must be below max {max}")));
        }
        let start = match t.get("start") {
            None => values[0].clamp(min, max),
            Some(v) => match number(v) {
                Some(s) if (min..=max).contains(&s) => s,
                _ => return Err(e(key, "start", format!("start of {key} must be a number in [{min}, {max}]"))),
            },
        };
        let source =
            t.get("source").and_then(|v| v.as_str()).filter(|s| !s.trim().is_empty()).ok_or_else(|| {
                e(key, "source", format!("parameter {key} needs a `source`: where its bounds come from"))
            })?;
        out.push(Parameter { key: key.into(), spec: ps, min, max, start, source: source.into() });
    }
    Ok(out)
}

fn parse_series(
    file: &str,
    text: &str,
    table: &toml::Table,
    here: &Path,
    cases: &[CaseData],
) -> Result<Vec<Series>, PresetError> {
    let e = |anchor: &str, needle: &str, message: String| entry_err(file, text, "series", anchor, needle, message);
    let list = match table.get("series") {
        None => return Ok(Vec::new()),
        Some(toml::Value::Array(a)) => a,
        Some(_) => return Err(e("series", "series", "`series` must be [[calibrate.series]] tables".into())),
    };
    let mut out = Vec::new();
    for entry in list {
        let t = entry.as_table().ok_or_else(|| e("series", "series", "a series must be a table".into()))?;
        let rel = t
            .get("file")
            .and_then(|v| v.as_str())
            .ok_or_else(|| e("[[calibrate.series]]", "file", "a series needs `file` (a CSV)".into()))?;
        let name = t
            .get("case")
            .and_then(|v| v.as_str())
            .ok_or_else(|| e(rel, "case", format!("series {rel} needs `case`")))?;
        let case = cases
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| e(rel, "case", format!("series {rel}: case \"{name}\" is not one of the cases")))?;
        let sigma = t
            .get("sigma")
            .and_then(|v| v.as_table())
            .ok_or_else(|| e(rel, "sigma", format!("series {rel} needs `sigma = {{ COLUMN = SIGMA, .. }}`")))?;
        for (col, s) in sigma {
            if !SIGNALS.iter().any(|(n, _)| n == col) {
                return Err(e(
                    rel,
                    col,
                    format!("unknown signal `{col}`: allowed are {}", SIGNALS.map(|s| s.0).join(", ")),
                ));
            }
            if number(s).filter(|x| x.is_finite() && *x > 0.0).is_none() {
                return Err(e(rel, col, format!("sigma of {col} must be > 0")));
            }
        }
        let path = here.join(rel);
        let csv_err = |line: Option<usize>, message: String| PresetError {
            file: path.display().to_string(),
            line,
            key: None,
            message,
        };
        let mut reader = csv::Reader::from_path(&path).map_err(|x| csv_err(None, format!("cannot read: {x}")))?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|x| csv_err(Some(1), format!("bad header: {x}")))?
            .iter()
            .map(String::from)
            .collect();
        let time_col =
            header.iter().position(|h| h == "time_s").ok_or_else(|| csv_err(Some(1), "no `time_s` column".into()))?;
        let mut columns = Vec::new();
        for (col, s) in sigma {
            // both checked above
            let k = SIGNALS.iter().position(|(n, _)| n == col).unwrap_or(0);
            let sd = number(s).unwrap_or(1.0);
            let at = header
                .iter()
                .position(|h| h == col)
                .ok_or_else(|| csv_err(Some(1), format!("sigma names `{col}` but the file has no such column")))?;
            columns.push((k, sd, at));
        }
        if columns.is_empty() {
            return Err(e(rel, "sigma", format!("series {rel}: `sigma` names no column")));
        }
        let period = cases[case].case.params.period;
        let mut phase_s = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
        for (i, rec) in reader.records().enumerate() {
            let line = Some(i + 2);
            let rec = rec.map_err(|x| csv_err(line, format!("bad row: {x}")))?;
            let cell = |j: usize| -> Result<f64, PresetError> {
                rec.get(j)
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| csv_err(line, format!("column {} is not a number", header[j])))
            };
            let t = cell(time_col)?;
            if !(0.0..period).contains(&t) || phase_s.last().is_some_and(|p| t <= *p) {
                return Err(csv_err(
                    line,
                    format!("time_s = {t}: times must rise within one period, 0 <= t < {period} s"),
                ));
            }
            phase_s.push(t);
            for (c, (k, _, at)) in columns.iter().enumerate() {
                values[c].push(cell(*at)? * SIGNALS[*k].1);
            }
        }
        if phase_s.is_empty() {
            return Err(csv_err(None, "no rows".into()));
        }
        let columns = columns.into_iter().zip(values).map(|((k, sd, _), v)| (k, sd, v)).collect();
        out.push(Series { file: path, case, phase_s, columns });
    }
    Ok(out)
}
