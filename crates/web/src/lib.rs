//! # softswitch-web
//!
//! WebAssembly bindings of the softswitch core for the static explorer page (`www/`). There is no
//! model code here: the page's parameters are the core's preset keys ([`PARAM_SPECS`]), the
//! presets are the repository's `presets/*.toml` embedded at build time and loaded with the core's
//! [`preset::load_with`], and runs are the core's [`simulate_with`] with a [`TraceRecorder`].
//!
//! Everything crosses the boundary as JSON text or `Float64Array`s, so the bindings need no
//! `js-sys`. The plain-Rust functions ([`case_from`], [`run_case`], ...) are what the bindings
//! call; they also run natively (tests, the `native_baseline` example).
//!
//! Errors never panic: bad input comes back as a [`Problem`] (key and the core's message) or a
//! thrown JS `Error` carrying the same message.

use serde::Serialize;
use serde_json::{Map, Value, json};
use softswitch_core::circuit::Components;
use softswitch_core::components::body::Presence;
use softswitch_core::components::load_path::Route;
use softswitch_core::keys::{PARAM_SPECS, spec};
use softswitch_core::params::{Group, Kind};
use softswitch_core::preset::{self, PresetError};
use softswitch_core::simulate::{Observer, Outcome, Sample, simulate_with};
use softswitch_core::trace::{TraceRecorder, TraceRow};
use softswitch_core::{Case, Circuit, Error, RunReport};
use wasm_bindgen::prelude::*;

include!(concat!(env!("OUT_DIR"), "/presets.rs"));

/// Number of values per trace row in the flat arrays ([`TraceRow::COLUMNS`]): every circuit's
/// rows are this wide, a column of a component the circuit lacks holding zeros (the report's
/// `columns` names the ones it has, [`TraceRow::columns_for`]).
pub const TRACE_WIDTH: usize = TraceRow::COLUMNS.len();

/// A problem with the page's input: the preset key it concerns (if any) and the core's message.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Problem {
    /// Preset key the message is about, when the core names one.
    pub key: Option<String>,
    /// The core's message.
    pub message: String,
}

impl core::fmt::Display for Problem {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match &self.key {
            Some(k) => write!(f, "{k}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl From<PresetError> for Problem {
    fn from(e: PresetError) -> Self {
        let message = match e.line {
            Some(l) => format!("{} (preset {}, line {l})", e.message, e.file),
            None => e.message,
        };
        Problem { key: e.key, message }
    }
}

/// The key a validation error is about: the one it names, or the first known key in its text.
fn key_of(e: &Error, overrides: &Map<String, Value>) -> Option<String> {
    match e {
        Error::InvalidParam { key, .. } => Some((*key).to_string()),
        Error::Inconsistent { what } => {
            let named: Vec<&str> = PARAM_SPECS.iter().map(|s| s.key).filter(|k| what.contains(k)).collect();
            named.iter().find(|k| overrides.contains_key(**k)).or(named.first()).map(|k| k.to_string())
        }
        _ => None,
    }
}

/// The text of an embedded preset by file name (`baseline.toml`) or stem (`baseline`).
pub fn preset_text(name: &str) -> Option<&'static str> {
    PRESET_FILES.iter().find(|(f, _)| *f == name || f.strip_suffix(".toml") == Some(name)).map(|(_, t)| *t)
}

/// Load an embedded preset, following `extends` within the embedded set.
pub fn load_preset(name: &str) -> Result<preset::Preset, Problem> {
    let mut read =
        |n: &str| preset_text(n).map(str::to_string).ok_or_else(|| format!("no embedded preset named \"{n}\""));
    preset::load_with(name, &mut read).map_err(Problem::from)
}

/// Convert a JSON override (number, boolean or string) to the TOML value the core's keys take.
fn to_toml_value(key: &str, v: &Value) -> Result<toml::Value, Problem> {
    let bad = |what: &str| Problem { key: Some(key.to_string()), message: format!("expected {what}, found {v}") };
    Ok(match v {
        Value::Bool(b) => toml::Value::Boolean(*b),
        Value::String(s) => toml::Value::String(s.clone()),
        Value::Number(n) => {
            let x = n.as_f64().ok_or_else(|| bad("a number"))?;
            let integer = spec(key).is_some_and(|s| s.kind == Kind::Integer);
            if integer && x == x.trunc() && x.abs() < 9.0e15 {
                toml::Value::Integer(x as i64)
            } else {
                toml::Value::Float(x)
            }
        }
        _ => return Err(bad("a number, boolean or string")),
    })
}

/// Parse the overrides object (`{"duty": 0.55, "circuit": "none"}`), preset keys in key units.
pub fn parse_overrides(json: &str) -> Result<Map<String, Value>, Problem> {
    if json.trim().is_empty() {
        return Ok(Map::new());
    }
    match serde_json::from_str::<Value>(json) {
        Ok(Value::Object(m)) => Ok(m),
        Ok(other) => Err(Problem { key: None, message: format!("overrides must be a JSON object, found {other}") }),
        Err(e) => Err(Problem { key: None, message: format!("overrides are not valid JSON: {e}") }),
    }
}

/// Build and validate a case: an embedded preset with the explorer's solver (adaptive unless the
/// preset chooses, [`preset::Preset::case_preferring`]; `solver = "euler"` in the overrides is
/// exact thesis mode), then overrides in key units (like `--set`).
///
/// `circuit` is applied before `locked_displacement_mm`, as in a preset file.
pub fn case_from(preset_name: &str, overrides: &Map<String, Value>) -> Result<Case, Problem> {
    let mut case = load_preset(preset_name)?.case_preferring(softswitch_core::Solver::Adaptive);
    let mut keys: Vec<&String> = overrides.keys().collect();
    keys.sort_by_key(|k| (k.as_str() != "circuit", k.as_str() != "locked_displacement_mm"));
    for key in keys {
        let v = to_toml_value(key, &overrides[key.as_str()])?;
        preset::set_key(&mut case, key, &v).map_err(|message| Problem { key: Some(key.clone()), message })?;
    }
    case.validate().map_err(|e| Problem { key: key_of(&e, overrides), message: e.to_string() })?;
    Ok(case)
}

/// Every parameter of a case in its preset key's units, plus the circuit and derived values.
pub fn case_values(case: &Case) -> Value {
    let mut values = Map::new();
    for s in PARAM_SPECS {
        values.insert(s.key.to_string(), json!((s.get)(case) / s.scale));
    }
    let locked = match case.circuit {
        Circuit::Locked { displacement } => Some(displacement * 1e3),
        _ => None,
    };
    json!({
        "values": values,
        "circuit": case.circuit.name(),
        "solver": case.settings.solver.name(),
        "locked_displacement_mm": locked,
        "unlock_distance_mm": case.params.unlock_distance() * 1e3,
    })
}

/// A circuit's components as JSON: `{lock_piston, passive_piston, load_path, relief_valve, second_switch,
/// accumulator}`, a
/// piston being `"free"`, `"held"` or `"absent"` and the load path `"valve"` or `"check-valve"`,
/// so the page shows the plots and readouts of the components the circuit has.
pub fn components_json(c: &Components) -> Value {
    let body = |p: Presence| match p {
        Presence::Free => "free",
        Presence::Held(_) => "held",
        Presence::Absent => "absent",
    };
    let load_path = match c.load_path {
        Route::Valve => "valve",
        Route::CheckValve => "check-valve",
    };
    json!({
        "lock_piston": body(c.lock_piston),
        "passive_piston": body(c.passive_piston),
        "load_path": load_path,
        "relief_valve": c.relief_valve,
        "second_switch": c.second_switch,
        "accumulator": c.accumulator,
    })
}

/// Every simulated circuit, in [`Circuit::ALL`] order, from the core's architecture table:
/// `[{name, label, description, components, columns}]` (`columns`: the trace columns it has).
pub fn circuits_json() -> Value {
    let list = Circuit::ALL.iter().map(|c| {
        let spec = c.architecture().spec();
        let parts = c.components();
        json!({
            "name": spec.name,
            "label": spec.label,
            "description": spec.description,
            "components": components_json(&parts),
            "columns": TraceRow::column_names_for(&parts),
        })
    });
    Value::Array(list.collect())
}

/// The validity of a finished run's report as JSON: `{valid, warnings: [{check, value, limit,
/// text}]}` (the core's checks, [`softswitch_core::validity`]).
pub fn validity_json(report: &RunReport) -> Value {
    json!({"valid": report.valid, "warnings": report.warnings})
}

/// The report as JSON, with the verdict and each failing criterion in words, the circuit's
/// name, label, components and trace columns, the lines the plots draw (unlock distance, passive
/// stroke, relief cracking pressure, absolute), and `validity`:
/// [`validity_json`] for the report of a finished run (`assessed`), `null` for a period reported
/// while the run goes on (the core checks validity once the run ends; such a report's own
/// `valid` is false and says nothing).
pub fn report_json(case: &Case, report: &RunReport, assessed: bool) -> Value {
    let f = &report.period.failures;
    let mut failing = Vec::new();
    for (failed, text) in [
        (f.early_unlock, softswitch_core::Verdict::EarlyUnlock.describe()),
        (f.late_unlock, softswitch_core::Verdict::LateUnlock.describe()),
        (f.hits_stop, softswitch_core::Verdict::HitsStop.describe()),
        (f.no_reseat, softswitch_core::Verdict::NoReseat.describe()),
    ] {
        if failed {
            failing.push(text);
        }
    }
    let p = &case.params;
    let parts = case.circuit.components();
    json!({
        "report": report,
        "verdict_text": report.period.verdict.describe(),
        "failing": failing,
        "period_s": p.period,
        "tank_move_start_s": p.duty * p.period + p.tank_delay,
        "unlock_distance_m": p.unlock_distance(),
        "max_displacement_m": p.max_displacement,
        "load_pressure_pa": p.load_pressure,
        "tank_pressure_pa": p.tank_pressure,
        "passive_stroke_m": p.passive.stroke,
        "relief_crack_pressure_pa": p.tank_pressure + p.relief.crack_pressure,
        "circuit": case.circuit.name(),
        "circuit_label": case.circuit.architecture().label(),
        "components": components_json(&parts),
        "columns": TraceRow::column_names_for(&parts),
        "solver": case.settings.solver.name(),
        "validity": if assessed { validity_json(report) } else { Value::Null },
    })
}

/// Flatten trace rows, [`TRACE_WIDTH`] values per row in [`TraceRow::COLUMNS`] order.
pub fn flatten(rows: &[TraceRow]) -> Vec<f64> {
    rows.iter().flat_map(|r| r.values()).collect()
}

/// An observer that records a decimated trace and hands over each finished period.
struct PeriodTrace<'a> {
    rec: TraceRecorder,
    on_period: &'a mut dyn FnMut(u32, &RunReport, &[TraceRow]),
}

impl Observer for PeriodTrace<'_> {
    #[inline]
    fn observe(&mut self, sample: &Sample) {
        self.rec.observe(sample);
    }

    fn sample_interval(&self) -> Option<f64> {
        self.rec.sample_interval()
    }

    fn period_done(&mut self, period: u32, report: &RunReport) {
        self.rec.period_done(period, report);
        (self.on_period)(period, report, &self.rec.rows());
    }
}

/// Run a case to cyclic steady state, tracing every `interval_s` of simulated time.
///
/// `on_period` sees each finished period (index, report, its trace rows) as it completes; the
/// result holds the outcome and the last period's rows.
pub fn run_case(
    case: &Case,
    interval_s: f64,
    on_period: &mut dyn FnMut(u32, &RunReport, &[TraceRow]),
) -> Result<(Outcome, Vec<TraceRow>), Error> {
    let interval = if interval_s.is_finite() && interval_s > 0.0 { interval_s } else { case.params.period / 1000.0 };
    let mut obs = PeriodTrace { rec: TraceRecorder::new(interval, 1), on_period };
    let outcome = simulate_with(case, &mut obs)?;
    Ok((outcome, obs.rec.rows()))
}

fn js_err(p: impl core::fmt::Display) -> JsError {
    JsError::new(&p.to_string())
}

fn group_name(g: Group) -> &'static str {
    match g {
        Group::Operating => "operating",
        Group::Valve => "valve",
        Group::Fluid => "fluid",
        Group::Piston => "piston",
        Group::CheckValve => "check-valve",
        Group::Passive => "passive",
        Group::Relief => "relief",
        Group::Switch2 => "switch2",
        Group::Accumulator => "accumulator",
        Group::Instrument => "instrument",
        Group::LoadLine => "load-line",
        Group::Numerics => "numerics",
        Group::Run => "run",
    }
}

/// The embedded presets as JSON: `[{file, stem, name, description}]`, sorted by file name.
#[wasm_bindgen]
pub fn presets() -> String {
    let list: Vec<Value> = PRESET_FILES
        .iter()
        .map(|(file, text)| {
            let table = text.parse::<toml::Table>().ok();
            let get = |k: &str| table.as_ref().and_then(|t| t.get(k)).and_then(|v| v.as_str()).map(str::to_string);
            let stem = file.strip_suffix(".toml").unwrap_or(file);
            json!({"file": file, "stem": stem, "name": get("name").unwrap_or(stem.to_string()), "description": get("description")})
        })
        .collect();
    Value::Array(list).to_string()
}

/// The core's parameter table as JSON: `[{key, unit, min, max, min_exclusive, kind, group, doc}]`.
#[wasm_bindgen]
pub fn param_specs() -> String {
    let list: Vec<Value> = PARAM_SPECS
        .iter()
        .map(|s| {
            let kind = match s.kind {
                Kind::Real => "real",
                Kind::Integer => "integer",
                Kind::Bool => "bool",
            };
            json!({"key": s.key, "unit": s.unit, "min": s.min, "max": s.max, "min_exclusive": s.min_exclusive,
                   "kind": kind, "group": group_name(s.group), "doc": s.doc})
        })
        .collect();
    Value::Array(list).to_string()
}

/// The simulated circuits as JSON (see [`circuits_json`]), so the page lists the core's table
/// instead of its own copy of it.
#[wasm_bindgen]
pub fn circuits() -> String {
    circuits_json().to_string()
}

/// The trace column names (with units), in the order of the flat trace arrays.
#[wasm_bindgen]
pub fn trace_columns() -> Vec<String> {
    TraceRow::COLUMNS.iter().map(|c| c.to_string()).collect()
}

/// Check a preset plus overrides without running it.
///
/// Returns JSON: `{"ok": true, values, circuit, locked_displacement_mm, unlock_distance_mm}` or
/// `{"ok": false, "error": {key, message}}` with the core's validation message.
#[wasm_bindgen]
pub fn inspect(preset_name: &str, overrides_json: &str) -> String {
    let result = parse_overrides(overrides_json).and_then(|o| case_from(preset_name, &o));
    match result {
        Ok(case) => {
            let mut v = case_values(&case);
            v["ok"] = json!(true);
            v.to_string()
        }
        Err(p) => json!({"ok": false, "error": p}).to_string(),
    }
}

/// The case as a self-contained preset TOML (every key), loadable by `softswitch simulate`.
#[wasm_bindgen]
pub fn case_toml(preset_name: &str, overrides_json: &str) -> Result<String, JsError> {
    let overrides = parse_overrides(overrides_json).map_err(js_err)?;
    let case = case_from(preset_name, &overrides).map_err(js_err)?;
    let mut header = format!("Written by the softswitch web explorer: preset \"{preset_name}\"");
    for (k, v) in &overrides {
        header.push_str(&format!("\n  {k} = {v}"));
    }
    Ok(preset::to_toml(&case, &header))
}

/// The JS function that receives each finished period (see [`run`]).
#[wasm_bindgen]
extern "C" {
    /// `(period: number, reportJson: string, trace: Float64Array) => void`.
    #[wasm_bindgen(typescript_type = "(period: number, reportJson: string, trace: Float64Array) => void")]
    pub type PeriodCallback;

    #[wasm_bindgen(method, js_name = call, catch)]
    fn call3(
        this: &PeriodCallback,
        ctx: &JsValue,
        period: u32,
        report: String,
        trace: Vec<f64>,
    ) -> Result<JsValue, JsValue>;
}

/// The result of [`run`]: the last period's report (JSON) and trace.
#[wasm_bindgen]
pub struct RunResult {
    report: String,
    trace: Vec<f64>,
}

#[wasm_bindgen]
impl RunResult {
    /// The report of the last period as JSON (see [`report_json`]) plus `stats`.
    #[wasm_bindgen(getter)]
    pub fn report(&self) -> String {
        self.report.clone()
    }

    /// The last period's trace, [`TRACE_WIDTH`] values per row, SI units.
    #[wasm_bindgen(getter)]
    pub fn trace(&self) -> Vec<f64> {
        self.trace.clone()
    }
}

/// Run a preset plus overrides to cyclic steady state with the case's solver ([`case_from`]).
///
/// `interval_s` is the trace sampling interval; `on_period`, if a function, is called after each
/// period with (index, report JSON, that period's trace). Throws with the core's message on
/// invalid input or a numerical blow-up.
#[wasm_bindgen]
pub fn run(
    preset_name: &str,
    overrides_json: &str,
    interval_s: f64,
    on_period: &JsValue,
) -> Result<RunResult, JsError> {
    let overrides = parse_overrides(overrides_json).map_err(js_err)?;
    let case = case_from(preset_name, &overrides).map_err(js_err)?;
    let cb: Option<&PeriodCallback> = if on_period.is_function() { Some(on_period.unchecked_ref()) } else { None };
    let mut failed: Option<JsValue> = None;
    let mut each = |period: u32, rep: &RunReport, rows: &[TraceRow]| {
        if let (Some(cb), None) = (cb, &failed) {
            let text = report_json(&case, rep, false).to_string();
            if let Err(e) = cb.call3(&JsValue::NULL, period, text, flatten(rows)) {
                failed = Some(e);
            }
        }
    };
    let (outcome, rows) = run_case(&case, interval_s, &mut each).map_err(js_err)?;
    if failed.is_some() {
        return Err(JsError::new("the period callback threw"));
    }
    let mut report = report_json(&case, &outcome.report, true);
    report["stats"] = json!(outcome.stats);
    Ok(RunResult { report: report.to_string(), trace: flatten(&rows) })
}

/// Run a preset plus overrides to cyclic steady state without a trace; the report as JSON.
#[wasm_bindgen]
pub fn summary(preset_name: &str, overrides_json: &str) -> Result<String, JsError> {
    let overrides = parse_overrides(overrides_json).map_err(js_err)?;
    let case = case_from(preset_name, &overrides).map_err(js_err)?;
    let outcome = softswitch_core::simulate::simulate(&case).map_err(js_err)?;
    let mut report = report_json(&case, &outcome.report, true);
    report["stats"] = json!(outcome.stats);
    Ok(report.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj(s: &str) -> Map<String, Value> {
        parse_overrides(s).unwrap()
    }

    #[test]
    fn every_embedded_preset_matches_the_file_loader() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets");
        for (file, _) in PRESET_FILES {
            let from_file = preset::load(&dir.join(file)).unwrap();
            let embedded = load_preset(file).unwrap();
            assert_eq!(from_file.case, embedded.case, "{file}");
            assert_eq!(from_file.name, embedded.name, "{file}");
        }
        assert!(PRESET_FILES.iter().any(|(f, _)| *f == "baseline.toml"));
    }

    #[test]
    fn overrides_apply_in_key_units() {
        let c = case_from("baseline", &obj(r#"{"duty": 0.55, "load_pressure_mpa": 6, "circuit": "none"}"#)).unwrap();
        assert_eq!(c.params.duty, 0.55);
        assert_eq!(c.params.load_pressure, 6.0e6);
        assert_eq!(c.circuit, Circuit::NoSoftSwitch);
    }

    #[test]
    fn out_of_range_names_the_key() {
        let p = case_from("baseline", &obj(r#"{"duty": 1.5}"#)).unwrap_err();
        assert_eq!(p.key.as_deref(), Some("duty"));
        assert!(p.message.contains("out of range"), "{}", p.message);
        let p = case_from("nope", &Map::new()).unwrap_err();
        assert!(p.message.contains("nope"), "{}", p.message);
        let p = case_from("baseline", &obj(r#"{"no_such_key": 1}"#)).unwrap_err();
        assert_eq!(p.key.as_deref(), Some("no_such_key"));
    }

    #[test]
    fn inconsistent_values_point_at_an_overridden_key() {
        let p = case_from("baseline", &obj(r#"{"load_pressure_mpa": 99.0, "pressure_limit_mpa": 50.0}"#)).unwrap_err();
        assert!(p.key.is_some(), "{p:?}");
        let msg = inspect("baseline", r#"{"duty": -1}"#);
        assert!(msg.contains("\"ok\":false"), "{msg}");
        assert!(inspect("baseline", "[1]").contains("\"ok\":false"));
    }

    #[test]
    fn toml_round_trips_through_the_core_loader() {
        let o = obj(r#"{"duty": 0.47, "gap_um": 20.5}"#);
        let case = case_from("baseline", &o).unwrap();
        let text = preset::to_toml(&case, "test");
        let mut read = |_: &str| Ok(text.clone());
        let back = preset::load_with("x.toml", &mut read).unwrap();
        assert_eq!(back.case, case);
    }

    #[test]
    fn a_finished_report_carries_its_validity_and_a_preview_none() {
        let case = case_from("baseline", &Map::new()).unwrap();
        let out = softswitch_core::simulate::simulate(&case).unwrap();
        let v = report_json(&case, &out.report, true);
        assert_eq!(v["validity"], json!({"valid": true, "warnings": []}));
        assert_eq!(report_json(&case, &out.report, false)["validity"], Value::Null);
        // a rating below the baseline's peak pressure: not valid, each warning in words
        let case = case_from("baseline", &obj(r#"{"pressure_rating_mpa": 5}"#)).unwrap();
        let out = softswitch_core::simulate::simulate(&case).unwrap();
        let v = report_json(&case, &out.report, true)["validity"].clone();
        assert_eq!(v["valid"], false);
        let w = &v["warnings"][0];
        assert_eq!(w["check"], "pressure-rating");
        assert_eq!(w["limit"], 5e6);
        assert!(w["value"].as_f64().unwrap() > 5e6);
        assert!(w["text"].as_str().unwrap().contains("rating"), "{w}");
    }

    #[test]
    fn run_reports_each_period_and_the_last_trace() {
        let mut case = case_from("baseline", &Map::new()).unwrap();
        case.settings.max_periods = 2;
        let mut seen = Vec::new();
        let (out, rows) =
            run_case(&case, 1e-3, &mut |p, r, rows| seen.push((p, r.period.efficiency, rows.len()))).unwrap();
        assert_eq!(seen.len(), 2);
        assert_eq!(seen[1].1, out.report.period.efficiency);
        let n = (case.params.period / 1e-3).round() as usize;
        assert!(rows.len().abs_diff(n) <= 1, "{} rows for {n}", rows.len());
        assert_eq!(flatten(&rows).len(), rows.len() * TRACE_WIDTH);
    }

    #[test]
    fn every_simulated_circuit_is_listed_from_the_core_table() {
        let list = circuits_json();
        let names: Vec<&str> = list.as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
        assert_eq!(
            names,
            ["soft-switch", "locked", "none", "passive", "dual", "check-valve", "relief", "twin", "accumulator"]
        );
        for (c, entry) in Circuit::ALL.iter().zip(list.as_array().unwrap()) {
            assert_eq!(entry["label"], c.architecture().label());
            assert!(entry["description"].as_str().is_some_and(|d| !d.is_empty()));
            let cols: Vec<&str> = entry["columns"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
            assert_eq!(cols, TraceRow::column_names_for(&c.components()), "{}", c.name());
            // each name is accepted as the `circuit` override and gives that circuit
            let case = case_from("baseline", &obj(&format!(r#"{{"circuit": "{}"}}"#, c.name()))).unwrap();
            assert_eq!(case.circuit.name(), c.name());
        }
        let dual = &list[4];
        assert_eq!(dual["components"]["lock_piston"], "free");
        assert_eq!(dual["components"]["passive_piston"], "free");
        assert_eq!(list[5]["components"]["load_path"], "check-valve");
        assert_eq!(list[6]["components"]["relief_valve"], true);
        assert_eq!(list[7]["components"]["second_switch"], true);
        assert_eq!(list[8]["components"]["accumulator"], true);
        assert_eq!(list[6]["components"]["accumulator"], false);
        assert_eq!(list[2]["components"]["lock_piston"], "held");
    }

    #[test]
    fn the_new_presets_are_embedded_and_their_reports_name_their_components() {
        let stems: Vec<String> = serde_json::from_str::<Value>(&presets())
            .unwrap()
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["stem"].to_string())
            .collect();
        for stem in ["passive", "dual", "check-valve", "relief", "accumulator"] {
            assert!(stems.contains(&format!("\"{stem}\"")), "{stem} not in {stems:?}");
        }
        let mut case = case_from("relief", &Map::new()).unwrap();
        case.settings.max_periods = 2;
        let (out, rows) = run_case(&case, 1e-4, &mut |_, _, _| {}).unwrap();
        let v = report_json(&case, &out.report, true);
        assert_eq!(v["circuit"], "relief");
        assert!(v["columns"].as_array().unwrap().contains(&json!("q_relief_m3s")));
        assert!(!v["columns"].as_array().unwrap().contains(&json!("x_passive_m")));
        assert_eq!(v["relief_crack_pressure_pa"], json!(case.params.tank_pressure + case.params.relief.crack_pressure));
        // the relief valve passes flow at the switched volume's spike, and its loss is in the ledger
        let q = TraceRow::COLUMNS.iter().position(|c| *c == "q_relief_m3s").unwrap();
        assert!(rows.iter().any(|r| r.values()[q] > 0.0));
        assert!(v["report"]["ledger"]["relief_valve_j"].as_f64().unwrap() > 0.0, "{}", v["report"]["ledger"]);
        let dual = case_from("dual", &Map::new()).unwrap();
        let v = report_json(&dual, &softswitch_core::simulate::simulate(&dual).unwrap().report, true);
        assert!(v["columns"].as_array().unwrap().contains(&json!("x_passive_m")));
        assert!(v["report"]["max_passive_displacement_m"].as_f64().unwrap() > 0.0);
        assert!(v["report"]["passive_hits_stop"].is_boolean());
        assert!(v["validity"]["valid"].is_boolean());
    }
}
