//! Preset files: TOML parameter sets in the thesis' units, converted to SI once at load.
//!
//! Keys carry their unit in the name (`load_pressure_mpa`, `gap_um`, ...; see
//! [`crate::keys::PARAM_SPECS`]). Besides those, a preset may hold `extends = "other.toml"`
//! (relative to the preset's folder), `name` (see [`check_name`]), `description`, `circuit` (a
//! simulated architecture of [`crate::circuit`]), `locked_displacement_mm` (with `circuit =
//! "locked"` only),
//! `solver = "euler" | "adaptive"`, and a `[sweep]` table (read by the CLI, not inherited).
//! Keys a preset does not state keep the value of the preset it extends, or the design model's.
//! Unknown keys are errors; so are numbers for a bool key (only `true` and `false`).

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;

use crate::circuit::Architecture;
use crate::keys::{PARAM_SPECS, spec};
use crate::params::{Case, Circuit, Kind, ParamSpec, Solver};

/// A loaded preset.
#[derive(Clone, Debug)]
pub struct Preset {
    /// The case it describes.
    pub case: Case,
    /// Its `[sweep]` table, if it has one.
    pub sweep: Option<toml::Table>,
    /// Short name (the `name` key, or the file stem).
    pub name: String,
    /// The `description` key, if any.
    pub description: Option<String>,
    /// The file and the files it extends, this one first.
    pub chain: Vec<PathBuf>,
    /// Every parameter or settings key set somewhere in the chain (so a command can tell a
    /// key's default from a choice written in the file, e.g. `solver`).
    pub keys: Vec<String>,
}

impl Preset {
    /// The preset's case run with `solver` unless the file chain chooses one with its `solver`
    /// key: sweeps and the browser explorer prefer the adaptive solver, while a preset on its own
    /// (and `simulate`) stays on the thesis Euler solver.
    pub fn case_preferring(&self, solver: Solver) -> Case {
        let mut case = self.case;
        if !self.keys.iter().any(|k| k == "solver") {
            case.settings.solver = solver;
        }
        case
    }
}

/// A problem with a preset file or an override, naming the file, key and line where known.
#[derive(Clone, Debug, PartialEq)]
pub struct PresetError {
    /// File (or `--set`) where the problem is.
    pub file: String,
    /// Line number (1-based), where known.
    pub line: Option<usize>,
    /// Key concerned, where known.
    pub key: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for PresetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some(k) = &self.key {
            write!(f, ": key `{k}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for PresetError {}

const META_KEYS: &[&str] = &["extends", "name", "description", "circuit", "locked_displacement_mm", "solver", "sweep"];

fn line_of(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

fn describe(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// Convert a TOML value for `spec` to SI and range-check it. The error message names the range.
pub fn value_to_si(spec: &ParamSpec, v: &toml::Value) -> Result<f64, String> {
    let raw = match (spec.kind, v) {
        (Kind::Real, toml::Value::Float(x)) => *x,
        (Kind::Real | Kind::Integer, toml::Value::Integer(i)) => *i as f64,
        (Kind::Bool, toml::Value::Boolean(b)) => {
            if *b {
                1.0
            } else {
                0.0
            }
        }
        (Kind::Real, other) => return Err(format!("expected a number in {}, found {}", spec.unit, describe(other))),
        (Kind::Integer, other) => return Err(format!("expected a whole number, found {}", describe(other))),
        (Kind::Bool, other) => return Err(format!("expected true or false, found {}", describe(other))),
    };
    // In the key's units first (exact at both bounds), then in SI (a value so small that it
    // rounds to 0 in SI is refused by an exclusive minimum of 0).
    let si = raw * spec.scale;
    spec.check_value(raw)
        .and_then(|()| spec.check(si))
        .map_err(|_| format!("{raw} is out of range: allowed {}", spec.allowed()))?;
    Ok(si)
}

/// Set one key of a case from a TOML value (numeric keys, `circuit`, `locked_displacement_mm`,
/// `solver = "euler" | "adaptive"`).
pub fn set_key(case: &mut Case, key: &str, v: &toml::Value) -> Result<(), String> {
    match key {
        "circuit" => {
            let s = v.as_str().ok_or_else(|| format!("expected a string, found {}", describe(v)))?;
            let held = match case.circuit {
                Circuit::Locked { displacement } => displacement,
                _ => 0.0,
            };
            case.circuit = Architecture::from_name(s).and_then(|a| a.circuit(held)).ok_or_else(|| {
                let hint = if s == "throttling" {
                    " (throttling is the analytic reference of a sweep's `circuits`, not a simulated circuit)"
                } else {
                    ""
                };
                format!("unknown circuit \"{s}\": allowed {}{hint}", Architecture::names_quoted(true))
            })?;
            Ok(())
        }
        "solver" => {
            let s = v.as_str().ok_or_else(|| format!("expected a string, found {}", describe(v)))?;
            case.settings.solver = Solver::from_name(s)
                .ok_or_else(|| format!("unknown solver \"{s}\": allowed \"euler\", \"adaptive\""))?;
            Ok(())
        }
        "locked_displacement_mm" => {
            let x = match v {
                toml::Value::Float(x) => *x,
                toml::Value::Integer(i) => *i as f64,
                other => return Err(format!("expected a number in mm, found {}", describe(other))),
            };
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("{x} is out of range: allowed 0 <= locked_displacement_mm < unlock distance (mm)"));
            }
            // The hold displacement of the locked circuit, and nothing else: it never changes the
            // circuit (it used to turn "none" or "soft-switch" into "locked" silently).
            match &mut case.circuit {
                Circuit::Locked { displacement } => {
                    *displacement = x * 1e-3;
                    Ok(())
                }
                other => Err(format!(
                    "locked_displacement_mm applies only with circuit = \"locked\", and the circuit is \"{}\": \
                     set circuit = \"locked\" too, or leave locked_displacement_mm out",
                    other.name()
                )),
            }
        }
        "name" | "description" | "extends" | "sweep" => Err(format!(
            "`{key}` is not a parameter but the preset file's own {}: write it in the file (`--set` and a \
             sweep's `set` change parameters; `--out` chooses the output folder)",
            match key {
                "name" => "name",
                "description" => "description",
                "extends" => "link to the preset it builds on",
                _ => "sweep table",
            }
        )),
        _ => {
            let s = spec(key).ok_or_else(|| unknown_key_message(key))?;
            let si = value_to_si(s, v)?;
            (s.set)(case, si);
            Ok(())
        }
    }
}

/// Refuse a key that sizes a component none of `circuits` has (a passive chamber's, a relief
/// valve's or an accumulator's key on a circuit without one), as `locked_displacement_mm` is refused on a circuit
/// that does not hold its piston: such a key would be accepted and have no effect. Checked on
/// what a user changes (`--set`, a sweep's `set` and axes, an optimize window); a preset file may
/// hold every key, as the resolved `case.toml` and `best.toml` that [`to_toml`] writes do.
pub fn check_key_applies(key: &str, circuits: &[Circuit]) -> Result<(), String> {
    let Some(s) = spec(key) else { return Ok(()) };
    let Some(first) = circuits.first() else { return Ok(()) };
    let Some(what) = circuits.iter().map(|c| c.components().lacks(s.group)).reduce(|a, b| a.and(b)).flatten() else {
        return Ok(());
    };
    let with: Vec<String> = Circuit::ALL
        .iter()
        .filter(|c| c.components().lacks(s.group).is_none())
        .map(|c| format!("\"{}\"", c.name()))
        .collect();
    let named = if circuits.len() == 1 {
        format!("circuit \"{}\" has", first.name())
    } else {
        format!(
            "none of the circuits {} has",
            circuits.iter().map(|c| format!("\"{}\"", c.name())).collect::<Vec<_>>().join(", ")
        )
    };
    Err(format!(
        "{key} has no effect: {named} no {what} (circuits with one: {}); choose one of them, or leave {key} out",
        with.join(", ")
    ))
}

fn unknown_key_message(key: &str) -> String {
    let close: Vec<&str> = PARAM_SPECS
        .iter()
        .map(|s| s.key)
        .chain(META_KEYS.iter().copied())
        .filter(|k| {
            let stem = key.split('_').next().unwrap_or(key);
            *k != key && k.starts_with(stem)
        })
        .take(6)
        .collect();
    if close.is_empty() {
        "unknown key (see `softswitch keys` for the allowed keys)".to_string()
    } else {
        format!("unknown key; did you mean one of: {}?", close.join(", "))
    }
}

/// Parse a TOML text, a syntax error (a duplicate key included) naming the file and its line.
pub fn parse_table(file: &str, text: &str) -> Result<toml::Table, PresetError> {
    text.parse::<toml::Table>().map_err(|e| PresetError {
        file: file.to_string(),
        line: e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1),
        key: None,
        message: format!("malformed TOML: {}", e.message()),
    })
}

/// The preset files of a folder (`*.toml`, not its subfolders), sorted by name.
pub fn files_in(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let p = entry?.path();
        if p.is_file() && p.extension().is_some_and(|x| x == "toml") {
            files.push(p);
        }
    }
    files.sort();
    Ok(files)
}

/// Load a preset file (following `extends`), validate it and convert it to SI.
pub fn load(path: &Path) -> Result<Preset, PresetError> {
    let mut chain: Vec<(PathBuf, toml::Table, String)> = Vec::new();
    let mut next = Some(path.to_path_buf());
    while let Some(p) = next.take() {
        let canon = p.canonicalize().unwrap_or_else(|_| p.clone());
        if chain.iter().any(|(q, _, _)| q.canonicalize().unwrap_or_else(|_| q.clone()) == canon) {
            return Err(PresetError {
                file: p.display().to_string(),
                line: None,
                key: Some("extends".into()),
                message: "presets extend each other in a cycle".into(),
            });
        }
        let file = p.display().to_string();
        let text = std::fs::read_to_string(&p).map_err(|e| unreadable(chain.last(), file.clone(), e.to_string()))?;
        let table = parse_table(&file, &text)?;
        next = extends_of(&file, &table, &text)?.map(|rel| p.parent().unwrap_or_else(|| Path::new(".")).join(rel));
        chain.push((p, table, text));
    }
    finish(chain)
}

/// Load a preset by name through `read` (name to file text), following `extends` by name.
///
/// Same keys, order of application and validation as [`load`]; for presets that do not live in
/// files (e.g. embedded in a WebAssembly build). `read` returns the text of a preset, or why
/// it cannot.
pub fn load_with(name: &str, read: &mut dyn FnMut(&str) -> Result<String, String>) -> Result<Preset, PresetError> {
    let mut chain: Vec<(PathBuf, toml::Table, String)> = Vec::new();
    let mut next = Some(name.to_string());
    while let Some(n) = next.take() {
        if chain.iter().any(|(q, _, _)| q.as_os_str() == n.as_str()) {
            return Err(PresetError {
                file: n,
                line: None,
                key: Some("extends".into()),
                message: "presets extend each other in a cycle".into(),
            });
        }
        let text = read(&n).map_err(|why| unreadable(chain.last(), n.clone(), why))?;
        let table = parse_table(&n, &text)?;
        next = extends_of(&n, &table, &text)?;
        chain.push((PathBuf::from(n), table, text));
    }
    finish(chain)
}

/// A preset that cannot be read: the first file is reported as itself; a file it extends at the
/// `extends` line that names it.
fn unreadable(by: Option<&(PathBuf, toml::Table, String)>, file: String, why: String) -> PresetError {
    match by {
        None => PresetError { file, line: None, key: None, message: format!("cannot read preset: {why}") },
        Some((p, _, text)) => PresetError {
            file: p.display().to_string(),
            line: line_of(text, "extends"),
            key: Some("extends".into()),
            message: format!("cannot read {file}, the preset it extends: {why}"),
        },
    }
}

fn extends_of(file: &str, table: &toml::Table, text: &str) -> Result<Option<String>, PresetError> {
    match table.get("extends") {
        None => Ok(None),
        Some(v) => v.as_str().map(|s| Some(s.to_string())).ok_or_else(|| PresetError {
            file: file.to_string(),
            line: line_of(text, "extends"),
            key: Some("extends".into()),
            message: format!("expected a file name (string), found {}", describe(v)),
        }),
    }
}

/// The preset keys a validation error is about: the key of an out-of-range value, or every key
/// a broken relation names.
fn keys_named(e: &crate::Error) -> Vec<&'static str> {
    match e {
        crate::Error::InvalidParam { key, .. } => std::vec![*key],
        crate::Error::Inconsistent { what } => PARAM_SPECS.iter().map(|s| s.key).filter(|k| what.contains(k)).collect(),
        _ => Vec::new(),
    }
}

/// Apply a loaded chain (this file first, the one it extends next, ...) and validate it.
fn finish(chain: Vec<(PathBuf, toml::Table, String)>) -> Result<Preset, PresetError> {
    let mut case = Case::default();
    // Apply the most basic file first, `circuit` before `locked_displacement_mm` in each.
    for (p, table, text) in chain.iter().rev() {
        let file = p.display().to_string();
        let mut keys: Vec<&String> = table.keys().collect();
        keys.sort_by_key(|k| (k.as_str() != "circuit", k.as_str().to_string()));
        for key in keys {
            let v = &table[key.as_str()];
            if matches!(key.as_str(), "extends" | "name" | "description" | "sweep") {
                let expected = match key.as_str() {
                    "sweep" if !v.is_table() => Some("a table (`[sweep]` or `[sweep.NAME]`)"),
                    "extends" | "name" | "description" if !v.is_str() => Some("a string"),
                    _ => None,
                };
                let problem = match (expected, v.as_str()) {
                    (Some(expected), _) => Some(format!("expected {expected}, found {}", describe(v))),
                    (None, Some(name)) if key == "name" => check_name(name).err(),
                    _ => None,
                };
                if let Some(message) = problem {
                    return Err(PresetError { file, line: line_of(text, key), key: Some(key.clone()), message });
                }
                continue;
            }
            set_key(&mut case, key, v).map_err(|message| PresetError {
                file: file.clone(),
                line: line_of(text, key),
                key: Some(key.clone()),
                message,
            })?;
        }
    }
    let (first_path, first_table, _) = &chain[0];
    case.validate().map_err(|e| {
        // Report the file and line that set the key the check names (the last file of the chain
        // to set it wins), else the file given.
        let keys = keys_named(&e);
        let at = chain.iter().find_map(|(p, t, text)| {
            keys.iter().find(|k| t.contains_key(**k)).map(|k| (p.display().to_string(), line_of(text, k), *k))
        });
        match at {
            Some((file, line, key)) => PresetError { file, line, key: Some(key.into()), message: e.to_string() },
            None => {
                PresetError { file: first_path.display().to_string(), line: None, key: None, message: e.to_string() }
            }
        }
    })?;
    let stem = first_path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    Ok(Preset {
        case,
        sweep: first_table.get("sweep").and_then(|v| v.as_table()).cloned(),
        name: first_table.get("name").and_then(|v| v.as_str()).map(String::from).unwrap_or(stem),
        description: first_table.get("description").and_then(|v| v.as_str()).map(String::from),
        keys: {
            let mut k: Vec<String> = chain
                .iter()
                .flat_map(|(_, t, _)| t.keys().cloned())
                .filter(|k| !matches!(k.as_str(), "extends" | "name" | "description" | "sweep"))
                .collect();
            k.sort();
            k.dedup();
            k
        },
        chain: chain.into_iter().map(|(p, _, _)| p).collect(),
    })
}

/// Longest preset `name`, in characters.
pub const NAME_MAX_LEN: usize = 64;

/// Check a preset `name`: 1 to [`NAME_MAX_LEN`] characters of `A-Z a-z 0-9 . _ -`, the first a
/// letter or digit. The name becomes part of file and folder names (`out/sweep-NAME`), so it
/// must not hold a path separator, `..` as a whole component, or start like a hidden file or a
/// flag. The message says what is allowed.
pub fn check_name(name: &str) -> Result<(), String> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-');
    let ok = name.chars().next().is_some_and(|c| c.is_ascii_alphanumeric())
        && name.len() <= NAME_MAX_LEN
        && name.chars().all(allowed);
    if ok {
        Ok(())
    } else {
        Err(format!(
            "name {name:?} is not allowed: allowed 1 to {NAME_MAX_LEN} characters of A-Z a-z 0-9 . _ -, \
             the first a letter or digit (the name becomes part of output folder names)"
        ))
    }
}

/// Parse `KEY=VALUE` (VALUE in TOML syntax; bare words are taken as strings) into a key and value.
pub fn parse_assignment(s: &str) -> Result<(String, toml::Value), PresetError> {
    let err = |m: String, k: Option<String>| PresetError { file: "--set".into(), line: None, key: k, message: m };
    let (k, v) = s.split_once('=').ok_or_else(|| err(format!("expected KEY=VALUE, got \"{s}\""), None))?;
    let key = k.trim().to_string();
    if key.is_empty() {
        return Err(err("empty key".into(), None));
    }
    // One value and nothing after it: a line break would end the value and start another
    // assignment (`duty=0.5\npreload_n=50` used to set the duty and drop the preload silently).
    if v.contains(['\n', '\r']) {
        return Err(err(
            format!(
                "the value of {key} holds a line break: a value is one TOML value (set each key with its own --set)"
            ),
            Some(key),
        ));
    }
    let text = format!("v = {}", v.trim());
    let value = match text.parse::<toml::Table>() {
        Ok(mut t) if t.len() == 1 => t.remove("v").unwrap_or(toml::Value::String(v.trim().into())),
        Ok(_) => {
            return Err(err(format!("the value of {key}, `{}`, is more than one TOML value", v.trim()), Some(key)));
        }
        Err(_) => toml::Value::String(v.trim().to_string()),
    };
    Ok((key, value))
}

/// Refuse an override that sizes a component none of `circuits` has ([`check_key_applies`]):
/// `simulate` checks its `--set` against the case's circuit, a sweep against every circuit it
/// runs.
pub fn check_overrides_apply(sets: &[String], circuits: &[Circuit]) -> Result<(), PresetError> {
    for s in sets {
        let (key, _) = parse_assignment(s)?;
        check_key_applies(&key, circuits).map_err(|message| PresetError {
            file: "--set".into(),
            line: None,
            key: Some(key.clone()),
            message,
        })?;
    }
    Ok(())
}

/// Apply `KEY=VALUE` overrides to a case, with the same units and validation as preset keys.
/// Whether each key sizes a component of the circuit is checked apart
/// ([`check_overrides_apply`]), since a sweep's overrides size every circuit it runs.
///
/// As in a preset file, `circuit` is applied before the other keys (whatever the order given),
/// so `--set locked_displacement_mm=1 --set circuit=locked` holds the piston at 1 mm.
pub fn apply_overrides(case: &mut Case, sets: &[String]) -> Result<(), PresetError> {
    let mut parsed = sets.iter().map(|s| parse_assignment(s)).collect::<Result<Vec<_>, _>>()?;
    parsed.sort_by_key(|(k, _)| k != "circuit");
    for (key, value) in &parsed {
        set_key(case, key, value).map_err(|message| PresetError {
            file: "--set".into(),
            line: None,
            key: Some(key.clone()),
            message,
        })?;
    }
    case.validate().map_err(|e| {
        let key = keys_named(&e).into_iter().find(|k| parsed.iter().any(|(q, _)| q == k)).map(String::from);
        PresetError { file: "--set".into(), line: None, key, message: e.to_string() }
    })
}

/// Write a case as a self-contained preset (every key, thesis units), loadable by [`load`].
pub fn to_toml(case: &Case, header: &str) -> String {
    to_toml_choosing(case, header, true)
}

/// [`to_toml`], writing the `solver` line only when `solver_chosen`: a preset that leaves the
/// solver to its reader (sweeps and studies prefer the adaptive one, [`Preset::case_preferring`])
/// keeps doing so when written back, e.g. as an optimisation's best design.
pub fn to_toml_choosing(case: &Case, header: &str, solver_chosen: bool) -> String {
    let mut out = String::new();
    for line in header.lines() {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
    out.push_str(&format!("circuit = \"{}\"\n", case.circuit.name()));
    if solver_chosen {
        out.push_str(&format!("solver = \"{}\"\n", case.settings.solver.name()));
    }
    if let Circuit::Locked { displacement } = case.circuit {
        out.push_str(&format!("locked_displacement_mm = {}\n", fmt_num(displacement * 1e3)));
    }
    for s in PARAM_SPECS {
        let v = (s.get)(case);
        match s.kind {
            Kind::Bool => out.push_str(&format!("{} = {}\n", s.key, v != 0.0)),
            Kind::Integer => out.push_str(&format!("{} = {}\n", s.key, v as i64)),
            Kind::Real => out.push_str(&format!("{} = {}\n", s.key, fmt_in_units(v, s.scale))),
        }
    }
    out
}

/// An SI value in a key's units: the shortest decimal that converts back (times `scale`) to
/// exactly `si`, so a written case loads to the same bits and a value at a bound is written as
/// the bound (1000, not 1000.0000000000001); the plain quotient when no decimal does.
fn fmt_in_units(si: f64, scale: f64) -> String {
    let v = si / scale;
    if scale != 1.0 && v.is_finite() {
        for digits in 1..=17 {
            if let Ok(x) = format!("{v:.*e}", digits - 1).parse::<f64>() {
                if x * scale == si {
                    return fmt_num(x);
                }
            }
        }
    }
    fmt_num(v)
}

/// Shortest text that reads back as the same f64, always with a decimal point or exponent.
fn fmt_num(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") { s } else { format!("{s}.0") }
}

/// Every key a preset may hold, with its description and source, allowed values or range, and
/// unit (for `softswitch keys`): the numeric keys of [`PARAM_SPECS`] and the keys of
/// `META_KEYS`.
pub fn key_table() -> BTreeMap<&'static str, String> {
    let mut m = BTreeMap::new();
    for s in PARAM_SPECS {
        m.insert(s.key, format!("{} [{}]: {}", s.doc, s.allowed(), s.unit));
    }
    for (key, doc, allowed, unit) in [
        (
            "circuit",
            "Circuit architecture (docs/model.md): soft-switch (piston free, Figs 2.9, 4.2), locked (the \
             control case of section 4.1, Fig 4.1), none (PWM without soft switch, Fig 4.13), passive \
             (a passive soft switch chamber), dual (passive + locking soft switch, chapter 1), \
             check-valve (a check valve in place of the valve's load port, section 4.3), relief (a relief \
             valve on the switched volume, chapter 1), accumulator (a gas-charged accumulator on the \
             switched volume, Fig 3.13's moved off the load line)",
            "circuit = \"soft-switch\" | \"locked\" | \"none\" | \"passive\" | \"dual\" | \"check-valve\" | \
             \"relief\" | \"accumulator\"; default \"soft-switch\"",
            "(name)",
        ),
        (
            "locked_displacement_mm",
            "Displacement the piston is held at by circuit = \"locked\" (the control case holds it at 0, \
             section 4.1); an error with any other circuit",
            "0 <= locked_displacement_mm < sleeve_shim_mm + lock_open_travel_mm (the unlock distance, \
             2.54 mm in the design model) mm; default 0",
            "mm",
        ),
        (
            "solver",
            "Solver: the thesis' explicit Euler at time_step_s (section 2.3) or the adaptive Rosenbrock \
             4(3) at rtol and atol",
            "solver = \"euler\" | \"adaptive\"; default \"euler\" (sweeps and the explorer: \"adaptive\" \
             unless the preset says)",
            "(name)",
        ),
        (
            "extends",
            "Preset this one builds on; its keys apply first (not inherited: name, description, sweep)",
            "a file name, relative to this preset's folder",
            "(file)",
        ),
        (
            "name",
            "Name of the preset in reports and output folders (out/sweep-NAME); not inherited",
            "1 to 64 characters of A-Z a-z 0-9 . _ -, the first a letter or digit; default: the file stem",
            "(name)",
        ),
        ("description", "One-line description of the preset", "any string", "(text)"),
        ("sweep", "The sweeps of `softswitch sweep` (docs/sweep.md)", "[sweep] or [sweep.NAME] tables", "(table)"),
    ] {
        m.insert(key, format!("{doc} [{allowed}]: {unit}"));
    }
    m
}
