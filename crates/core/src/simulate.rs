//! Runs a case period after period to cyclic steady state with the solver its settings choose:
//! the thesis Euler solver (default) or the adaptive solver ([`crate::solver::adaptive`]).

use crate::error::Error;
use crate::metrics::{CycleReport, PeriodAccumulator, StepRecord};
use crate::model::{Eval, Model};
use crate::params::{Case, Solver};
use crate::solver::{SolveStats, adaptive, euler};
use crate::state::State;

/// One step as seen by an [`Observer`].
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// Zero-based index of the period the step belongs to.
    pub period: u32,
    /// Time at the end of the step, s.
    pub t: f64,
    /// Phase within the period at the end of the step, s.
    pub phase: f64,
    /// Whether the load command is on.
    pub load_command: bool,
    /// State at the end of the step.
    pub state: &'a State,
    /// Areas and flows used during the step.
    pub eval: &'a Eval,
}

/// Receives every step of a run (e.g. to write a decimated trace).
pub trait Observer {
    /// Called after each step.
    fn observe(&mut self, sample: &Sample);
    /// Called when a period ends, with its report (run-level fields not yet filled in).
    fn period_done(&mut self, _period: u32, _report: &CycleReport) {}
    /// For variable-step solvers: the interval, s, at which this observer wants samples. With
    /// `Some(dt)` the adaptive solver calls [`Observer::observe`] at every multiple of `dt`
    /// (interpolating its steps) instead of at its own steps; the thesis solver ignores it.
    fn sample_interval(&self) -> Option<f64> {
        None
    }
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    #[inline(always)]
    fn observe(&mut self, _sample: &Sample) {}
}

/// The result of a run: the last period's report and the work done.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Report of the last simulated period.
    pub report: CycleReport,
    /// The previous period's report (for convergence checks).
    pub previous: Option<CycleReport>,
    /// Work counters.
    pub stats: SolveStats,
    /// State at the end of the run.
    pub final_state: State,
}

/// Simulate a case to cyclic steady state with the solver of `case.settings.solver`.
pub fn simulate(case: &Case) -> Result<Outcome, Error> {
    simulate_with(case, &mut NoObserver)
}

/// Simulate a case to cyclic steady state with the solver of `case.settings.solver`, showing
/// every step to `obs` (the adaptive solver shows its variable steps).
pub fn simulate_with<O: Observer>(case: &Case, obs: &mut O) -> Result<Outcome, Error> {
    match case.settings.solver {
        Solver::Euler => simulate_euler(case, obs),
        Solver::Adaptive => adaptive::simulate_with(case, &adaptive::Options::from_case(case), obs),
    }
}

/// Simulate a case to cyclic steady state with the thesis solver (whatever the settings say).
pub fn simulate_euler<O: Observer>(case: &Case, obs: &mut O) -> Result<Outcome, Error> {
    let model = Model::new(case)?;
    let dt = case.settings.time_step;
    let tol = case.settings.steady_tolerance;
    let max_periods = case.settings.max_periods;
    let mut y = model.initial_state();
    let clock = Clock::new(case.params.period, dt);
    let mut n: u64 = 0;
    let mut period: u32 = 0;
    let mut acc = PeriodAccumulator::new(&model, &y);
    let first = model.eval(&y).areas;
    let mut prev_open = (first.load_port > 0.0, first.tank_port > 0.0);
    let mut stats = SolveStats::default();
    let mut previous: Option<CycleReport> = None;
    loop {
        let phase_start = clock.phase(n);
        let out = euler::step(&model, phase_start, dt, &y);
        let t_end = (n + 1) as f64 * dt;
        n += 1;
        model.check(t_end, &out.next)?;
        let wrapped = clock.period_ends(n);
        let phase_in = if wrapped { case.params.period } else { clock.phase(n) };
        acc.add(
            &model,
            &StepRecord {
                phase_end: phase_in,
                dt,
                before: &y,
                after: &out.next,
                eval: &out.eval,
                motion: out.motion,
                compliance: out.compliance,
                dp_unclamped: out.dp_unclamped,
                stop_energy: out.stop_energy,
                clamped: out.clamped.0 || out.clamped.1,
                prev_open,
            },
        );
        prev_open = (out.eval.areas.load_port > 0.0, out.eval.areas.tank_port > 0.0);
        y = out.next;
        obs.observe(&Sample {
            period,
            t: t_end,
            phase: phase_in,
            load_command: model.c.schedule.load_command(phase_start),
            state: &y,
            eval: &out.eval,
        });
        if !wrapped {
            continue;
        }
        // period boundary
        let mut rep = acc.finish(&model, &y);
        stats.steps = n;
        stats.rhs_evals = n;
        rep.periods_simulated = period + 1;
        rep.steps = n;
        obs.period_done(period, &rep);
        let steady = is_steady(&rep, previous.as_ref(), tol);
        period += 1;
        if steady || period >= max_periods {
            rep.steady_state_reached = steady;
            return Ok(Outcome { report: rep, previous, stats, final_state: y });
        }
        previous = Some(rep);
        acc = PeriodAccumulator::new(&model, &y);
    }
}

/// The cyclic-steady-state criterion (model-notes): efficiency and flow duty changed by less than
/// `tol` since the previous period.
pub fn is_steady(report: &CycleReport, previous: Option<&CycleReport>, tol: f64) -> bool {
    previous.is_some_and(|p| {
        libm::fabs(report.efficiency - p.efficiency) < tol && libm::fabs(report.flow_duty - p.flow_duty) < tol
    })
}

/// Maps step numbers to phases within the period. When T/dt is a whole number N (to 1e-9), each
/// period is exactly N steps and phase = (n mod N) dt, so period boundaries never drift; otherwise
/// phase = (n dt) mod T.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    period: f64,
    dt: f64,
    steps_per_period: Option<u64>,
}

impl Clock {
    /// A clock for period `period` and step `dt`.
    pub fn new(period: f64, dt: f64) -> Self {
        let r = period / dt;
        let n = libm::round(r);
        let exact = n >= 1.0 && libm::fabs(r - n) <= 1e-9 * n;
        Clock { period, dt, steps_per_period: if exact { Some(n as u64) } else { None } }
    }

    /// Phase at the start of step `n` (time n dt).
    #[inline]
    pub fn phase(&self, n: u64) -> f64 {
        match self.steps_per_period {
            Some(m) => (n % m) as f64 * self.dt,
            None => libm::fmod(n as f64 * self.dt, self.period),
        }
    }

    /// Whether time n dt is a period boundary (n > 0), i.e. step n-1 closed a period.
    #[inline]
    pub fn period_ends(&self, n: u64) -> bool {
        match self.steps_per_period {
            Some(m) => n % m == 0,
            None => self.phase(n) < self.phase(n - 1),
        }
    }
}
