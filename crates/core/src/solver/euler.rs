//! The thesis solver (section 2.3): explicit Euler at a fixed step, in the thesis' order.
//!
//! One step: spool position; port areas; flows from the pressures and positions at the start of
//! the step; each body's acceleration, then v += a dt, x += v dt (new v), then the stops; then
//! bulk moduli and pressures, whose volume terms use the new positions and velocities
//! (model-notes). The bodies and nodes are the system's ([`crate::components::System`]).

use crate::components::volume;
use crate::components::with_shape;
use crate::components::{AnyShape, MAX_NODES, PORTS, Pressures, SPOOL, Shape, node_slot};
use crate::error::Error;
use crate::instrument::Meters;
use crate::metrics::{PeriodAccumulator, PeriodReport, StepRecord};
use crate::model::{Eval, Model, PerNode};
use crate::params::Case;
use crate::periodic::{
    NoObserver, Observer, Outcome, PeriodStepper, STOP_CHECK_STEPS, Sample, SolveStats, run_periods,
};
use crate::state::State;
use crate::validity::SolverEvidence;
use crate::valve::{self, SpoolMotion};

/// Everything one Euler step computed, for metrics and traces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// State at the end of the step.
    pub next: State,
    /// Areas and flows used by the step (new spool, old everything else).
    pub eval: Eval,
    /// Commanded spool motion during the step.
    pub motion: SpoolMotion,
    /// Net inflow of each node used by the step, m^3/s.
    pub net_inflow: PerNode,
    /// Pressure changes before the cavitation clamp, Pa.
    pub dp_unclamped: PerNode,
    /// Compliance V / beta_e of each node used by the step, m^3/Pa.
    pub compliance: PerNode,
    /// Kinetic energy the pistons brought into a stop in this step (from their velocity at the
    /// start of the step; a piston resting on a stop brings none), J.
    pub stop_energy: f64,
    /// Whether the cavitation clamp acted on any node.
    pub clamped: bool,
    /// The pressure at every port at the start of the step (the flows', the bodies' and the
    /// ledger's; built once per step).
    pub pressures: Pressures,
}

impl StepOutcome {
    /// An outcome to be filled by [`step_into`].
    pub fn empty() -> Self {
        StepOutcome {
            next: State::default(),
            eval: Eval::default(),
            motion: SpoolMotion::Hold,
            net_inflow: [0.0; MAX_NODES],
            dp_unclamped: [0.0; MAX_NODES],
            compliance: [0.0; MAX_NODES],
            stop_energy: 0.0,
            clamped: false,
            pressures: [0.0; PORTS],
        }
    }
}

/// One thesis Euler step from `y` at phase `phase` (t mod T) with step `dt`.
#[inline]
pub fn step(model: &Model, phase: f64, dt: f64, y: &State) -> StepOutcome {
    let mut out = StepOutcome::empty();
    step_into(model, phase, dt, y, &mut out);
    out
}

/// [`step`] into `out` (the hot loop keeps one outcome instead of copying a new one each step).
#[inline(always)]
pub fn step_into(model: &Model, phase: f64, dt: f64, y: &State, out: &mut StepOutcome) {
    step_into_in(model, phase, dt, y, out, AnyShape)
}

/// [`step_into`] for a system of shape `s` (the same lists in the same order; the step loop is
/// compiled once per shape, see [`EulerRun`]).
#[inline(always)]
pub fn step_into_in<S: Shape>(model: &Model, phase: f64, dt: f64, y: &State, out: &mut StepOutcome, s: S) {
    let c = &model.c;
    let sys = model.system();
    // 1. spool position (Eq 4.3; the driven spool from the start-of-step pressures and position)
    let motion = model.c.schedule.motion(phase);
    let p_old = &mut out.pressures;
    *p_old = model.pressures_in(y, s);
    let x_spool = y.y[SPOOL];
    let spool = match &c.spool_drive {
        None => valve::spool_step(x_spool, motion, c.spool_stroke, c.spool_speed_load, c.spool_speed_tank, dt),
        Some(d) => d.step(&c.env, p_old, x_spool, motion, dt),
    };
    // 2-3. areas and flows: new spool, old pressures and positions
    let next = &mut out.next;
    // the state's own slots (a fixed count for a fixed shape: no call to memcpy); those past its
    // length are zero in every state
    let len = s.len(sys);
    next.len = y.len;
    next.y[..len].copy_from_slice(&y.y[..len]);
    next.y[SPOOL] = spool;
    model.eval_at_in(next, p_old, &mut out.eval, s);
    // 4. pistons and discs (Eqs 2.25-2.35): every body of the system, from the old state
    let mut stop_energy = 0.0;
    for (i, b) in sys.bodies[..s.bodies(sys)].iter().enumerate() {
        let ix = s.body_slot(sys, i);
        let (x, v, stopped) = model.body_step_in(i, y, p_old, dt, s);
        if stopped && b.energy.is_some() {
            stop_energy += 0.5 * b.mass * y.y[ix + 1] * y.y[ix + 1];
        }
        next.y[ix] = x;
        next.y[ix + 1] = v;
    }
    // 5. bulk moduli (old pressures) and pressures (new positions and velocities)
    let b = model.bulk_moduli_in(y, s);
    let vol = model.volumes_in(next, s);
    let q = model.net_inflows_in(&out.eval.flows, next, s);
    let floor = c.pressure_floor;
    let mut clamped = false;
    for n in 0..s.nodes(sys) {
        let dp = volume::rate(b[n], vol[n], q[n]) * dt;
        let p = y.y[node_slot(n)] + dp;
        out.dp_unclamped[n] = dp;
        out.compliance[n] = vol[n] / b[n];
        clamped |= p < floor;
        next.y[node_slot(n)] = if p < floor { floor } else { p };
    }
    out.motion = motion;
    out.net_inflow = q;
    out.stop_energy = stop_energy;
    out.clamped = clamped;
}

/// Simulate a case to cyclic steady state with the thesis solver (whatever the settings say);
/// with `step_check`, the step check of [`crate::validity::Check::EulerStep`] (a rerun at twice
/// the step; the converged reference at 0.1 us leaves it out, being checked against a run at
/// half its step).
pub fn simulate_with<O: Observer>(case: &Case, obs: &mut O, step_check: bool) -> Result<Outcome, Error> {
    let model = Model::new(case)?;
    let dt = case.settings.time_step;
    let mut run = EulerRun::new(&model, dt, &model.initial_state());
    let done = run_periods(&model, &mut run, obs)?;
    let mut stats = run.stats();
    let mut evidence = SolverEvidence::default();
    if step_check {
        let (error, steps) = euler_step_error(&model, &done.start, dt, &done.report.period);
        evidence.euler_step_error = Some(error);
        stats.check_steps = steps;
    }
    Ok(done.into_outcome(&model, &evidence, stats, run.y))
}

/// The thesis solver's march through time: step count, state and port openings of the last step.
pub struct EulerRun<'m> {
    model: &'m Model,
    clock: Clock,
    dt: f64,
    n: u64,
    y: State,
    prev_open: (bool, bool),
    /// The instruments' meters, carried from period to period (rig option `instrument`).
    meters: Option<Meters>,
}

impl<'m> EulerRun<'m> {
    /// A run of `model` at step `dt` from state `y`.
    pub fn new(model: &'m Model, dt: f64, y: &State) -> Self {
        let first = model.ports_open(&model.eval(y));
        let meters = Meters::for_model(model);
        EulerRun { model, clock: Clock::new(model.c.schedule.period, dt), dt, n: 0, y: *y, prev_open: first, meters }
    }
}

impl PeriodStepper for EulerRun<'_> {
    /// Step to the end of the current period, showing every step to `obs`; the period's sums.
    fn period<O: Observer>(&mut self, period: u32, obs: &mut O) -> Result<PeriodAccumulator, Error> {
        // the step loop compiled for the thesis circuit's shape, any other from the system's
        // counts; the same lists, the same operations
        with_shape!(self.model.system(), s => self.period_in(period, obs, s))
    }

    fn state(&self) -> State {
        self.y
    }

    fn total_steps(&self) -> u64 {
        self.n
    }

    fn stats(&self) -> SolveStats {
        SolveStats { steps: self.n, rhs_evals: self.n, ..SolveStats::default() }
    }
}

impl EulerRun<'_> {
    /// [`PeriodStepper::period`] for a system of shape `s`.
    #[inline(always)]
    fn period_in<O: Observer, S: Shape>(&mut self, period: u32, obs: &mut O, s: S) -> Result<PeriodAccumulator, Error> {
        let model = self.model;
        let (dt, period_len) = (self.dt, model.c.schedule.period);
        let mut acc = PeriodAccumulator::new(model, &self.y);
        acc.start_instrument(model, self.meters);
        // the phase at the start of each step is the one the step before ended at
        let mut phase_start = self.clock.phase(self.n);
        let mut ticks = self.clock.ticks(self.n);
        let mut out = StepOutcome::empty();
        loop {
            step_into_in(model, phase_start, dt, &self.y, &mut out, s);
            self.n += 1;
            let t_end = self.n as f64 * dt;
            model.check_in(t_end, &out.next, s)?;
            let (wrapped, phase_next) = self.clock.advance(self.n, &mut ticks);
            let phase_in = if wrapped { period_len } else { phase_next };
            let open = model.ports_open(&out.eval);
            acc.add_in(
                model,
                &StepRecord {
                    phase_end: phase_in,
                    dt,
                    before: &self.y,
                    after: &out.next,
                    eval: &out.eval,
                    motion: out.motion,
                    compliance: &out.compliance,
                    dp_unclamped: &out.dp_unclamped,
                    stop_energy: out.stop_energy,
                    clamped: out.clamped,
                    prev_open: self.prev_open,
                    open,
                    pressures: &out.pressures,
                },
                s,
            );
            self.prev_open = open;
            let len = s.len(model.system());
            self.y.y[..len].copy_from_slice(&out.next.y[..len]);
            obs.observe(&Sample {
                model,
                period,
                t: t_end,
                phase: phase_in,
                load_command: model.c.schedule.load_command(phase_start),
                state: &self.y,
                eval: &out.eval,
            });
            if wrapped {
                self.meters = acc.instrument_meters();
                return Ok(acc);
            }
            if self.n % STOP_CHECK_STEPS == 0 && obs.stop_requested() {
                return Err(Error::Interrupted { t: t_end });
            }
            phase_start = phase_in;
        }
    }
}

/// The step check of the thesis solver: the reported period run again from its start state at
/// twice the step. Euler is first order, eta(h) = eta* + C h + O(h^2), so the reported run's
/// error C dt is estimated by eta(2 dt) - eta(dt) (Richardson, as 2 (eta(dt) - eta(dt / 2)) was
/// by the step-halving rerun this replaces, at a quarter of its steps); the estimate is the
/// larger of efficiency's and flow duty's (infinite if the rerun fails: a step within a factor
/// two of the stability limit is flagged) with the steps the rerun took.
fn euler_step_error(model: &Model, start: &State, dt: f64, report: &PeriodReport) -> (f64, u64) {
    let mut run = EulerRun::new(model, 2.0 * dt, start);
    match run.period(0, &mut NoObserver) {
        Ok(acc) => {
            let coarse = acc.finish(model, &run.y);
            let e = libm::fabs(coarse.efficiency - report.efficiency);
            let f = libm::fabs(coarse.flow_duty - report.flow_duty);
            // a NaN estimate stays NaN, which fails the check
            let worst = if e.is_nan() || f.is_nan() { f64::NAN } else { e.max(f) };
            (worst, run.n)
        }
        Err(_) => (f64::INFINITY, run.n),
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

    /// The step count within the period at step `n` (n mod N) when a period is a whole number N
    /// of steps; [`Clock::advance`] keeps it, so the hot loop divides once per period.
    #[inline]
    pub fn ticks(&self, n: u64) -> u64 {
        match self.steps_per_period {
            Some(m) => n % m,
            None => 0,
        }
    }

    /// After step `n - 1`, with `ticks` = (n - 1) mod N: whether time n dt is a period boundary
    /// and the phase there; the same values as [`Clock::period_ends`] and [`Clock::phase`].
    #[inline(always)]
    pub fn advance(&self, n: u64, ticks: &mut u64) -> (bool, f64) {
        match self.steps_per_period {
            Some(m) => {
                *ticks += 1;
                if *ticks == m {
                    *ticks = 0;
                }
                (*ticks == 0, *ticks as f64 * self.dt)
            }
            None => (self.period_ends(n), self.phase(n)),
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
