//! `softswitch._softswitch`: the native half of the `softswitch` Python package.
//!
//! Everything here reuses the study engine the command line runs: presets are loaded and
//! overridden by `softswitch_study::load_case` (the `--set` rules), reports are the
//! `softswitch simulate --json` document (`softswitch_study::report::JsonReport`), traces come
//! from the core's `TraceRecorder`, and sweeps are planned by `softswitch_study::sweep::prepare`
//! and run by `softswitch_study::sweep::compute_until`, whose rows are the `points.json` rows;
//! robustness studies and design searches are `softswitch_study::robust::run_until` and
//! `softswitch_study::optimize::run_until`, writing the command line's folder (its plots drawn by
//! `softswitch-plot`, as the command line draws them). The pure-Python
//! half (`python/softswitch/__init__.py`) holds the documented API, keyword overrides and the
//! optional pandas conversion. Long computations run with the GIL released.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use softswitch_core::RunReport;
use softswitch_core::keys::{PARAM_SPECS, spec};
use softswitch_core::params::Kind;
use softswitch_core::preset::{Preset, apply_overrides};
use softswitch_core::simulate::{NoObserver, Observer, Outcome, Sample, simulate_with};
use softswitch_core::trace::{TraceRecorder, TraceRow};
use softswitch_core::{Case, Error};
use softswitch_study::report::{JsonReport, MAX_TRACE_ROWS};
use softswitch_study::sweep::{self, Request, output};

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

/// Map an error of the study engine by its kind ([`softswitch_study::StudyError::kind`]): bad
/// input is an `InputError`, anything else a failed run.
fn cli_error(e: softswitch_study::StudyError) -> PyErr {
    let msg = format!("{e:#}");
    if e.kind() == softswitch_study::ErrorKind::BadInput {
        InputError::new_err(msg)
    } else {
        SimulationError::new_err(msg)
    }
}

/// How often the interpreter's signal handlers run while a computation is under way: a Ctrl-C
/// stops it within about this, plus the time the workers take to notice (milliseconds).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Run `work` on its own thread while this one, detached from the interpreter, runs Python's
/// signal handlers every [`SIGNAL_POLL`] (they run only on the main thread, with the GIL). When
/// a handler raises (Ctrl-C: `KeyboardInterrupt`), `stop` is set for `work` to notice; the
/// result of `work` comes back with that exception, to be raised once the work has wound down.
fn interruptible<T: Send>(py: Python<'_>, stop: &AtomicBool, work: impl FnOnce() -> T + Send) -> (T, Option<PyErr>) {
    py.detach(|| {
        std::thread::scope(|s| {
            let (done, finished) = mpsc::channel::<()>();
            let worker = s.spawn(move || {
                let out = work();
                // the receiver outlives the worker: a send cannot fail while it waits
                let _ = done.send(());
                out
            });
            let mut raised = None;
            while let Err(mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(SIGNAL_POLL) {
                if raised.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    stop.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
            match worker.join() {
                Ok(out) => (out, raised),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    })
}

/// An observer that also asks the run to stop once `stop` is set (see [`interruptible`]).
struct Stoppable<'a, O> {
    inner: O,
    stop: &'a AtomicBool,
}

impl<O: Observer> Observer for Stoppable<'_, O> {
    #[inline]
    fn observe(&mut self, sample: &Sample) {
        self.inner.observe(sample);
    }
    fn period_done(&mut self, period: u32, report: &RunReport) {
        self.inner.period_done(period, report);
    }
    fn sample_interval(&self) -> Option<f64> {
        self.inner.sample_interval()
    }
    fn stop_requested(&mut self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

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
                // the circuit's state components by their names (`p_switch`, `x_piston`, ...)
                for (k, x) in state.names.iter().zip(state.state.as_slice()) {
                    d.set_item(k.to_string(), *x)?;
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
    /// "dual", "check-valve", "relief" or "accumulator").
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
    /// JSON report text, when `trace` a dict of the circuit's trace columns (the last `periods`
    /// periods the run has, sampled every `sample_interval` s; see [`trace_dict`]), and the
    /// interval the trace was widened to, if it was. Ctrl-C stops the run (see [`interruptible`]).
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
        // as `simulate --sample-interval-us`: a longer interval leaves periods without a row
        if trace && sample_interval > case.params.period {
            return Err(InputError::new_err(format!(
                "sample_interval {sample_interval}: allowed 0 < sample_interval <= {} (the period, s): the trace \
                 needs at least one row per period",
                case.params.period
            )));
        }
        let stop = AtomicBool::new(false);
        let run = || -> Result<(Outcome, Option<TraceRecorder>, Option<f64>, f64), Error> {
            let plain = || Stoppable { inner: NoObserver, stop: &stop };
            if !trace {
                let start = Instant::now();
                let o = simulate_with(&case, &mut plain())?;
                return Ok((o, None, None, start.elapsed().as_secs_f64()));
            }
            // The command line's cap on the trace length, widening the interval to fit the
            // periods the trace holds: at most `max_periods`, fewer when the run reaches steady
            // state sooner. When the cap could bite, a run without a trace says how many there
            // are (the same run: the trace only watches).
            let period = case.params.period;
            let mut keep = periods.min(case.settings.max_periods);
            if f64::from(keep) * period / sample_interval > MAX_TRACE_ROWS {
                keep = periods.min(simulate_with(&case, &mut plain())?.report.periods_simulated);
            }
            let (interval, widened) = match f64::from(keep) * period / sample_interval {
                rows if rows > MAX_TRACE_ROWS => {
                    let wide = f64::from(keep) * period / MAX_TRACE_ROWS;
                    (wide, Some(wide))
                }
                _ => (sample_interval, None),
            };
            let start = Instant::now();
            let mut obs = Stoppable { inner: TraceRecorder::new(interval, keep as usize), stop: &stop };
            let o = simulate_with(&case, &mut obs)?;
            Ok((o, Some(obs.inner), widened, start.elapsed().as_secs_f64()))
        };
        let (outcome, raised) = interruptible(py, &stop, run);
        if let Some(e) = raised {
            // the simulated time the run stopped at, or None if it ended before it could stop
            let t = match &outcome {
                Err(Error::Interrupted { t }) => Some(*t),
                _ => None,
            };
            e.value(py).setattr("t", t)?;
            return Err(e);
        }
        let (outcome, rec, widened, wall) = outcome.map_err(|e| simulation_error(py, &self.file, &e))?;
        let doc = JsonReport::new(&self.preset.name, Path::new(&self.file), &all, &case, &outcome, wall);
        let json = doc.to_json().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let columns = match rec {
            Some(rec) => Some(trace_dict(py, &case, &rec.rows())?),
            None => None,
        };
        Ok((json, columns, widened))
    }

    /// Run a sweep from this case (`sweep` of the Python package); returns the columns, the
    /// `points.json` text of the rows finished and, when Ctrl-C (or another signal handler's
    /// exception) stopped it before the end, that exception, for the caller to raise.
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
    ) -> PyResult<(Vec<String>, String, Option<Py<pyo3::exceptions::PyBaseException>>)> {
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
        let stop = AtomicBool::new(false);
        let run = || -> Result<String, softswitch_study::StudyError> {
            let pool = softswitch_study::runner::pool(threads)?;
            let points: Vec<usize> = (0..plan.total_points).collect();
            let records = sweep::compute_until(&plan, &base, &points, &pool, &|| stop.load(Ordering::Relaxed));
            Ok(output::json_text(&output::Table::new(&plan, &records)))
        };
        let (text, raised) = interruptible(py, &stop, run);
        let text = text.map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?;
        Ok((plan.columns.clone(), text, raised.map(|e| e.into_value(py))))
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
/// relief flow only with a relief valve, the accumulator's pressure and inlet flow only with an
/// accumulator, as the command line's trace CSV), in
/// `TraceRow::COLUMNS` order (SI units; `period` as whole numbers).
fn trace_dict<'py>(py: Python<'py>, case: &Case, rows: &[TraceRow]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for i in TraceRow::columns_for_case(case) {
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
    let (preset, case) = softswitch_study::load_case(Path::new(path), &overrides).map_err(cli_error)?;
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

/// Threads the machine can run at once (`std::thread::available_parallelism`, 1 if unknown):
/// the most a sweep uses.
#[pyfunction]
fn available_parallelism() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Run a study (`run`: `robust::run_until` or `optimize::run_until`) inside [`interruptible`]:
/// the output folder, and the exception to raise when Ctrl-C (or another signal handler) stopped
/// it, with `out`, `finished` and `total` attributes (`finished` and `total` None when the study
/// ended, its files written, before it noticed). A failed study raises its error (an
/// `InputError` for bad input).
fn run_study(
    py: Python<'_>,
    run: impl FnOnce(softswitch_study::runner::Stop) -> Result<std::path::PathBuf, softswitch_study::StudyError> + Send,
) -> PyResult<(String, Option<Py<pyo3::exceptions::PyBaseException>>)> {
    let stop = AtomicBool::new(false);
    let (result, raised) = interruptible(py, &stop, || run(&|| stop.load(Ordering::Relaxed)));
    let Some(e) = raised else {
        return result.map(|out| (out.display().to_string(), None)).map_err(cli_error);
    };
    let v = e.value(py);
    let out = match &result {
        Ok(out) => {
            v.setattr("finished", py.None())?;
            v.setattr("total", py.None())?;
            Some(out.clone())
        }
        Err(err) => match err
            .downcast_ref::<softswitch_study::runner::Interrupted>()
            .filter(|_| err.kind() == softswitch_study::ErrorKind::Interrupted)
        {
            Some(i) => {
                v.setattr("finished", i.finished)?;
                v.setattr("total", i.total)?;
                Some(i.out.clone())
            }
            None => {
                v.setattr("finished", py.None())?;
                v.setattr("total", py.None())?;
                None
            }
        },
    };
    v.setattr("out", out.map(|o| o.display().to_string()))?;
    let folder = match result {
        Ok(out) => out.display().to_string(),
        Err(_) => String::new(),
    };
    Ok((folder, Some(e.into_value(py))))
}

/// `softswitch robust PATH ...` (the command line's `robust::run_until`, quiet unless
/// `progress`): the output folder, whether the study has a wear curve (so `wear.csv` is its
/// own), and the exception to raise when Ctrl-C stopped it (see [`run_study`]).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn robust(
    py: Python<'_>,
    path: &str,
    window: Option<String>,
    draws: Option<usize>,
    seed: Option<u32>,
    out: Option<String>,
    threads: usize,
    resume: bool,
    overrides: Vec<String>,
    progress: bool,
) -> PyResult<(String, bool, Option<Py<pyo3::exceptions::PyBaseException>>)> {
    let args = softswitch_study::robust::Args {
        preset: path.into(),
        draws,
        seed,
        out: out.map(Into::into),
        threads: (threads > 0).then_some(threads),
        resume,
        quiet: !progress,
        window: window.map(Into::into),
        set: overrides,
        solver: softswitch_study::SolverArgs::default(),
        // shards are for a cluster's job array (`softswitch robust --shard`, then `merge`)
        shard: None,
    };
    // the study as the run loads it (cheap): bad input is raised before any work starts
    let wear = softswitch_study::robust::load(&args).map_err(cli_error)?.spec.wear.is_some();
    let (folder, raised) =
        run_study(py, |stop| softswitch_study::robust::run_until(&args, stop, &softswitch_plot::Plots))?;
    Ok((folder, wear, raised))
}

/// `softswitch optimize PATH ...` (the command line's `optimize::run_until`, quiet unless
/// `progress`): the output folder and the exception to raise when Ctrl-C stopped it (see
/// [`run_study`]).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn optimize(
    py: Python<'_>,
    path: &str,
    budget: Option<usize>,
    seed: Option<u64>,
    method: &str,
    out: Option<String>,
    threads: usize,
    resume: bool,
    recheck: bool,
    overrides: Vec<String>,
    progress: bool,
) -> PyResult<(String, Option<Py<pyo3::exceptions::PyBaseException>>)> {
    use softswitch_study::optimize::Method;
    let method = match method {
        "cmaes" => Method::Cmaes,
        "compass" => Method::Compass,
        m => return Err(InputError::new_err(format!("method={m:?}: allowed \"cmaes\" or \"compass\""))),
    };
    let args = softswitch_study::optimize::Args {
        preset: path.into(),
        out: out.map(Into::into),
        budget,
        seed,
        method,
        threads: (threads > 0).then_some(threads),
        resume,
        no_recheck: !recheck,
        set: overrides,
        quiet: !progress,
        solver: softswitch_study::SolverArgs::default(),
    };
    // a comparison of circuits writes architectures.md and a folder per circuit, not one search's files
    // (a file that cannot be read or parsed is left to the run, which says so as the command line does)
    let circuits = std::fs::read_to_string(path)
        .ok()
        .and_then(|text| softswitch_study::optimize::spec::circuit_tables(path, &text).ok())
        .unwrap_or_default();
    if !circuits.is_empty() {
        return Err(InputError::new_err(format!(
            "{path} compares circuits ([optimize.circuit.NAME] tables: {}): run it with `softswitch optimize {path}`, \
             or optimize one circuit's file from Python",
            circuits.join(", ")
        )));
    }
    run_study(py, |stop| softswitch_study::optimize::run_until(&args, stop, &softswitch_plot::Plots))
}

/// `softswitch calibrate PATH ...` (the command line's `calibrate::run_until`, quiet unless
/// `progress`): the output folder and the exception to raise when Ctrl-C stopped it (see
/// [`run_study`]).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn calibrate(
    py: Python<'_>,
    path: &str,
    out: Option<String>,
    threads: usize,
    resume: bool,
    leave_out: Vec<String>,
    leave_one_out: bool,
    protocol: Option<String>,
    spike_sigma_mpa: Option<f64>,
    overrides: Vec<String>,
    progress: bool,
) -> PyResult<(String, Option<Py<pyo3::exceptions::PyBaseException>>)> {
    use softswitch_study::calibrate::spec::Protocol;
    let protocol = match protocol.as_deref() {
        None => None,
        Some(p) => Some(Protocol::from_name(p).ok_or_else(|| {
            InputError::new_err(format!("protocol={p:?}: allowed None (the file's), \"flow-duty\" or \"command-duty\""))
        })?),
    };
    let args = softswitch_study::calibrate::Args {
        file: path.into(),
        out: out.map(Into::into),
        threads: (threads > 0).then_some(threads),
        resume,
        leave_out,
        no_leave_one_out: !leave_one_out,
        quiet: !progress,
        set: overrides,
        protocol,
        spike_sigma_mpa,
    };
    run_study(py, |stop| softswitch_study::calibrate::run_until(&args, stop, &softswitch_plot::Plots))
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
    m.add_function(wrap_pyfunction!(available_parallelism, m)?)?;
    m.add_function(wrap_pyfunction!(robust, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    Ok(())
}
