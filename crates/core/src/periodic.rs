//! The period driver both solvers share: a solver marches through one period at a time
//! ([`PeriodStepper`]), and [`run_periods`] closes each period (its figures, the steady-state test
//! of [`steady::judge`], the observer's callback, the cap on periods) until the run ends; then
//! [`Finished::into_outcome`] applies the validity checks of [`validity::assess`]. Each stage
//! builds its own part once: the accumulator the [`PeriodReport`], [`steady`] the
//! [`crate::steady::SteadyState`], [`validity`] the warnings, and this module the
//! [`RunReport`] that holds them.
//!
//! The solvers import this module and nothing of [`crate::simulate`], which picks a solver and
//! runs it: there is no import cycle between the entry points and the solvers.

use crate::error::Error;
use crate::metrics::{PeriodAccumulator, PeriodReport};
use crate::model::{Eval, Model};
use crate::report::RunReport;
use crate::state::State;
use crate::steady;
use crate::validity::{self, SolverEvidence, Warnings};

/// One step as seen by an [`Observer`].
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// The model being run (its system names what the state's slots and the eval's entries are).
    pub model: &'a Model,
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
    /// Called when a period ends, with the run's report as it stands: that period's figures and
    /// steady-state test; validity not checked yet (`valid` false, no warnings).
    fn period_done(&mut self, _period: u32, _report: &RunReport) {}
    /// For variable-step solvers: the interval, s, at which this observer wants samples. With
    /// `Some(dt)` the adaptive solver calls [`Observer::observe`] at every multiple of `dt`
    /// (interpolating its steps) instead of at its own steps; the thesis solver ignores it.
    fn sample_interval(&self) -> Option<f64> {
        None
    }
    /// Whether the run should stop now with [`Error::Interrupted`] (e.g. Ctrl-C in a caller).
    /// Solvers ask every [`STOP_CHECK_STEPS`] steps and at each period's end, so it may be slow.
    fn stop_requested(&mut self) -> bool {
        false
    }
}

/// Steps between two calls of [`Observer::stop_requested`] within a period (a power of two):
/// rare enough to cost nothing in the hot loop, often enough to stop within milliseconds.
pub const STOP_CHECK_STEPS: u64 = 4096;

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
    /// The run's report: its last period's figures and the judgements of them.
    pub report: RunReport,
    /// The figures of the period before the last (for convergence checks).
    pub previous: Option<PeriodReport>,
    /// Work counters.
    pub stats: SolveStats,
    /// State at the end of the run.
    pub final_state: State,
}

/// Work counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolveStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (adaptive solvers; includes trial steps shortened to reach an event).
    pub rejected: u64,
    /// Right-hand-side evaluations (areas + flows + rates).
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jacobians: u64,
    /// LU factorisations.
    pub lu_factorizations: u64,
    /// Located state events and time boundaries reached (adaptive solvers).
    pub events: u64,
    /// Steps of validity reruns, not part of the result (the thesis solver's step check).
    pub check_steps: u64,
}

/// A solver that marches through a run one period at a time: what [`run_periods`] needs of it.
pub trait PeriodStepper {
    /// Step to the end of the current period (zero-based index `period`), showing the steps to
    /// `obs`; the period's sums and events.
    fn period<O: Observer>(&mut self, period: u32, obs: &mut O) -> Result<PeriodAccumulator, Error>;
    /// The state now (at the end of the last period stepped).
    fn state(&self) -> State;
    /// Steps taken in the whole run.
    fn total_steps(&self) -> u64;
    /// Work counters so far.
    fn stats(&self) -> SolveStats;
}

/// Run `stepper` period after period to cyclic steady state or the period cap; the last period.
pub fn run_periods<S: PeriodStepper, O: Observer>(
    model: &Model,
    stepper: &mut S,
    obs: &mut O,
) -> Result<Finished, Error> {
    let mut periods = Periods::new(model, &stepper.state());
    loop {
        let acc = stepper.period(periods.period(), obs)?;
        let end = stepper.state();
        let rep = acc.finish(model, &end);
        if let Some(done) = periods.close(rep, &end, stepper.total_steps(), obs) {
            return Ok(done);
        }
        if obs.stop_requested() {
            return Err(Error::Interrupted { t: periods.period() as f64 * model.c.schedule.period });
        }
    }
}

/// The period bookkeeping both solvers share: the steady-state test of [`steady::judge`], the
/// observer's period callback and the cap on periods.
struct Periods<'m> {
    model: &'m Model,
    previous: Option<PeriodReport>,
    start: State,
    period: u32,
}

/// The last period of a run, as [`run_periods`] returns it.
pub struct Finished {
    /// The run's report on it (validity not checked yet: `valid` false, no warnings).
    pub report: RunReport,
    /// The figures of the period before it.
    pub previous: Option<PeriodReport>,
    /// The state it started from.
    pub start: State,
}

impl Finished {
    /// The run's outcome, with the validity checks of [`validity::assess`] applied: the
    /// period's figures snapped to their bounds ([`validity::snap_to_bounds`]), the warnings
    /// and the solver's evidence in the report.
    pub fn into_outcome(self, model: &Model, evidence: &SolverEvidence, stats: SolveStats, end: State) -> Outcome {
        let mut period = self.report.period;
        validity::snap_to_bounds(&mut period);
        let warnings = validity::assess(model, &period, &self.report.steady_state, evidence);
        let report = RunReport {
            period,
            valid: warnings.is_empty(),
            warnings,
            euler_step_error: evidence.euler_step_error,
            ..self.report
        };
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
    /// run and measured `period`: judge steady state, show the run's report to `obs`; the last
    /// period if the run ends here (steady, or at the cap).
    pub fn close<O: Observer>(
        &mut self,
        period: PeriodReport,
        end: &State,
        total_steps: u64,
        obs: &mut O,
    ) -> Option<Finished> {
        let settings = &self.model.case.settings;
        let steady_state = steady::judge(self.model, settings, &self.start, end, &period, self.previous.as_ref());
        let report = RunReport {
            period,
            periods_simulated: self.period + 1,
            steady_state_reached: steady_state.holds(),
            steady_state,
            // checked once, when the run ends (Finished::into_outcome)
            valid: false,
            warnings: Warnings::default(),
            euler_step_error: None,
            steps: total_steps,
        };
        obs.period_done(self.period, &report);
        self.period += 1;
        if report.steady_state_reached || self.period >= settings.max_periods {
            return Some(Finished { report, previous: self.previous, start: self.start });
        }
        self.previous = Some(period);
        self.start = *end;
        None
    }
}
