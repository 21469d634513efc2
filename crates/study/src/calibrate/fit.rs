//! The least-squares fit: residuals of the measured cases, a finite-difference Jacobian, the
//! Levenberg-Marquardt iteration (crate `levenberg-marquardt`) and the statistics of its answer.
//!
//! The parameters are fitted as fractions `u` of their bounds (0 at `min`, 1 at `max`), so that
//! one step size and one tolerance fit every key whatever its unit; a step outside the bounds is
//! clamped onto them, and a value that ends on a bound is reported as such. Every case run is a
//! pure function of the parameter values, cached by their exact bits (and journaled, so a resumed
//! calibration replays its finished runs), so the fit's path and answer do not depend on the
//! thread count.

use super::eval::{CaseRun, run_case};
use super::spec::CalibrateSpec;
use crate::runner::Stop;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::sync::Mutex;

/// Finite-difference step of the Jacobian, as a fraction of each parameter's bounds: 2 % keeps
/// the change it makes (0.1 to several points of efficiency for the thesis' uncertain keys, by
/// the singular values of docs/calibrate.md's fits) far above the scatter of the duty search and
/// of the adaptive solver (our choice).
pub const FD_STEP: f64 = 0.02;

/// Residual given to a case whose run failed (a blow-up, or a flow duty out of reach), in
/// sigmas: large enough that the fit moves away from where the model fails (our choice).
pub const FAILED_RESIDUAL: f64 = 100.0;

/// Relative tolerances of the iteration on the cost and on the step (fractions of the bounds):
/// the model's figures are not smooth below about 1e-4 of a key's range (solver and search
/// tolerances), so tighter tolerances would chase noise (our choice).
pub const TOLERANCE: f64 = 1e-4;

/// Runs every case the fits ask for, once per distinct set of parameter values.
pub struct Evaluator<'a> {
    /// The calibration.
    pub spec: &'a CalibrateSpec,
    cache: Mutex<BTreeMap<(usize, Vec<u64>), CaseRun>>,
    journal: Option<Mutex<std::fs::File>>,
    stop: Stop<'a>,
    /// Called after each batch of new runs with the number of runs in the cache.
    progress: &'a (dyn Fn(usize) + Sync),
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// A run asked for: the case and the parameter values, key units.
type Wanted = (usize, Vec<f64>);

/// One journal line: a case run at parameter values.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct JournalEntry {
    /// Case index.
    pub case: usize,
    /// Parameter values, key units.
    pub x: Vec<f64>,
    /// The run.
    pub run: CaseRun,
}

impl<'a> Evaluator<'a> {
    /// An evaluator holding the runs of `earlier` (a resumed journal's), appending new runs to
    /// `journal` if given.
    pub fn new(
        spec: &'a CalibrateSpec,
        earlier: Vec<JournalEntry>,
        journal: Option<std::fs::File>,
        stop: Stop<'a>,
        progress: &'a (dyn Fn(usize) + Sync),
    ) -> Self {
        let cache = earlier.into_iter().map(|e| ((e.case, bits(&e.x)), e.run)).collect();
        Evaluator { spec, cache: Mutex::new(cache), journal: journal.map(Mutex::new), stop, progress }
    }

    /// The interruption of a calibration stopped by its caller: the runs in the cache (the
    /// caller fills in the output folder).
    pub fn interrupted(&self) -> crate::runner::Interrupted {
        crate::runner::Interrupted {
            out: std::path::PathBuf::new(),
            finished: self.runs(),
            total: 0,
            what: "case runs",
        }
    }

    /// Distinct runs made or replayed so far.
    pub fn runs(&self) -> usize {
        self.cache.lock().map_or(0, |c| c.len())
    }

    /// Every run in the cache, in (case, parameter bits) order.
    pub fn all_runs(&self) -> Vec<CaseRun> {
        self.cache.lock().map(|c| c.values().cloned().collect()).unwrap_or_default()
    }

    /// The runs of `wanted`, in order; those not cached yet run in parallel, each case's
    /// flow-duty search starting at the duty found for it at `memory` (parameter values whose
    /// runs are cached; `None` or not cached: the case's own command duty). The fit passes the point its last Jacobian was taken at, a function of the
    /// iteration's path alone, so a resumed or rerun calibration starts every search alike.
    pub fn get(&self, wanted: &[Wanted], memory: Option<&[f64]>) -> Result<Vec<CaseRun>, crate::runner::Interrupted> {
        let missing: Vec<(&Wanted, Option<f64>)> = {
            let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            let mut seen = std::collections::BTreeSet::new();
            let known = |i: usize| memory.and_then(|m| cache.get(&(i, bits(m)))).filter(|r| r.ok()).map(|r| r.duty);
            wanted
                .iter()
                .filter(|(i, x)| !cache.contains_key(&(*i, bits(x))) && seen.insert((*i, bits(x))))
                .map(|w| (w, known(w.0)))
                .collect()
        };
        if !missing.is_empty() {
            let fresh: Vec<CaseRun> =
                missing.par_iter().map(|((i, x), m)| run_case(self.spec, *i, x, self.stop, *m)).collect();
            if (self.stop)() {
                return Err(self.interrupted());
            }
            let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            for (((i, x), _), run) in missing.into_iter().zip(fresh) {
                if let Some(j) = &self.journal {
                    let line = serde_json::to_string(&JournalEntry { case: *i, x: x.clone(), run: run.clone() })
                        .unwrap_or_default();
                    if let Ok(mut f) = j.lock() {
                        let _ = writeln!(f, "{line}");
                    }
                }
                cache.insert((*i, bits(x)), run);
            }
            let n = cache.len();
            drop(cache);
            (self.progress)(n);
        }
        let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        Ok(wanted.iter().map(|(i, x)| cache[&(*i, bits(x))].clone()).collect())
    }
}

/// What a residual measures.
#[derive(Clone, Debug, PartialEq)]
pub struct ResidualOf {
    /// Case index.
    pub case: usize,
    /// "efficiency", "spike", or a series column's name.
    pub quantity: String,
}

/// The residuals of the included cases, in sigmas: efficiency (model minus measured, points,
/// over `efficiency_sigma_pct`), spike (MPa over `spike_sigma_mpa`), then every fitted sample of
/// each included case's time series. A failed run gives [`FAILED_RESIDUAL`] in each of its slots.
pub fn residuals<'r>(
    spec: &CalibrateSpec,
    include: &[bool],
    run: &dyn Fn(usize) -> &'r CaseRun,
) -> (Vec<f64>, Vec<ResidualOf>) {
    let mut r = Vec::new();
    let mut of = Vec::new();
    for (i, c) in spec.cases.iter().enumerate().filter(|(i, _)| include[*i]) {
        let run = run(i);
        if let (Some(e), true) = (c.efficiency_pct, spec.efficiency_sigma_pct > 0.0) {
            r.push(if run.ok() { (run.efficiency * 100.0 - e) / spec.efficiency_sigma_pct } else { FAILED_RESIDUAL });
            of.push(ResidualOf { case: i, quantity: "efficiency".into() });
        }
        if let (Some(s), true) = (c.spike_mpa, spec.spike_sigma_mpa > 0.0) {
            r.push(match (run.ok(), run.spike_pa) {
                (true, Some(p)) => (p * 1e-6 - s) / spec.spike_sigma_mpa,
                _ => FAILED_RESIDUAL,
            });
            of.push(ResidualOf { case: i, quantity: "spike".into() });
        }
        let mine = spec.series.iter().filter(|s| s.case == i);
        for (k, s) in mine.enumerate() {
            for (c, (sig, sigma, values)) in s.columns.iter().enumerate() {
                let (name, scale) = super::spec::SIGNALS[*sig];
                let model = run.series.get(k).and_then(|m| m.get(c));
                for (j, v) in values.iter().enumerate() {
                    r.push(match model.and_then(|m| m.get(j)) {
                        Some(m) if run.ok() => (m - v) / scale / sigma,
                        _ => FAILED_RESIDUAL,
                    });
                    of.push(ResidualOf { case: i, quantity: name.to_string() });
                }
            }
        }
    }
    (r, of)
}

/// The parameter values (key units) at fractions `u` of the bounds.
pub fn values(spec: &CalibrateSpec, u: &[f64]) -> Vec<f64> {
    spec.parameters.iter().zip(u).map(|(p, u)| p.value(*u)).collect()
}

/// A finished fit.
#[derive(Clone, Debug)]
pub struct Fit {
    /// Fractions of the bounds.
    pub u: Vec<f64>,
    /// Values, key units.
    pub x: Vec<f64>,
    /// Residuals at the answer, sigmas.
    pub residuals: Vec<f64>,
    /// Jacobian of the residuals over `u` at the answer (rows: residuals).
    pub jacobian: DMatrix<f64>,
    /// Why the iteration stopped.
    pub termination: String,
    /// Whether the crate counts that a success.
    pub converged: bool,
    /// Residual evaluations of the iteration (each a run of every included case).
    pub evaluations: usize,
}

impl Fit {
    /// Sum of squared residuals.
    pub fn cost(&self) -> f64 {
        self.residuals.iter().map(|r| r * r).sum()
    }
}

struct Problem<'e, 'a> {
    ev: &'e Evaluator<'a>,
    include: Vec<bool>,
    u: DVector<f64>,
    evaluations: std::cell::Cell<usize>,
    failed: std::cell::Cell<bool>,
    /// The parameter values (key units) the last Jacobian was taken at: where every later
    /// run's duty search starts (the memory of [`Evaluator::get`]).
    base: std::cell::RefCell<Option<Vec<f64>>>,
}

impl Problem<'_, '_> {
    fn cases(&self) -> Vec<usize> {
        (0..self.include.len()).filter(|i| self.include[*i]).collect()
    }

    fn residuals_at(&self, u: &[f64]) -> Option<Vec<f64>> {
        let spec = self.ev.spec;
        let x = values(spec, u);
        let wanted: Vec<(usize, Vec<f64>)> = self.cases().into_iter().map(|i| (i, x.clone())).collect();
        let Ok(runs) = self.ev.get(&wanted, self.base.borrow().as_deref()) else {
            self.failed.set(true);
            return None;
        };
        let by_case: BTreeMap<usize, CaseRun> = wanted.iter().map(|w| w.0).zip(runs).collect();
        Some(residuals(spec, &self.include, &|i| &by_case[&i]).0)
    }

    /// Forward differences (backward at the upper bound) of [`FD_STEP`], every column's runs at once.
    fn jacobian_at(&self, u: &[f64]) -> Option<DMatrix<f64>> {
        let spec = self.ev.spec;
        let n = u.len();
        let shifted: Vec<(Vec<f64>, f64)> = (0..n)
            .map(|j| {
                let mut v = u.to_vec();
                let h = if u[j] + FD_STEP <= 1.0 { FD_STEP } else { -FD_STEP };
                v[j] = u[j] + h;
                (v, h)
            })
            .collect();
        // the base point's runs first (usually cached by the residuals already), then every
        // shifted point's in one parallel batch, their duty searches starting at the base's
        let x_base = values(spec, u);
        let at_base: Vec<Wanted> = self.cases().into_iter().map(|i| (i, x_base.clone())).collect();
        if self.ev.get(&at_base, self.base.borrow().as_deref()).is_err() {
            self.failed.set(true);
            return None;
        }
        *self.base.borrow_mut() = Some(x_base.clone());
        let mut wanted: Vec<Wanted> = Vec::new();
        for v in shifted.iter().map(|s| s.0.clone()) {
            let x = values(spec, &v);
            wanted.extend(self.cases().into_iter().map(|i| (i, x.clone())));
        }
        if self.ev.get(&wanted, Some(&x_base)).is_err() {
            self.failed.set(true);
            return None;
        }
        let base = self.residuals_at(u)?;
        let mut jac = DMatrix::zeros(base.len(), n);
        for (j, (v, h)) in shifted.iter().enumerate() {
            let r = self.residuals_at(v)?;
            for k in 0..base.len() {
                jac[(k, j)] = (r[k] - base[k]) / h;
            }
        }
        Some(jac)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, '_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.u = x.map(|v| v.clamp(0.0, 1.0));
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.evaluations.set(self.evaluations.get() + 1);
        self.residuals_at(self.u.as_slice()).map(DVector::from_vec)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.jacobian_at(self.u.as_slice())
    }
}

/// Fit the parameters to the included cases from `start` (fractions of the bounds), at most
/// `spec.max_evaluations` residual evaluations. `Err` only when the caller's stop interrupted it.
pub fn fit(ev: &Evaluator, include: &[bool], start: &[f64]) -> Result<Fit, crate::runner::Interrupted> {
    let n = start.len();
    let problem = Problem {
        ev,
        include: include.to_vec(),
        u: DVector::from_column_slice(start),
        evaluations: std::cell::Cell::new(0),
        failed: std::cell::Cell::new(false),
        base: std::cell::RefCell::new(None),
    };
    let patience = ev.spec.max_evaluations.div_ceil(n + 1).max(1);
    let lm =
        LevenbergMarquardt::new().with_ftol(TOLERANCE).with_xtol(TOLERANCE).with_stepbound(1.0).with_patience(patience);
    let (problem, report) = lm.minimize(problem);
    let interrupted = || ev.interrupted();
    if problem.failed.get() {
        return Err(interrupted());
    }
    let u: Vec<f64> = problem.u.iter().copied().collect();
    let residuals = problem.residuals_at(&u).ok_or_else(interrupted)?;
    let jacobian = problem.jacobian_at(&u).ok_or_else(interrupted)?;
    Ok(Fit {
        x: values(ev.spec, &u),
        u,
        residuals,
        jacobian,
        termination: format!("{:?}", report.termination),
        converged: report.termination.was_successful(),
        evaluations: problem.evaluations.get(),
    })
}

/// The statistics of a fit from its Jacobian: each parameter's standard error (key units) and
/// the singular values of the Jacobian over the fractions of the bounds, with their directions.
#[derive(Clone, Debug)]
pub struct Statistics {
    /// Residual variance factor s^2 = cost / (m - n), or 1 when m <= n (the sigmas as given).
    pub variance_factor: f64,
    /// Degrees of freedom m - n.
    pub dof: i64,
    /// Standard error of each parameter, key units (infinite where the data do not pin it).
    pub std_error: Vec<f64>,
    /// Singular values, largest first.
    pub singular_values: Vec<f64>,
    /// The right singular vector of each singular value (over the parameters' fractions).
    pub directions: Vec<Vec<f64>>,
}

/// Singular values below this fraction of the largest count as zero (the data do not pin that
/// combination; our choice, the usual 1e-10 of a double's relative precision with margin).
pub const RANK_TOLERANCE: f64 = 1e-10;

/// The statistics of `fit` (covariance s^2 (J^T J)^-1 from the singular value decomposition).
pub fn statistics(spec: &CalibrateSpec, fit: &Fit) -> Statistics {
    let (m, n) = fit.jacobian.shape();
    let dof = m as i64 - n as i64;
    let variance_factor = if dof > 0 { fit.cost() / dof as f64 } else { 1.0 };
    let svd = fit.jacobian.clone().svd(false, true);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
    let v_t = svd.v_t.unwrap_or_else(|| DMatrix::zeros(0, n));
    let largest = order.first().map_or(0.0, |k| svd.singular_values[*k]);
    let mut std_error = vec![0.0; n];
    for (j, se) in std_error.iter_mut().enumerate() {
        let mut var_u = 0.0;
        for k in 0..svd.singular_values.len() {
            let s = svd.singular_values[k];
            if s <= RANK_TOLERANCE * largest || s == 0.0 {
                if v_t[(k, j)].abs() > 1e-12 {
                    var_u = f64::INFINITY;
                }
                continue;
            }
            var_u += (v_t[(k, j)] / s).powi(2);
        }
        let range = spec.parameters[j].max - spec.parameters[j].min;
        *se = (variance_factor * var_u).sqrt() * range;
    }
    // a parameter the Jacobian does not see at all (a zero column) is not pinned either
    for (j, se) in std_error.iter_mut().enumerate() {
        if fit.jacobian.column(j).iter().all(|v| *v == 0.0) {
            *se = f64::INFINITY;
        }
    }
    Statistics {
        variance_factor,
        dof,
        std_error,
        singular_values: order.iter().map(|k| svd.singular_values[*k]).collect(),
        directions: order.iter().map(|k| (0..n).map(|j| v_t[(*k, j)]).collect()).collect(),
    }
}
