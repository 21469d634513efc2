//! The adaptive solver driven from outside, for co-simulation: advance the circuit from its
//! current time to any later time with a spool motion the caller chooses, instead of running
//! the Eq 4.3 schedule period after period ([`super::simulate_with`]).
//!
//! Inside [`Stepper::advance`] everything is as in a periodic run: the same Rosenbrock formula
//! and error control, the spool's port edges and travel limits as step boundaries, the stops,
//! seats, lock port and cavitation floor as located state events, and the report's integrands
//! (energies, volumes) integrated over every step. The caller (an FMU, say) turns its valve
//! command into spool motions (with the valve's delays) and splits its communication steps
//! where the motion changes.

use super::{
    Accepted, Attempt, Integrator, Modes, Options, Point, Vector, apply_event, hermite, pin_held_bodies, settle, state,
};
use crate::components::{MAX_NODES, MAX_STATES, SPOOL, node_slot};
use crate::error::Error;
use crate::metrics::Integrals;
use crate::model::{Eval, Model};
use crate::params::Case;
use crate::solver::SolveStats;
use crate::state::State;
use crate::valve::{Schedule, SpoolMotion};

/// The phase at which the right-hand side is evaluated: the middle of the one-second period of
/// [`constant_schedule`].
const PHASE: f64 = 0.5;

/// A schedule whose commanded motion is `motion` at every phase near [`PHASE`] (period 1 s):
/// the right-hand side then moves the spool as the caller says.
fn constant_schedule(motion: SpoolMotion) -> Schedule {
    let (t_off, tank_delay) = match motion {
        SpoolMotion::TowardLoad => (1.0, 0.0),
        SpoolMotion::Hold => (0.0, 1.0),
        SpoolMotion::TowardTank => (0.0, 0.0),
    };
    Schedule { period: 1.0, t_off, load_delay: 0.0, tank_delay }
}

/// The model of `case` as the adaptive solver integrates it (its laminar orifice core).
pub fn model(case: &Case, opts: &Options) -> Result<Model, Error> {
    let mut m = Model::new(case)?;
    m.set_laminar_pressure(opts.laminar_pressure);
    Ok(m)
}

/// The state of a run advanced on request: the continuous state, the solver's modes (bodies on
/// their stops, clamped pressures), the step size it would try next, and the integrals since
/// the start.
#[derive(Clone, Copy, Debug)]
pub struct Stepper {
    y: Vector<MAX_STATES>,
    modes: Modes,
    t: f64,
    h: f64,
    opts: Options,
    integrals: Integrals,
    stats: SolveStats,
    /// Each node's highest pressure since the last [`Stepper::take_peaks`].
    peaks: [f64; MAX_NODES],
    /// The state's length.
    len: usize,
    /// How many nodes the model has.
    n_nodes: usize,
}

impl Stepper {
    /// A run at time 0 from the model's initial state (spool at tank, pressures at tank
    /// pressure, piston seated or held, discs closed), bodies settled on their stops.
    pub fn new(model: &Model, opts: &Options) -> Self {
        let mut y = model.initial_state().y;
        let mut modes = Modes::FREE;
        settle(model, &mut y, &mut modes);
        let mut peaks = [0.0; MAX_NODES];
        for (n, p) in peaks.iter_mut().enumerate().take(model.system().n_nodes) {
            *p = y[node_slot(n)];
        }
        Stepper {
            y,
            modes,
            t: 0.0,
            h: 1e-6_f64.min(opts.h_max),
            opts: *opts,
            integrals: Integrals::default(),
            stats: SolveStats::default(),
            peaks,
            len: model.len(),
            n_nodes: model.system().n_nodes,
        }
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The state now.
    pub fn state(&self) -> State {
        State { y: self.y, len: self.len }
    }

    /// Areas and flows at the state now (with the inputs of `model`).
    pub fn eval(&self, model: &Model) -> Eval {
        model.eval(&self.state())
    }

    /// The report's integrals (energies in J, volumes in m^3) from time 0 to now.
    pub fn integrals(&self) -> &Integrals {
        &self.integrals
    }

    /// Solver work since time 0.
    pub fn stats(&self) -> SolveStats {
        self.stats
    }

    /// Each node's highest pressure, Pa, since the last call (or the start), from the step end
    /// points and each step's interpolant at its quarter points; restarts them at the pressures
    /// now.
    pub fn take_peaks(&mut self) -> [f64; MAX_NODES] {
        let p = self.peaks;
        for (n, q) in self.peaks.iter_mut().enumerate().take(self.n_nodes) {
            *q = self.y[node_slot(n)];
        }
        p
    }

    /// Advance from [`Stepper::time`] to `t1` with the spool commanded to move as `motion` the
    /// whole time (the caller splits at motion changes). `model` gives the parameters and the
    /// inputs (pump flow, load pressure) for this stretch; build it with [`model`]. Nothing
    /// happens when `t1` is not later than now. A numerical failure names the time and state.
    pub fn advance(&mut self, model: &Model, motion: SpoolMotion, t1: f64) -> Result<(), Error> {
        let mut m = *model;
        m.c.schedule = constant_schedule(motion);
        let m = m;
        let opts = self.opts;
        let mut it = Integrator::<'_, MAX_STATES>::new(&m, opts);
        // the step's start point and the attempt, kept buffers (as in a periodic run)
        let mut fsal = false;
        let mut p0 = Point::<MAX_STATES>::zero();
        let mut att = Attempt::<MAX_STATES>::zero();
        let mut attempts: u64 = 0;
        let mut y = self.y;
        let mut modes = self.modes;
        let mut h = self.h;
        let result = loop {
            if self.t >= t1 {
                break Ok(());
            }
            let bound = it.bound(0.0, y[SPOOL], motion, t1 - self.t);
            if !fsal {
                it.point_into(PHASE, &y, &modes, &mut p0);
            }
            fsal = false;
            // one accepted step, as in a periodic run; a step cut short by the end of the
            // stretch keeps the size it had
            let Accepted { h_used, reached, aim, sides } =
                match it.accepted_step(PHASE, &y, &p0, &modes, &bound, &mut h, &mut attempts, self.t, true, &mut att) {
                    Ok(a) => a,
                    Err(e) => break Err(e),
                };
            let y0 = y;
            let mut y1 = att.y1;
            let t_new = match (reached, bound.phase) {
                (true, Some(_)) => t1,
                _ => self.t + h_used,
            };
            if let (true, Some(sp)) = (reached, bound.spool) {
                y1[SPOOL] = sp;
            }
            pin_held_bodies(&m, &mut y1);
            if let Err(e) = m.check(t_new, &state(&m, &y1)) {
                break Err(e);
            }
            let mut stop_energy = 0.0;
            let mut changed = reached;
            if let Some(k) = aim {
                it.stats.events += 1;
                changed = true;
                apply_event(&m, &it.edges, k, &mut y1, &mut modes, &att.end, &mut stop_energy, &sides);
            }
            if reached {
                it.stats.events += 1;
            }
            it.stats.steps += 1;
            self.integrals.add_scaled(1.0, &att.integrals);
            let n_nodes = m.system().n_nodes;
            let mut note = |y: &Vector<MAX_STATES>| {
                for (n, peak) in self.peaks.iter_mut().enumerate().take(n_nodes) {
                    if y[node_slot(n)] > *peak {
                        *peak = y[node_slot(n)];
                    }
                }
            };
            for th in [0.25, 0.5, 0.75] {
                note(&hermite(&y0, &p0.d, &att.y1, &att.end.d, h_used, th, node_slot(0)..node_slot(n_nodes)));
            }
            note(&y1);
            y = y1;
            self.t = t_new;
            if !changed {
                core::mem::swap(&mut p0, &mut att.end);
                fsal = true;
            }
            it.jac_age += 1;
            if changed || it.jac_age >= it.jac_max_age {
                it.jac_valid = false;
            }
        };
        self.y = y;
        self.modes = modes;
        self.h = h;
        let s = &it.stats;
        self.stats.steps += s.steps;
        self.stats.rejected += s.rejected;
        self.stats.rhs_evals += s.rhs_evals;
        self.stats.jacobians += s.jacobians;
        self.stats.lu_factorizations += s.lu_factorizations;
        self.stats.events += s.events;
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::NoObserver;

    /// Eq 4.3's motion over [a, b) of the period (constant there: a and b are breakpoints).
    fn schedule_motion(s: &Schedule, a: f64, b: f64) -> SpoolMotion {
        s.motion(0.5 * (a + b))
    }

    /// Driving the stepper with the Eq 4.3 schedule, period after period, reproduces the
    /// periodic run's energies and peaks to well within the solver's tolerance.
    #[test]
    fn schedule_driven_stepper_matches_the_periodic_run() {
        stepper_matches_the_periodic_run(Case::default());
    }

    /// The same with the driven spool (rig option `spool_flow_force_coefficient`, K_f = 0.72,
    /// 20 N): its port edges and travel limits are state events here as in the periodic run.
    #[test]
    fn schedule_driven_stepper_matches_the_periodic_run_with_the_driven_spool() {
        let mut case = Case::default();
        case.params.rig.spool_flow_force = 0.72;
        case.params.rig.spool_drive_force_tank = 20.0;
        case.params.rig.spool_drive_force_load = 20.0;
        stepper_matches_the_periodic_run(case);
    }

    fn stepper_matches_the_periodic_run(mut case: Case) {
        case.settings.max_periods = 3;
        case.settings.solver = crate::Solver::Adaptive;
        let opts = Options::from_case(&case);
        let periodic = super::super::simulate_with(&case, &opts, &mut NoObserver).unwrap();
        assert_eq!(periodic.report.periods_simulated, 3);
        let m = model(&case, &opts).unwrap();
        let sched = m.c.schedule;
        let mut st = Stepper::new(&m, &opts);
        let mut bps: Vec<f64> = sched.breakpoints().to_vec();
        bps.push(sched.period);
        bps.sort_by(f64::total_cmp);
        bps.dedup();
        let mut last = ((0.0, 0.0), (0.0, 0.0));
        for p in 0..3 {
            let t0 = p as f64 * sched.period;
            let start = *st.integrals();
            st.take_peaks();
            for w in bps.windows(2) {
                if w[1] > w[0] {
                    st.advance(&m, schedule_motion(&sched, w[0], w[1]), t0 + w[1]).unwrap();
                }
            }
            let i = *st.integrals();
            let pk = st.take_peaks();
            last = ((i.pump_j() - start.pump_j(), i.load_j() - start.load_j()), (pk[0], pk[1]));
        }
        let (last, peaks) = last;
        let r = &periodic.report;
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(last.0, r.period.energy_pump_j) < 1e-3, "pump {} vs {}", last.0, r.period.energy_pump_j);
        assert!(rel(last.1, r.period.energy_load_j) < 1e-3, "load {} vs {}", last.1, r.period.energy_load_j);
        assert!(
            rel(peaks.0, r.period.peak_switch_pressure_pa) < 1e-3,
            "peak {} vs {}",
            peaks.0,
            r.period.peak_switch_pressure_pa
        );
        assert!(
            rel(peaks.1, r.period.peak_back_pressure_pa) < 1e-3,
            "peak {} vs {}",
            peaks.1,
            r.period.peak_back_pressure_pa
        );
        assert!((st.time() - 3.0 * sched.period).abs() < 1e-12);
        assert!(st.stats().steps > 0 && st.stats().rhs_evals > st.stats().steps);
    }

    /// Splitting a stretch into many short advances gives nearly the same state.
    #[test]
    fn short_advances_agree_with_long_ones() {
        let mut case = Case::default();
        case.settings.solver = crate::Solver::Adaptive;
        let opts = Options::from_case(&case);
        let m = model(&case, &opts).unwrap();
        let mut long = Stepper::new(&m, &opts);
        long.advance(&m, SpoolMotion::TowardTank, 0.02).unwrap();
        long.advance(&m, SpoolMotion::TowardLoad, 0.05).unwrap();
        let mut short = Stepper::new(&m, &opts);
        for k in 1..=500 {
            let t = k as f64 * 1e-4;
            short.advance(&m, if t <= 0.02 { SpoolMotion::TowardTank } else { SpoolMotion::TowardLoad }, t).unwrap();
        }
        let (a, b) = (long.state(), short.state());
        assert_eq!(short.time(), 0.05);
        for n in 0..2 {
            let (pa, pb) = (a.y[node_slot(n)], b.y[node_slot(n)]);
            assert!(((pa - pb) / pa).abs() < 1e-3, "{:?} vs {:?}", a.as_slice(), b.as_slice());
        }
        let (ea, eb) = (long.integrals().pump_j(), short.integrals().pump_j());
        assert!(((ea - eb) / ea).abs() < 1e-3, "{ea} vs {eb}");
    }
}
