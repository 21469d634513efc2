//! Runs a case period after period to cyclic steady state with the solver its settings choose:
//! the thesis Euler solver (default) or the adaptive solver ([`crate::solver::adaptive`]).

use crate::error::Error;
use crate::metrics::{CycleReport, PeriodAccumulator, StepRecord};
use crate::model::{Eval, Model};
use crate::params::{Case, Solver};
use crate::solver::{SolveStats, adaptive, euler};
use crate::state::State;
use crate::steady;
use crate::validity::{self, SolverEvidence};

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
    /// Called when a period ends, with its report (steady-state fields filled in, validity not).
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

/// Simulate a case to cyclic steady state with the thesis solver (whatever the settings say),
/// with the step-halving check of [`crate::validity::Check::EulerStep`].
pub fn simulate_euler<O: Observer>(case: &Case, obs: &mut O) -> Result<Outcome, Error> {
    simulate_euler_checked(case, obs, true)
}

/// [`simulate_euler`], with the step-halving check only if `step_check`: the converged reference
/// (Euler at 0.1 us) leaves it out, being checked against a run at half its step instead.
pub fn simulate_euler_checked<O: Observer>(case: &Case, obs: &mut O, step_check: bool) -> Result<Outcome, Error> {
    let model = Model::new(case)?;
    let dt = case.settings.time_step;
    let mut run = EulerRun::new(&model, dt, &model.initial_state());
    let mut periods = Periods::new(&model, &run.y);
    let mut stats = SolveStats::default();
    loop {
        let acc = run.period(periods.period(), obs)?;
        let rep = acc.finish(&model, &run.y);
        stats.steps = run.n;
        stats.rhs_evals = run.n;
        if let Some(done) = periods.close(rep, &run.y, run.n, obs) {
            let mut evidence = SolverEvidence::default();
            if step_check {
                let (error, steps) = euler_step_error(&model, &done.start, dt, &done.report);
                evidence.euler_step_error = Some(error);
                stats.check_steps = steps;
            }
            return Ok(done.into_outcome(&model, &evidence, stats, run.y));
        }
    }
}

/// The thesis solver's march through time: step count, state and port openings of the last step.
struct EulerRun<'m> {
    model: &'m Model,
    clock: Clock,
    dt: f64,
    n: u64,
    y: State,
    prev_open: (bool, bool),
}

impl<'m> EulerRun<'m> {
    fn new(model: &'m Model, dt: f64, y: &State) -> Self {
        let first = model.eval(y).areas;
        EulerRun {
            model,
            clock: Clock::new(model.c.schedule.period, dt),
            dt,
            n: 0,
            y: *y,
            prev_open: (first.load_port > 0.0, first.tank_port > 0.0),
        }
    }

    /// Step to the end of the current period, showing every step to `obs`; the period's sums.
    fn period<O: Observer>(&mut self, period: u32, obs: &mut O) -> Result<PeriodAccumulator, Error> {
        let model = self.model;
        let (dt, period_len) = (self.dt, model.c.schedule.period);
        let mut acc = PeriodAccumulator::new(model, &self.y);
        loop {
            let phase_start = self.clock.phase(self.n);
            let out = euler::step(model, phase_start, dt, &self.y);
            self.n += 1;
            let t_end = self.n as f64 * dt;
            model.check(t_end, &out.next)?;
            let wrapped = self.clock.period_ends(self.n);
            let phase_in = if wrapped { period_len } else { self.clock.phase(self.n) };
            acc.add(
                model,
                &StepRecord {
                    phase_end: phase_in,
                    dt,
                    before: &self.y,
                    after: &out.next,
                    eval: &out.eval,
                    motion: out.motion,
                    compliance: out.compliance,
                    dp_unclamped: out.dp_unclamped,
                    stop_energy: out.stop_energy,
                    clamped: out.clamped.0 || out.clamped.1,
                    prev_open: self.prev_open,
                },
            );
            self.prev_open = (out.eval.areas.load_port > 0.0, out.eval.areas.tank_port > 0.0);
            self.y = out.next;
            obs.observe(&Sample {
                period,
                t: t_end,
                phase: phase_in,
                load_command: model.c.schedule.load_command(phase_start),
                state: &self.y,
                eval: &out.eval,
            });
            if wrapped {
                return Ok(acc);
            }
        }
    }
}

/// The step-halving check of the thesis solver: the reported period run again from its start
/// state at half the step. Its efficiency and flow duty estimate the error of the reported ones
/// (first order: error ~ 2 |coarse - fine|, Richardson); returns the larger estimate (infinite if
/// the rerun fails) and the steps the rerun took.
fn euler_step_error(model: &Model, start: &State, dt: f64, report: &CycleReport) -> (f64, u64) {
    let mut run = EulerRun::new(model, 0.5 * dt, start);
    match run.period(0, &mut NoObserver) {
        Ok(acc) => {
            let fine = acc.finish(model, &run.y);
            let e = 2.0 * libm::fabs(report.efficiency - fine.efficiency);
            let f = 2.0 * libm::fabs(report.flow_duty - fine.flow_duty);
            // a NaN estimate stays NaN, which fails the check
            let worst = if e.is_nan() || f.is_nan() { f64::NAN } else { e.max(f) };
            (worst, run.n)
        }
        Err(_) => (f64::INFINITY, run.n),
    }
}

/// The period bookkeeping both solvers share: the steady-state test of [`steady::judge`], the
/// observer's period callback and the cap on periods.
pub(crate) struct Periods<'m> {
    model: &'m Model,
    previous: Option<CycleReport>,
    start: State,
    period: u32,
}

/// The last period of a run, once [`Periods::close`] ends it.
pub(crate) struct Finished {
    /// Its report (steady-state fields filled in, validity not yet).
    pub report: CycleReport,
    /// The report of the period before it.
    pub previous: Option<CycleReport>,
    /// The state it started from.
    pub start: State,
}

impl Finished {
    /// The run's outcome, with the validity checks of [`validity::assess`] applied.
    pub fn into_outcome(self, model: &Model, evidence: &SolverEvidence, stats: SolveStats, end: State) -> Outcome {
        let mut report = self.report;
        report.euler_step_error = evidence.euler_step_error;
        report.warnings = validity::assess(model, &report, evidence);
        report.valid = report.warnings.is_empty();
        Outcome { report, previous: self.previous, stats, final_state: end }
    }
}

impl<'m> Periods<'m> {
    /// Start counting periods at state `y`.
    pub fn new(model: &'m Model, y: &State) -> Self {
        Periods { model, previous: None, start: *y, period: 0 }
    }

    /// Zero-based index of the current period.
    pub fn period(&self) -> u32 {
        self.period
    }

    /// Close the current period, which ended at state `end` after `total_steps` steps of the
    /// run: judge steady state, show the report to `obs`; the last period if the run ends here
    /// (steady, or at the cap).
    pub fn close<O: Observer>(
        &mut self,
        mut rep: CycleReport,
        end: &State,
        total_steps: u64,
        obs: &mut O,
    ) -> Option<Finished> {
        let settings = &self.model.case.settings;
        rep.periods_simulated = self.period + 1;
        rep.steps = total_steps;
        rep.steady_state = steady::judge(self.model, settings, &self.start, end, &rep, self.previous.as_ref());
        rep.steady_state_reached = rep.steady_state.holds();
        obs.period_done(self.period, &rep);
        self.period += 1;
        if rep.steady_state_reached || self.period >= settings.max_periods {
            return Some(Finished { report: rep, previous: self.previous, start: self.start });
        }
        self.previous = Some(rep);
        self.start = *end;
        None
    }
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
