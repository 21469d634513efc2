//! `softswitch._softswitch`: the native half of the `softswitch` Python package.
//!
//! Everything here reuses the command line's library: presets are loaded and overridden by
//! `softswitch_cli::load_case` (the `--set` rules), reports are the `softswitch simulate --json`
//! document (`softswitch_cli::simulate_cmd::JsonReport`), traces come from the core's
//! `TraceRecorder`, and sweeps are planned by `softswitch_cli::sweep::prepare` and run by
//! `softswitch_cli::sweep::compute_all`, whose rows are the `points.json` rows. The pure-Python
//! half (`python/softswitch/__init__.py`) holds the documented API, keyword overrides and the
//! optional pandas conversion. Long computations run with the GIL released.

use std::path::Path;
use std::time::Instant;

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use softswitch_cli::simulate_cmd::{JsonReport, MAX_TRACE_ROWS};
use softswitch_cli::sweep::{self, Request, output};
use softswitch_core::params::{Kind, PARAM_SPECS, spec};
use softswitch_core::preset::{Preset, apply_overrides};
use softswitch_core::simulate::{NoObserver, simulate_with};
use softswitch_core::trace::{TraceRecorder, TraceRow};
use softswitch_core::{Case, Error, State};

create_exception!(
    _softswitch,
    InputError,
    PyValueError,
    "Bad input: a missing or malformed preset, an unknown key, a value out of range or of the wrong type. \
     The message is the command line's."
);
create_exception!(
    _softswitch,
    SimulationError,
    PyRuntimeError,
    "A run that failed numerically. Attributes `t` (simulated time, s) and `state` (dict, SI) say \
     where, when the model knows."
);

/// An `InputError` carrying the command line's message.
fn input_error(e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(e.to_string())
}

/// Map an error of the CLI library by its exit code: 2 is bad input, anything else a failed run.
fn cli_error(e: anyhow::Error) -> PyErr {
    let msg = format!("{e:#}");
    if softswitch_cli::exit_code(&e) == 2 { InputError::new_err(msg) } else { SimulationError::new_err(msg) }
}

/// Names of the [`State`] fields in the order of [`State::to_array`].
const STATE_FIELDS: [&str; State::LEN] = [
    "spool",
    "p_switch",
    "p_back",
    "x_piston",
    "v_piston",
    "x_load_cv",
    "v_load_cv",
    "x_tank_cv",
    "v_tank_cv",
    "x_passive",
    "v_passive",
];

/// A `SimulationError` with the command line's message and, when the error has them, the time
/// and the state of the failure as attributes.
fn simulation_error(py: Python<'_>, file: &str, e: &Error) -> PyErr {
    let err = SimulationError::new_err(format!("simulation of {file} failed: {e}"));
    let where_ = match e {
        Error::NonFinite { t, state } | Error::Runaway { t, state, .. } | Error::StepTooSmall { t, state } => {
            Some((*t, *state))
        }
        _ => None,
    };
    let v = err.value(py);
    let set = || -> PyResult<()> {
        match where_ {
            Some((t, state)) => {
                let d = PyDict::new(py);
                for (k, x) in STATE_FIELDS.iter().zip(state.to_array()) {
                    d.set_item(k, x)?;
                }
                v.setattr("t", t)?;
                v.setattr("state", d)?;
            }
            None => {
                v.setattr("t", py.None())?;
                v.setattr("state", py.None())?;
            }
        }
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// A loaded preset with its overrides applied (the Python `Case` wraps it).
#[pyclass(frozen, module = "softswitch._softswitch")]
struct NativeCase {
    preset: Preset,
    file: String,
    overrides: Vec<String>,
    case: Case,
}

#[pymethods]
impl NativeCase {
    /// Preset name (its `name` key or file stem).
    #[getter]
    fn name(&self) -> &str {
        &self.preset.name
    }

    /// The preset file as given to `load`.
    #[getter]
    fn file(&self) -> &str {
        &self.file
    }

    /// The overrides applied, as `KEY=VALUE` texts in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// Circuit variant: a simulated circuit's name ("soft-switch", "locked", "none", "passive",
    /// "dual", "check-valve" or "relief").
    #[getter]
    fn circuit(&self) -> &'static str {
        self.case.circuit.name()
    }

    /// Solver that `simulate` runs unless told otherwise: "euler" or "adaptive".
    #[getter]
    fn solver(&self) -> &'static str {
        self.case.settings.solver.name()
    }

    /// Value of a numeric preset key, in the key's unit.
    fn get(&self, key: &str) -> PyResult<f64> {
        let s = spec(key).ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!("{key}: not a numeric preset key (see softswitch.keys())"))
        })?;
        Ok((s.get)(&self.case) / s.scale)
    }

    /// Every numeric preset key with its value, in the key's unit, in key-table order.
    fn params(&self) -> Vec<(&'static str, f64)> {
        PARAM_SPECS.iter().map(|s| (s.key, (s.get)(&self.case) / s.scale)).collect()
    }

    /// The case as a self-contained preset (every key, thesis units).
    fn to_toml(&self, header: &str) -> String {
        softswitch_core::preset::to_toml(&self.case, header)
    }

    /// A copy with more `KEY=VALUE` overrides applied after these.
    fn with_overrides(&self, overrides: Vec<String>) -> PyResult<NativeCase> {
        let mut case = self.case;
        apply_overrides(&mut case, &overrides).map_err(input_error)?;
        let mut all = self.overrides.clone();
        all.extend(overrides);
        Ok(NativeCase { preset: self.preset.clone(), file: self.file.clone(), overrides: all, case })
    }

    /// Simulate to cyclic steady state after `overrides` (e.g. `solver=adaptive`); returns the
    /// JSON report text and, when `trace`, a dict of the circuit's trace columns (last `periods`
    /// periods, sampled every `sample_interval` s; see [`trace_dict`]).
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        overrides: Vec<String>,
        trace: bool,
        sample_interval: f64,
        periods: u32,
    ) -> PyResult<(String, Option<Bound<'py, PyDict>>, Option<f64>)> {
        let mut case = self.case;
        apply_overrides(&mut case, &overrides).map_err(input_error)?;
        let mut all = self.overrides.clone();
        all.extend(overrides);
        if !(sample_interval.is_finite() && sample_interval > 0.0) {
            return Err(InputError::new_err(format!(
                "sample_interval {sample_interval}: allowed a number of seconds > 0"
            )));
        }
        if periods < 1 {
            return Err(InputError::new_err("periods 0: allowed a whole number >= 1"));
        }
        // the command line's cap on the trace length, widening the interval to fit
        let mut interval = sample_interval;
        let mut widened = None;
        let rows = periods as f64 * case.params.period / interval;
        if trace && rows > MAX_TRACE_ROWS {
            interval = periods as f64 * case.params.period / MAX_TRACE_ROWS;
            widened = Some(interval);
        }
        let run = || {
            let start = Instant::now();
            let mut rec = TraceRecorder::new(interval, periods as usize);
            let outcome = if trace { simulate_with(&case, &mut rec) } else { simulate_with(&case, &mut NoObserver) };
            (outcome, rec, start.elapsed().as_secs_f64())
        };
        let (outcome, rec, wall) = py.detach(run);
        let outcome = outcome.map_err(|e| simulation_error(py, &self.file, &e))?;
        let doc = JsonReport::new(&self.preset.name, Path::new(&self.file), &all, &case, &outcome, wall);
        let json = doc.to_json().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let columns = if trace { Some(trace_dict(py, &case, &rec.rows())?) } else { None };
        Ok((json, columns, widened))
    }

    /// Run a sweep from this case (`sweep` of the Python package); returns the columns and the
    /// `points.json` text of the rows.
    #[allow(clippy::too_many_arguments)]
    fn sweep(
        &self,
        py: Python<'_>,
        axes: Vec<(String, Vec<f64>)>,
        circuits: Option<Vec<String>>,
        only: Vec<String>,
        target_flow_duty: Option<f64>,
        target_tol: f64,
        threads: usize,
    ) -> PyResult<(Vec<String>, String)> {
        let base = sweep::base_case(&self.preset, &self.overrides).map_err(cli_error)?;
        let table = sweep_table(&self.preset, &self.file, axes, circuits)?;
        let plan = sweep::prepare(&Request {
            preset: &self.preset,
            source: &self.file,
            base: &base,
            overrides: self.overrides.clone(),
            table,
            only: &only,
            target_flow_duty,
            target_tol,
        })
        .map_err(cli_error)?;
        let run = || -> anyhow::Result<String> {
            let pool = softswitch_cli::runner::pool(threads)?;
            let points: Vec<usize> = (0..plan.total_points).collect();
            let records = sweep::compute_all(&plan, &base, &points, &pool);
            Ok(output::json_text(&output::Table::new(&plan, &records)))
        };
        let text = py.detach(run).map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?;
        Ok((plan.columns.clone(), text))
    }
}

/// The `[sweep]` table to run: one sweep named `sweep` over `axes` when given, else the preset's
/// own table (with `circuits` replacing each named sweep's circuits when given). `None` means
/// the preset's table unchanged.
fn sweep_table(
    preset: &Preset,
    file: &str,
    axes: Vec<(String, Vec<f64>)>,
    circuits: Option<Vec<String>>,
) -> PyResult<Option<(toml::Table, String)>> {
    let names = |c: Vec<String>| toml::Value::Array(c.into_iter().map(toml::Value::String).collect());
    if !axes.is_empty() {
        let mut t = toml::Table::new();
        let axes = axes
            .into_iter()
            .map(|(key, values)| {
                let mut a = toml::Table::new();
                a.insert("key".into(), toml::Value::String(key));
                a.insert("values".into(), toml::Value::Array(values.into_iter().map(toml::Value::Float).collect()));
                toml::Value::Table(a)
            })
            .collect();
        t.insert("axes".into(), toml::Value::Array(axes));
        if let Some(c) = circuits {
            t.insert("circuits".into(), names(c));
        }
        return Ok(Some((t, "sweep(axes=...)".into())));
    }
    let Some(c) = circuits else { return Ok(None) };
    let mut t = preset
        .sweep
        .clone()
        .ok_or_else(|| InputError::new_err(format!("{file}: no [sweep] table: give the axes (see docs/sweep.md)")))?;
    if t.contains_key("axes") {
        t.insert("circuits".into(), names(c));
    } else {
        for (k, v) in t.iter_mut() {
            if let (false, toml::Value::Table(s)) = (k == "set", v) {
                s.insert("circuits".into(), names(c.clone()));
            }
        }
        t.remove("circuits");
    }
    Ok(Some((t, format!("{file} (circuits=...)"))))
}

/// The trace rows as a dict of numpy arrays, one per column the case's circuit has
/// (`TraceRow::columns_for`: the passive piston's columns only with a passive soft switch, the
/// relief flow only with a relief valve, as the command line's trace CSV), in
/// `TraceRow::COLUMNS` order (SI units; `period` as whole numbers).
fn trace_dict<'py>(py: Python<'py>, case: &Case, rows: &[TraceRow]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for i in TraceRow::columns_for(&case.circuit.components()) {
        let name = TraceRow::COLUMNS[i];
        if name == "period" {
            let v: Vec<i64> = rows.iter().map(|r| r.period as i64).collect();
            d.set_item(name, PyArray1::from_vec(py, v))?;
        } else {
            let v: Vec<f64> = rows.iter().map(|r| r.values()[i]).collect();
            d.set_item(name, PyArray1::from_vec(py, v))?;
        }
    }
    Ok(d)
}

/// Load a preset file (following `extends`) and apply `KEY=VALUE` overrides, exactly as
/// `softswitch simulate PATH --set KEY=VALUE ...` does.
#[pyfunction]
fn load(path: &str, overrides: Vec<String>) -> PyResult<NativeCase> {
    let (preset, case) = softswitch_cli::load_case(Path::new(path), &overrides).map_err(cli_error)?;
    Ok(NativeCase { preset, file: path.to_string(), overrides, case })
}

/// Every preset key, as `softswitch keys` lists them: each numeric key with its unit, range, kind,
/// group, design-model default and source; the others (kind `other`) with their description.
#[pyfunction]
fn keys(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let design = Case::default();
    let out = PyList::empty(py);
    for s in PARAM_SPECS {
        let d = PyDict::new(py);
        d.set_item("key", s.key)?;
        d.set_item("unit", s.unit)?;
        d.set_item("min", s.min)?;
        d.set_item("max", s.max)?;
        d.set_item("min_exclusive", s.min_exclusive)?;
        d.set_item(
            "kind",
            match s.kind {
                Kind::Real => "real",
                Kind::Integer => "integer",
                Kind::Bool => "bool",
            },
        )?;
        d.set_item("group", format!("{:?}", s.group).to_lowercase())?;
        d.set_item("default", (s.get)(&design) / s.scale)?;
        d.set_item("allowed", s.allowed())?;
        d.set_item("doc", s.doc)?;
        out.append(d)?;
    }
    // the keys that are not numbers (circuit, solver, locked_displacement_mm, the file's own keys):
    // their line of `softswitch keys`, with no numeric range
    for (key, text) in softswitch_core::preset::key_table() {
        if spec(key).is_some() {
            continue;
        }
        let d = PyDict::new(py);
        d.set_item("key", key)?;
        d.set_item("kind", "other")?;
        d.set_item("unit", py.None())?;
        d.set_item("min", py.None())?;
        d.set_item("max", py.None())?;
        d.set_item("allowed", &text)?;
        d.set_item("doc", &text)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Every trace column and what each holds (name, description with unit); a circuit's trace has
/// those of them its components give (`TraceRow::columns_for`).
#[pyfunction]
fn trace_columns() -> Vec<(&'static str, &'static str)> {
    TraceRow::COLUMNS.iter().copied().zip(TraceRow::DOCS).collect()
}

/// The native module.
#[pymodule]
fn _softswitch(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_class::<NativeCase>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(keys, m)?)?;
    m.add_function(wrap_pyfunction!(trace_columns, m)?)?;
    Ok(())
}
