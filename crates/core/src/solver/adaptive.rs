//! Adaptive solver: a linearly implicit Rosenbrock method with error control (by default the
//! L-stable Rosenbrock 4(3) of Hairer and Wanner with the analytic Jacobian, [`DEFAULT_METHOD`];
//! the formulas are in [`crate::solver::rosenbrock`]; explicit Runge-Kutta pairs are kept for
//! comparison), the valve schedule of Eq 4.3 as hard step boundaries and the hard stops as
//! located state events. See docs/solver.md for the measurements behind the choice.
//!
//! The continuous system is [`Model::rhs`] (Eqs 2.1-2.35, 4.2-4.3 without stops) made hybrid:
//!
//! - **Time boundaries** (never stepped over): the breakpoints of Eq 4.3 ([`Schedule::breakpoints`]:
//!   load delay end, t_off, t_off + t_d, the period boundary) and the instants the spool reaches
//!   a port edge or a travel limit (0, x_l, x_l + x_tt, x_max). The prescribed spool moves at
//!   constant speed between them, so these instants are computed, not searched for; the spool is
//!   snapped onto the edge there. Port areas are therefore smooth inside every step, and the
//!   control valve duty and the valve events t1-t4 are exact. The driven spool (rig option
//!   `spool_flow_force_coefficient`) has a state-dependent velocity: it is stepped as a state,
//!   with its Jacobian row, and its edges and limits are state events (below).
//! - **State events** located on the step's cubic Hermite interpolant to [`EVENT_TIME_TOL`] and
//!   then stepped to exactly: the piston reaching 0 or x_p,max and leaving a stop (Eq 2.28), the
//!   two check-valve discs reaching their seat or their maximum lift and leaving them (Eq 2.35:
//!   check-valve opening and closing), the lock port opening and closing (x_p = x_unlock, where
//!   Eq 2.24's leakage changes branch and Eq 2.8's area starts), a pressure reaching the
//!   cavitation floor or leaving it, and the driven spool crossing a port edge (x_l, x_l + x_tt)
//!   or reaching a travel limit (0, x_max, where it is held: its velocity is 0 there).
//! - **Modes**: a body at a stop is held there (x and v frozen) while its acceleration pushes
//!   into the stop, exactly what the thesis' clamp does step after step; a clamped pressure is
//!   held at the floor while its net inflow is negative. The kinetic energy a piston stop
//!   removes, 0.5 m v^2 at impact, goes to the ledger.
//!
//! The report's integrals (energies, volumes) are integrated over each step by the trapezoidal
//! rule on its end points for the Rosenbrock formulas, and with the pair's own weights for the
//! explicit pairs (they do not feed back), see [`Integrals::rates`].

use crate::components::with_shape;
use crate::components::{Law, MAX_BODIES, MAX_NODES, MAX_STATES, SPOOL, Shape, node_slot};
use crate::error::Error;
use crate::metrics::{Integrals, PeriodAccumulator, SpanRecord};
use crate::model::{Eval, Model, PerNode};
use crate::params::Case;
use crate::periodic::{Observer, Outcome, PeriodStepper, STOP_CHECK_STEPS, Sample, run_periods};
use crate::solver::SolveStats;
use crate::solver::rosenbrock;
use crate::state::State;
use crate::validity::SolverEvidence;
use crate::valve::{self, Schedule, SpoolMotion};

pub mod advance;

/// A vector over the first `N` state components: the integrator is compiled for a few sizes
/// (see [`simulate_with`]), so a small circuit does not carry the largest circuit's arrays
/// through every step. Components from the model's length up to `N` stay zero.
type Vector<const N: usize> = [f64; N];

/// Event times are located to this, s.
pub const EVENT_TIME_TOL: f64 = 1e-10;
/// Smallest step taken to reach an event, s.
const MIN_EVENT_STEP: f64 = 1e-8;
/// Step attempts in one period beyond which the run stops with [`Error::StepTooSmall`]
/// (a guard against chattering between modes; Euler needs 150,000 steps per baseline period).
const MAX_ATTEMPTS_PER_PERIOD: u64 = 2_000_000;
/// Below this step length a rejected step is an error, s.
const MIN_STEP: f64 = 1e-14;

/// The integration formula: an embedded explicit Runge-Kutta pair with the first-same-as-last
/// property, or a linearly implicit Rosenbrock (W-) method for the stiff phases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Rosenbrock 2(3) of Shampine and Reichelt (MATLAB's ode23s; the Steihaug-Wolfbrandt
    /// W-formula, second order with any Jacobian approximation, L-stable): 2 new right-hand
    /// sides per step plus a finite-difference Jacobian that is reused over steps.
    Rosenbrock23,
    /// Bogacki-Shampine 3(2): 4 stages, 3 new right-hand sides per step.
    BogackiShampine32,
    /// Dormand-Prince 5(4): 7 stages, 6 new right-hand sides per step.
    DormandPrince54,
    /// ROS34PW2 (Rang and Angermann): Rosenbrock-W 3(2), 4 stages, L-stable; 4 new right-hand
    /// sides per step, the Jacobian reused over steps.
    Ros34Pw2,
    /// ROS34PW3 (Rang and Angermann): Rosenbrock-W of order 4 (3 as a W-method), A-stable.
    Ros34Pw3,
    /// Hairer and Wanner's L-stable Rosenbrock 4(3), 3 new right-hand sides per step; exact
    /// (fresh) Jacobian every step.
    Ros4,
    /// RODAS4 (Hairer and Wanner): 6 stages, 4(3), stiffly accurate; fresh Jacobian every step.
    Rodas4,
}

/// Butcher tableau with at most 7 stages; `e` = b - b_hat gives the error estimate.
struct Tableau {
    stages: usize,
    a: [[f64; 7]; 7],
    b: [f64; 7],
    e: [f64; 7],
    /// Order of the embedded (lower-order) solution.
    low_order: f64,
}

const BS32: Tableau = Tableau {
    stages: 4,
    a: [
        [0.0; 7],
        [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.75, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [0.0; 7],
        [0.0; 7],
        [0.0; 7],
    ],
    b: [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
    e: [-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0, 0.0, 0.0, 0.0],
    low_order: 2.0,
};

const DP54: Tableau = Tableau {
    stages: 7,
    a: [
        [0.0; 7],
        [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0, 0.0],
        [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0, 0.0],
        [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0],
    ],
    b: [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0],
    e: [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0],
    low_order: 4.0,
};

/// Stands in for the Rosenbrock formula's order information.
const ROS23: Tableau = Tableau { stages: 3, a: [[0.0; 7]; 7], b: [0.0; 7], e: [0.0; 7], low_order: 2.0 };

impl Method {
    fn tableau(&self) -> &'static Tableau {
        match self {
            Method::BogackiShampine32 => &BS32,
            Method::DormandPrince54 => &DP54,
            _ => &ROS23,
        }
    }

    /// The transformed Rosenbrock tableau of the general Rosenbrock methods.
    fn rosenbrock(&self) -> Option<rosenbrock::Tableau> {
        match self {
            Method::Ros34Pw2 => Some(rosenbrock::ros34pw2()),
            Method::Ros34Pw3 => Some(rosenbrock::ros34pw3()),
            Method::Ros4 => Some(rosenbrock::ros4()),
            Method::Rodas4 => Some(rosenbrock::rodas4()),
            _ => None,
        }
    }

    /// Short name for tables.
    pub fn name(&self) -> &'static str {
        match self {
            Method::BogackiShampine32 => "bs32",
            Method::DormandPrince54 => "dp54",
            Method::Rosenbrock23 => "ros23",
            Method::Ros34Pw2 => "ros34pw2",
            Method::Ros34Pw3 => "ros34pw3",
            Method::Ros4 => "ros4",
            Method::Rodas4 => "rodas4",
        }
    }

    /// The method of a short name.
    pub fn from_name(name: &str) -> Option<Self> {
        [
            Method::Rosenbrock23,
            Method::Ros34Pw2,
            Method::Ros34Pw3,
            Method::Ros4,
            Method::Rodas4,
            Method::BogackiShampine32,
            Method::DormandPrince54,
        ]
        .into_iter()
        .find(|m| m.name() == name)
    }
}

/// Options of the adaptive solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The Runge-Kutta pair.
    pub method: Method,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance as a fraction of each component's nominal scale.
    pub atol: f64,
    /// Largest step, s.
    pub h_max: f64,
    /// Evaluate the step's interpolant at its interior quarter points for the pressure peaks.
    pub dense_peaks: bool,
    /// Laminar transition pressure of the orifice laws, Pa (0: the thesis' square root).
    pub laminar_pressure: f64,
    /// Use the analytic Jacobian ([`Model::jacobian`]); false: forward differences.
    pub analytic_jacobian: bool,
    /// Keep the LU factors of W over steps of other sizes (W-methods only; None: refactor
    /// whenever h changes, the default). See [`KeptLu`].
    pub kept_lu: Option<KeptLu>,
}

/// The kept LU of a W-method (CVODE's idea, made exact for a W-method): the factors of
/// W = I - h_f gamma J built for the step h_f are used for a step h as they are, which is the
/// W-method's formula with the approximate Jacobian A = (h_f / h) J (`u = h gamma W^-1 r`);
/// a W-method keeps its order with any A, and the error estimate sees what the approximation
/// costs. The factors are rebuilt when h / h_f leaves `[1 / max_ratio, max_ratio]`, when the
/// Jacobian is renewed (every `jac_max_age` accepted steps, at every mode change or time
/// boundary, and after a rejected step on a Jacobian or factors older than that step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeptLu {
    /// Largest ratio between the step and the step the factors were built for.
    pub max_ratio: f64,
    /// Accepted steps after which the Jacobian is re-evaluated.
    pub jac_max_age: u32,
    /// Renew the Jacobian after a rejected step (when it is not fresh).
    pub refresh_on_reject: bool,
}

impl KeptLu {
    /// The measured setting (docs/solver.md "A kept LU, measured").
    pub const DEFAULT: KeptLu = KeptLu { max_ratio: 1.5, jac_max_age: 20, refresh_on_reject: true };
}

/// Default laminar transition pressure of the adaptive solver's orifice laws, Pa.
pub const DEFAULT_LAMINAR_PRESSURE: f64 = 1e3;

/// The formula used by [`crate::Solver::Adaptive`] (chosen by measurement, docs/solver.md):
/// the L-stable Rosenbrock 4(3) with the analytic Jacobian.
pub const DEFAULT_METHOD: Method = Method::Ros4;

impl Options {
    /// Options from a case's settings.
    pub fn from_case(case: &Case) -> Self {
        Options {
            method: DEFAULT_METHOD,
            rtol: case.settings.rtol,
            atol: case.settings.atol,
            h_max: case.params.period / 100.0,
            dense_peaks: true,
            laminar_pressure: DEFAULT_LAMINAR_PRESSURE,
            analytic_jacobian: true,
            kept_lu: None,
        }
    }
}

/// Where a body (piston or disc) is with respect to its two stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Contact {
    Free,
    AtLow,
    AtHigh,
}

/// The discrete part of the hybrid state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Modes {
    /// Each body's contact, in the system's body order.
    bodies: [Contact; MAX_BODIES],
    /// Whether each node's pressure is clamped at the cavitation floor.
    clamps: [bool; MAX_NODES],
}

impl Modes {
    /// Every body free, no pressure clamped.
    const FREE: Modes = Modes { bodies: [Contact::Free; MAX_BODIES], clamps: [false; MAX_NODES] };

    /// The state components these modes hold fixed (a body on its stop: position and velocity;
    /// a clamped pressure): their derivatives and Jacobian rows are zero.
    fn frozen<const N: usize>(&self, model: &Model) -> [bool; N] {
        with_shape!(model.system(), s => self.frozen_in(model, s))
    }

    /// [`Modes::frozen`] for a system of shape `s`.
    #[inline(always)]
    fn frozen_in<const N: usize, S: Shape>(&self, model: &Model, s: S) -> [bool; N] {
        let sys = model.system();
        let mut f = [false; N];
        for n in 0..s.nodes(sys) {
            f[node_slot(n)] = self.clamps[n];
        }
        for i in 0..s.bodies(sys) {
            let ix = s.body_slot(sys, i);
            f[ix] = self.bodies[i] != Contact::Free;
            f[ix + 1] = self.bodies[i] != Contact::Free;
        }
        f
    }

    /// Whether any pressure is clamped.
    fn any_clamped(&self) -> bool {
        self.clamps.iter().any(|c| *c)
    }
}

/// A right-hand-side evaluation with what the report needs at that point.
#[derive(Clone, Copy, Debug)]
struct Point<const N: usize> {
    d: Vector<N>,
    eval: Eval,
    q: PerNode,
    rates: Integrals,
}

impl<const N: usize> Point<N> {
    /// All zero (a buffer to be written by [`Integrator::point_into`]).
    fn zero() -> Self {
        Point { d: [0.0; N], eval: Eval::default(), q: [0.0; MAX_NODES], rates: Integrals::default() }
    }
}

/// A step the error test and the event search accepted ([`Integrator::accepted_step`]); the
/// step itself is in the caller's [`Attempt`] buffer (written in place: no 900-byte move per step).
struct Accepted {
    /// Its length, s.
    h_used: f64,
    /// Whether it reached the time boundary.
    reached: bool,
    /// The state event it ends on.
    aim: Option<usize>,
    /// Which side of each edge its body was on at the step's start.
    sides: Sides,
}

/// For each edge event, whether its body was at or past the edge at a step's start.
type Sides = [bool; MAX_EDGES];

/// An attempted step.
struct Attempt<const N: usize> {
    y1: Vector<N>,
    end: Point<N>,
    err: f64,
    integrals: Integrals,
}

impl<const N: usize> Attempt<N> {
    /// All zero (a buffer to be written by [`Integrator::attempt_into`]).
    fn zero() -> Self {
        Attempt { y1: [0.0; N], end: Point::zero(), err: 0.0, integrals: Integrals::default() }
    }
}

/// Most edge events: a lock port's unlock point per locking piston, and the driven spool's two
/// port edges (the load port's x_l, the tank port's x_l + x_tt).
const MAX_EDGES: usize = MAX_BODIES + 2;
/// Events: each body's two stops (2 i: low, 2 i + 1: high, i its index in the system's bodies),
/// then the edges ([`Law::edge`]: the lock ports' unlock points; the driven spool's port edges),
/// then each node's cavitation floor, then the driven spool's travel limits (0, then x_max).
const N_EVENTS: usize = 2 * MAX_BODIES + MAX_EDGES + MAX_NODES + 2;
const EV_EDGE: usize = 2 * MAX_BODIES;
const EV_FLOOR: usize = EV_EDGE + MAX_EDGES;
const EV_SPOOL: usize = EV_FLOOR + MAX_NODES;
const INACTIVE: f64 = f64::MAX;

/// The edges a model's moving bodies cross: (position slot, edge position), and how many; the
/// driven spool's port edges last (the prescribed spool's are time boundaries, [`Integrator::bound`]).
fn edges(model: &Model) -> ([(usize, f64); MAX_EDGES], usize) {
    let sys = model.system();
    let mut e = [(0, 0.0); MAX_EDGES];
    let mut n = 0;
    for r in sys.restrictions() {
        if let Some((slot, x)) = r.edge() {
            if sys.body_at(slot).is_some_and(|(_, b)| b.is_free()) {
                e[n] = (slot, x);
                n += 1;
            }
        }
    }
    if model.c.spool_drive.is_some() {
        for x in [model.c.load_port_height, model.c.tank_start] {
            e[n] = (SPOOL, x);
            n += 1;
        }
    }
    (e, n)
}

/// Which time boundary ends the current segment.
#[derive(Clone, Copy, Debug)]
struct Bound {
    /// Time to the boundary from the segment's start point, s.
    h: f64,
    /// The phase to snap to when the boundary is a schedule breakpoint (T at period end).
    phase: Option<f64>,
    /// The spool position to snap to when the boundary is a port edge or travel limit.
    spool: Option<f64>,
}

/// The adaptive integrator of one model.
struct Integrator<'m, const N: usize> {
    model: &'m Model,
    tab: &'static Tableau,
    /// The general Rosenbrock tableau, if the method is one.
    ros: Option<rosenbrock::Tableau>,
    /// Accepted steps after which the Jacobian is re-evaluated.
    jac_max_age: u32,
    /// With a kept LU ([`KeptLu`]), its largest step ratio.
    kept_ratio: Option<f64>,
    opts: Options,
    nominal: Vector<N>,
    stats: SolveStats,
    /// Jacobian of the hybrid right-hand side (Rosenbrock only), row-major; valid when
    /// `jac_valid`.
    jac: Matrix<N>,
    /// `jac` is the current Jacobian (false: evaluate one before the next factorisation).
    jac_valid: bool,
    /// Accepted steps since the Jacobian was evaluated.
    jac_age: u32,
    /// LU factors of W = I - h d J, kept in place (no copy per step) ...
    lu: Lu<N>,
    /// ... for this h d and the current `jac` (None: to be built).
    lu_hg: Option<f64>,
    /// The model's state length.
    len: usize,
    /// The edges its moving bodies cross, and how many.
    edges: ([(usize, f64); MAX_EDGES], usize),
    /// Areas and flows of the interior stages, which nothing reads (kept, not copied out).
    scratch: Eval,
    /// The state a report point is evaluated at: its first `N` components written per point,
    /// the rest zero from the start (no zeroed state built per point).
    at: State,
}

/// A square matrix over the first `N` state components, row-major.
type Matrix<const N: usize> = [[f64; N]; N];

/// Accepted steps after which the Rosenbrock solver re-evaluates its Jacobian.
const JAC_MAX_AGE: u32 = 20;

/// LU factors of W = I - hg J with partial pivoting (in place, row permutation `perm`).
///
/// With the prescribed spool its row and column of J are zero, so W is block diagonal with a 1
/// for the spool: only the block of the other components is factored. The driven spool's row is
/// not zero ([`Model::jacobian_into`]): then the whole matrix is.
#[derive(Clone, Copy, Debug)]
struct Lu<const N: usize> {
    m: Matrix<N>,
    perm: [usize; N],
    inv_diag: Vector<N>,
    /// The block starts here ([`lu_start`]) ...
    start: usize,
    /// ... and ends here ([`Model::len`]).
    end: usize,
}

/// First index of the factored block: 1 with the prescribed spool (index 0, the spool, is the
/// identity), 0 with the driven spool.
fn lu_start(model: &Model) -> usize {
    if model.c.spool_drive.is_some() { 0 } else { 1 }
}

impl<const N: usize> Lu<N> {
    /// Factor W = I - hg `jac` in place (Gaussian elimination with partial pivoting) on the
    /// block past the spool, up to `end`. A zero pivot leaves a zero there; [`Lu::solve`] then
    /// produces non-finite values and the step is rejected.
    fn factor(&mut self, jac: &Matrix<N>, hg: f64, end: usize) {
        // the block's end as the constant N where the model fills the vectors (as in
        // [`Lu::solve`]): the loops get known trip counts, the arithmetic is the same
        if end == N { self.factor_to::<true>(jac, hg, end) } else { self.factor_to::<false>(jac, hg, end) }
    }

    /// [`Lu::factor`], up to `N` when `FULL` (then `end` is `N`).
    #[inline(always)]
    fn factor_to<const FULL: bool>(&mut self, jac: &Matrix<N>, hg: f64, end: usize) {
        let end = if FULL { N } else { end };
        let start = self.start;
        let m = &mut self.m;
        for (i, (wr, jr)) in m.iter_mut().zip(jac).enumerate().take(end) {
            for (wk, jk) in wr.iter_mut().zip(jr).take(end) {
                *wk = -hg * jk;
            }
            wr[i] += 1.0;
        }
        let perm = &mut self.perm;
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in start..end {
            let mut piv = k;
            let mut best = libm::fabs(m[k][k]);
            for (i, row) in m.iter().enumerate().take(end).skip(k + 1) {
                let v = libm::fabs(row[k]);
                if v > best {
                    best = v;
                    piv = i;
                }
            }
            if piv != k {
                m.swap(piv, k);
                perm.swap(piv, k);
            }
            let d = m[k][k];
            if d == 0.0 {
                continue;
            }
            let (top, below) = m.split_at_mut(k + 1);
            let pivot_row = &top[k];
            for row in below.iter_mut().take(end - (k + 1)) {
                let f = row[k] / d;
                row[k] = f;
                if f != 0.0 {
                    for (rj, pj) in row.iter_mut().zip(pivot_row.iter()).take(end).skip(k + 1) {
                        *rj -= f * pj;
                    }
                }
            }
        }
        let inv_diag = &mut self.inv_diag;
        *inv_diag = [0.0; N];
        for (i, v) in inv_diag.iter_mut().enumerate().take(end).skip(start) {
            *v = 1.0 / m[i][i];
        }
        self.end = end;
    }

    /// Solve W x = b.
    fn solve(&self, b: &Vector<N>) -> Vector<N> {
        // the block's start as a constant, so each loop compiles as it did before the driven
        // spool made it a choice (a run-time start cost the prescribed spool 8 % more
        // instructions per adaptive run)
        // and the block's end as the constant N where the model fills the vectors (the baseline
        // and every single soft switch circuit at N = 9), so the loops have known trip counts
        match (self.start == 0, self.end == N) {
            (true, true) => self.solve_from::<0, true>(b),
            (true, false) => self.solve_from::<0, false>(b),
            (false, true) => self.solve_from::<1, true>(b),
            (false, false) => self.solve_from::<1, false>(b),
        }
    }

    /// [`Lu::solve`] with the block starting at `START` (and ending at `N` when `FULL`).
    #[inline(always)]
    fn solve_from<const START: usize, const FULL: bool>(&self, b: &Vector<N>) -> Vector<N> {
        // outside the block W is the identity; inside, each x[i] is written before it is read
        let mut x = *b;
        let (start, end) = (START, if FULL { N } else { self.end });
        for i in start..end {
            let mut s = b[self.perm[i]];
            for (mij, xj) in self.m[i][start..i].iter().zip(&x[start..i]) {
                s -= mij * xj;
            }
            x[i] = s;
        }
        for i in (start..end).rev() {
            let mut s = x[i];
            for (mij, xj) in self.m[i][i + 1..end].iter().zip(&x[i + 1..end]) {
                s -= mij * xj;
            }
            x[i] = s * self.inv_diag[i];
        }
        x
    }
}

/// Put every held body of the circuit exactly where it is held, at rest: the linear solve of an
/// accepted step may leave rounding in its slots.
fn pin_held_bodies<const N: usize>(model: &Model, y: &mut Vector<N>) {
    for (ix, b) in model.system().bodies_with_slots() {
        if let Some(x) = b.hold() {
            y[ix] = x;
            y[ix + 1] = 0.0;
        }
    }
}

/// The state of a model from its vector.
#[inline(always)]
fn state<const N: usize>(model: &Model, y: &Vector<N>) -> State {
    let mut s = State::zeros(model.len());
    s.y[..N].copy_from_slice(y);
    s
}

/// The hybrid right-hand side of `model` at the state `s` into `d` (zero on entry) and `eval`:
/// [`Model::rhs_into`] with the components the modes hold (`frozen`, [`Modes::frozen`]) frozen;
/// returns the nodes' net inflows.
#[inline(always)]
fn hybrid_rhs<const N: usize>(
    model: &Model,
    phase: f64,
    s: &State,
    frozen: &[bool; N],
    d: &mut Vector<N>,
    eval: &mut Eval,
) -> PerNode {
    let q = model.rhs_into(phase, s, d, eval);
    for (dn, &held) in d.iter_mut().zip(frozen) {
        if held {
            *dn = 0.0;
        }
    }
    q
}

/// The hybrid right-hand side alone at `y` (counted in `stats`; areas and flows into the kept
/// `scratch`, which nothing reads; `y` copied into the kept state `at`, whose tail stays zero):
/// [`Integrator::derivative`] on the fields it uses, so a caller may hold other fields (the
/// Rosenbrock tableau) borrowed meanwhile.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn derivative<const N: usize>(
    model: &Model,
    stats: &mut SolveStats,
    scratch: &mut Eval,
    at: &mut State,
    phase: f64,
    y: &Vector<N>,
    frozen: &[bool; N],
) -> Vector<N> {
    let mut d = [0.0; N];
    stats.rhs_evals += 1;
    at.y[..N].copy_from_slice(y);
    hybrid_rhs(model, phase, at, frozen, &mut d, scratch);
    d
}

/// The first `N` components of a full-length array (the rest are zero for a model that fits).
#[inline(always)]
fn leading<const N: usize>(y: &[f64; MAX_STATES]) -> Vector<N> {
    let mut v = [0.0; N];
    v.copy_from_slice(&y[..N]);
    v
}

/// The step's cubic Hermite interpolant at fraction `th` of step `h`, in the components `slots`
/// (the rest zero): the whole state's `0..len`, or the nodes' pressures alone for the dense
/// peaks; each component's value is the same arithmetic either way.
#[inline]
#[allow(clippy::too_many_arguments)]
fn hermite<const N: usize>(
    y0: &Vector<N>,
    f0: &Vector<N>,
    y1: &Vector<N>,
    f1: &Vector<N>,
    h: f64,
    th: f64,
    slots: core::ops::Range<usize>,
) -> Vector<N> {
    let t2 = th * th;
    let t3 = t2 * th;
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + th;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    let mut out = [0.0; N];
    for i in slots {
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
    out
}

impl<'m, const N: usize> Integrator<'m, N> {
    fn new(model: &'m Model, opts: Options) -> Self {
        let ros = opts.method.rosenbrock();
        Integrator {
            model,
            tab: opts.method.tableau(),
            ros,
            jac_max_age: match (ros, opts.kept_lu) {
                (Some(t), _) if !t.w_method => 1,
                (Some(_), Some(k)) => k.jac_max_age,
                _ => JAC_MAX_AGE,
            },
            kept_ratio: match (ros, opts.kept_lu) {
                (Some(t), Some(k)) if t.w_method => Some(k.max_ratio),
                _ => None,
            },
            opts,
            nominal: leading(&model.nominal_scales()),
            stats: SolveStats::default(),
            jac: [[0.0; N]; N],
            jac_valid: false,
            jac_age: 0,
            lu: Lu { m: [[0.0; N]; N], perm: [0; N], inv_diag: [0.0; N], start: lu_start(model), end: lu_start(model) },
            lu_hg: None,
            len: model.len(),
            edges: edges(model),
            scratch: Eval::default(),
            at: State::zeros(model.len()),
        }
    }

    /// Order of the embedded solution, for the step-size controller.
    fn low_order(&self) -> f64 {
        match &self.ros {
            Some(t) => t.order_low as f64,
            None => self.tab.low_order,
        }
    }

    /// The hybrid right-hand side: [`Model::rhs`] with held components frozen, and the report's
    /// integrands at that point (built in place: no tuple of the derivative, the areas and flows
    /// and the inflows copied into it).
    #[inline]
    fn point(&mut self, phase: f64, y: &Vector<N>, m: &Modes) -> Point<N> {
        let mut p = Point::zero();
        self.point_into(phase, y, m, &mut p);
        p
    }

    /// [`Integrator::point`] written into `p` (the caller's buffer: no copy out).
    #[inline]
    fn point_into(&mut self, phase: f64, y: &Vector<N>, m: &Modes, p: &mut Point<N>) {
        let frozen = m.frozen::<N>(self.model);
        self.point_into_with(phase, y, m, &frozen, p);
    }

    /// [`Integrator::point_into`] with the modes' held components `frozen` already known.
    #[inline]
    fn point_into_with(&mut self, phase: f64, y: &Vector<N>, m: &Modes, frozen: &[bool; N], p: &mut Point<N>) {
        let model = self.model;
        self.at.y[..N].copy_from_slice(y);
        let s = &self.at;
        p.d = [0.0; N];
        // the areas and flows past the circuit's restrictions are never written: zero from
        // `Point::zero`, so only the circuit's own are (every one of them, by `eval_at`)
        self.stats.rhs_evals += 1;
        p.q = hybrid_rhs(model, phase, s, frozen, &mut p.d, &mut p.eval);
        p.rates = Integrals::rates(model, s, &p.eval.flows, &p.q, &m.clamps);
    }

    /// The hybrid right-hand side alone (interior stages, which the report does not sample);
    /// their areas and flows go to the kept scratch `Eval`, not copied out.
    #[inline]
    fn derivative(&mut self, phase: f64, y: &Vector<N>, m: &Modes) -> Vector<N> {
        derivative(self.model, &mut self.stats, &mut self.scratch, &mut self.at, phase, y, &m.frozen::<N>(self.model))
    }

    /// One step of length `h` from `y0` with derivative `p0`, with its error estimate.
    /// The general Rosenbrock formulas (the default) write it in place into `out`.
    fn attempt_into(&mut self, phase: f64, h: f64, y0: &Vector<N>, p0: &Point<N>, m: &Modes, out: &mut Attempt<N>) {
        match self.opts.method {
            Method::Rosenbrock23 => *out = self.attempt_rosenbrock(phase, h, y0, p0, m),
            Method::BogackiShampine32 | Method::DormandPrince54 => *out = self.attempt_explicit(phase, h, y0, p0, m),
            _ => self.attempt_general_rosenbrock(phase, h, y0, p0, m, out),
        }
    }

    /// Weighted RMS norm of an error vector between states `y0` and `y1`.
    #[inline]
    fn norm(&self, e: &Vector<N>, y0: &Vector<N>, y1: &Vector<N>) -> f64 {
        // over the constant N where the state fills the vectors (the same sum, in order)
        if self.len == N { self.norm_to::<true>(e, y0, y1) } else { self.norm_to::<false>(e, y0, y1) }
    }

    /// [`Integrator::norm`], over the first `N` components when `FULL`.
    #[inline(always)]
    fn norm_to<const FULL: bool>(&self, e: &Vector<N>, y0: &Vector<N>, y1: &Vector<N>) -> f64 {
        let mut sum = 0.0;
        let len = if FULL { N } else { self.len };
        for n in 0..len {
            let mag = if libm::fabs(y0[n]) > libm::fabs(y1[n]) { libm::fabs(y0[n]) } else { libm::fabs(y1[n]) };
            let sc = self.opts.atol * self.nominal[n] + self.opts.rtol * mag;
            let r = e[n] / sc;
            sum += r * r;
        }
        crate::math::sqrt(sum / len as f64)
    }

    /// Jacobian of the hybrid right-hand side at `y0` (whose derivative is `p0`), into
    /// `self.jac`: the analytic [`Model::jacobian`] with the rows of held components zeroed, or
    /// forward differences. Kept out of line, with each restriction's partials inlined into it
    /// (see [`crate::components::Law::partials`]), away from the step's own code.
    #[inline(never)]
    fn jacobian(&mut self, phase: f64, y0: &Vector<N>, p0: &Point<N>, m: &Modes) {
        if !self.opts.analytic_jacobian {
            self.jac = self.jacobian_fd(phase, y0, p0, m);
            return;
        }
        self.stats.jacobians += 1;
        let len = self.len;
        self.model.jacobian_into(phase, &state(self.model, y0), &p0.eval, &mut self.jac);
        for (row, held) in self.jac.iter_mut().zip(m.frozen::<N>(self.model)).take(len) {
            if held {
                *row = [0.0; N];
            }
        }
    }

    /// Forward-difference Jacobian of the hybrid right-hand side at `y0` (whose derivative is
    /// `p0`); every column costs a right-hand side. The spool column is left out unless the spool
    /// is driven (the prescribed spool's motion depends on time alone).
    fn jacobian_fd(&mut self, phase: f64, y0: &Vector<N>, p0: &Point<N>, m: &Modes) -> Matrix<N> {
        self.stats.jacobians += 1;
        let mut j = [[0.0; N]; N];
        for col in self.lu.start..self.len {
            let mut y = *y0;
            let mut d = 1e-7 * self.nominal[col];
            let rel = 1e-7 * libm::fabs(y0[col]);
            if rel > d {
                d = rel;
            }
            // perturb away from the stops so the difference stays on one side of them
            let stops = self.model.system().body_at(col).is_some() || col == SPOOL;
            if stops && y0[col] > 0.5 * self.nominal[col] {
                d = -d;
            }
            y[col] += d;
            let d = y[col] - y0[col];
            let f = self.derivative(phase, &y, m);
            for (row, jr) in j.iter_mut().enumerate() {
                jr[col] = (f[row] - p0.d[row]) / d;
            }
        }
        j
    }

    /// LU factors of W = I - hg J, with J the (possibly reused) Jacobian at or before `y0`; the
    /// factors are kept while hg and the Jacobian are unchanged.
    fn factor(&mut self, phase: f64, hg: f64, y0: &Vector<N>, p0: &Point<N>, m: &Modes) {
        if !self.jac_valid {
            self.jacobian(phase, y0, p0, m);
            self.jac_valid = true;
            self.jac_age = 0;
            self.lu_hg = None;
        }
        match (self.lu_hg, self.kept_ratio) {
            (Some(f), _) if f == hg => return,
            (Some(f), Some(r)) if hg <= r * f && f <= r * hg => return,
            _ => {}
        }
        self.stats.lu_factorizations += 1;
        self.lu.factor(&self.jac, hg, self.len);
        self.lu_hg = Some(hg);
    }

    /// One step of a general Rosenbrock method in transformed form ([`rosenbrock::Tableau`]);
    /// the report's integrals by the trapezoidal rule on the step's end points.
    fn attempt_general_rosenbrock(
        &mut self,
        phase: f64,
        h: f64,
        y0: &Vector<N>,
        p0: &Point<N>,
        m: &Modes,
        out: &mut Attempt<N>,
    ) {
        // the state's length as the constant N where the model fills the vectors (as in
        // [`Lu::solve`]): the stage loops get known trip counts, the arithmetic is the same
        if self.len == N {
            self.attempt_general_rosenbrock_to::<true>(phase, h, y0, p0, m, out)
        } else {
            self.attempt_general_rosenbrock_to::<false>(phase, h, y0, p0, m, out)
        }
    }

    /// [`Integrator::attempt_general_rosenbrock`], over the first `N` components when `FULL`
    /// (then the state's length is `N`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn attempt_general_rosenbrock_to<const FULL: bool>(
        &mut self,
        phase: f64,
        h: f64,
        y0: &Vector<N>,
        p0: &Point<N>,
        m: &Modes,
        out: &mut Attempt<N>,
    ) {
        let len = if FULL { N } else { self.len };
        let Some(gamma) = self.ros.as_ref().map(|t| t.gamma) else {
            unreachable!("a general Rosenbrock method has a tableau")
        };
        let hg = h * gamma;
        self.factor(phase, hg, y0, p0, m);
        // the components the modes hold, once for every stage and the end point
        let frozen = m.frozen::<N>(self.model);
        // the tableau by reference (a copy of it was 700 bytes per step), the stages' right-hand
        // sides through the fields they use
        let Some(t) = self.ros.as_ref() else { unreachable!("a general Rosenbrock method has a tableau") };
        let mut u = [[0.0; N]; rosenbrock::MAX_STAGES];
        let mut f = p0.d;
        for i in 0..t.stages {
            if i > 0 && t.new_f[i] {
                let mut yi = *y0;
                for (j, uj) in u.iter().enumerate().take(i) {
                    let a = t.a[i][j];
                    if a != 0.0 {
                        for n in 0..len {
                            yi[n] += a * uj[n];
                        }
                    }
                }
                f = derivative(self.model, &mut self.stats, &mut self.scratch, &mut self.at, phase, &yi, &frozen);
            }
            let mut r = f;
            for (j, uj) in u.iter().enumerate().take(i) {
                let c = t.c[i][j] / h;
                if c != 0.0 {
                    for n in 0..len {
                        r[n] += c * uj[n];
                    }
                }
            }
            let mut v = self.lu.solve(&r);
            for vn in v.iter_mut() {
                *vn *= hg;
            }
            u[i] = v;
        }
        let mut y1 = *y0;
        let mut e = [0.0; N];
        for (i, ui) in u.iter().enumerate().take(t.stages) {
            for n in 0..len {
                y1[n] += t.m[i] * ui[n];
                e[n] += t.e[i] * ui[n];
            }
        }
        out.y1 = y1;
        self.point_into_with(phase, &out.y1, m, &frozen, &mut out.end);
        out.integrals = Integrals::default();
        out.integrals.add_scaled(0.5 * h, &p0.rates);
        out.integrals.add_scaled(0.5 * h, &out.end.rates);
        out.err = self.norm(&e, y0, &out.y1);
    }

    /// One Rosenbrock 2(3) step (ode23s, autonomous within a segment so the time-derivative term
    /// vanishes); the report's integrals by the trapezoidal rule on the step's end points.
    /// Out of line, as [`Integrator::attempt_explicit`]: a method other than the default keeps
    /// its code away from the default's step.
    #[inline(never)]
    fn attempt_rosenbrock(&mut self, phase: f64, h: f64, y0: &Vector<N>, p0: &Point<N>, m: &Modes) -> Attempt<N> {
        let len = self.len;
        const D: f64 = 1.0 / (2.0 + core::f64::consts::SQRT_2);
        const E32: f64 = 6.0 + core::f64::consts::SQRT_2;
        self.factor(phase, h * D, y0, p0, m);
        let f0 = &p0.d;
        let k1 = self.lu.solve(f0);
        let mut y_mid = *y0;
        for n in 0..len {
            y_mid[n] += 0.5 * h * k1[n];
        }
        let f1 = self.derivative(phase, &y_mid, m);
        let mut r = [0.0; N];
        for n in 0..len {
            r[n] = f1[n] - k1[n];
        }
        let mut k2 = self.lu.solve(&r);
        let mut y1 = *y0;
        for n in 0..len {
            k2[n] += k1[n];
            y1[n] += h * k2[n];
        }
        let end = self.point(phase, &y1, m);
        for n in 0..len {
            r[n] = end.d[n] - E32 * (k2[n] - f1[n]) - 2.0 * (k1[n] - f0[n]);
        }
        let k3 = self.lu.solve(&r);
        let mut e = [0.0; N];
        for n in 0..len {
            e[n] = h / 6.0 * (k1[n] - 2.0 * k2[n] + k3[n]);
        }
        let mut integrals = Integrals::default();
        integrals.add_scaled(0.5 * h, &p0.rates);
        integrals.add_scaled(0.5 * h, &end.rates);
        let err = self.norm(&e, y0, &y1);
        Attempt { y1, end, err, integrals }
    }

    /// One embedded explicit Runge-Kutta step; the integrals with the same weights.
    #[inline(never)]
    fn attempt_explicit(&mut self, phase: f64, h: f64, y0: &Vector<N>, p0: &Point<N>, m: &Modes) -> Attempt<N> {
        let len = self.len;
        let tab = self.tab;
        let s = tab.stages;
        let mut k = [[0.0; N]; 7];
        k[0] = p0.d;
        let mut integrals = Integrals::default();
        integrals.add_scaled(h * tab.b[0], &p0.rates);
        let mut end = *p0;
        let mut y1 = *y0;
        for i in 1..s {
            let mut yi = *y0;
            for (j, kj) in k.iter().enumerate().take(i) {
                let a = tab.a[i][j];
                if a != 0.0 {
                    for n in 0..len {
                        yi[n] += h * a * kj[n];
                    }
                }
            }
            let pi = self.point(phase, &yi, m);
            k[i] = pi.d;
            if tab.b[i] != 0.0 {
                integrals.add_scaled(h * tab.b[i], &pi.rates);
            }
            if i == s - 1 {
                // first same as last: the last stage is the solution
                y1 = yi;
                end = pi;
            }
        }
        let mut e = [0.0; N];
        for (n, en) in e.iter_mut().enumerate().take(len) {
            let mut acc = 0.0;
            for (i, ki) in k.iter().enumerate().take(s) {
                acc += tab.e[i] * ki[n];
            }
            *en = h * acc;
        }
        let err = self.norm(&e, y0, &y1);
        Attempt { y1, end, err, integrals }
    }

    /// The event functions at state `y` (net inflows `q`) in modes `m`; an event fires where
    /// its function becomes negative. Functions are >= 0 in the modes they are built for.
    fn events(&self, y: &Vector<N>, q: &PerNode, m: &Modes, sides: &Sides) -> [f64; N_EVENTS] {
        with_shape!(self.model.system(), s => self.events_in(y, q, m, sides, s))
    }

    /// [`Integrator::events`] for a system of shape `s`.
    #[inline(always)]
    fn events_in<S: Shape>(&self, y: &Vector<N>, q: &PerNode, m: &Modes, sides: &Sides, s: S) -> [f64; N_EVENTS] {
        let model = self.model;
        let sys = model.system();
        let mut g = [INACTIVE; N_EVENTS];
        // the port pressures a body at a stop is pushed by, built once for all of them (the
        // acceleration of [`Model::acceleration`], from the same pressures)
        let mut p: Option<crate::components::Pressures> = None;
        for (i, b) in sys.bodies[..s.bodies(sys)].iter().enumerate() {
            let ix = s.body_slot(sys, i);
            if b.is_free() {
                let x = y[ix];
                (g[2 * i], g[2 * i + 1]) = match m.bodies[i] {
                    Contact::Free => (x, b.travel - x),
                    contact => {
                        let p = p.get_or_insert_with(|| model.c.env.pressures(y, s.nodes(sys)));
                        let acc = b.acceleration(p, x, y[ix + 1]);
                        if contact == Contact::AtLow { (-acc, INACTIVE) } else { (INACTIVE, acc) }
                    }
                };
            }
        }
        let (edges, n_edges) = &self.edges;
        for (e, &(slot, x_edge)) in edges.iter().enumerate().take(*n_edges) {
            let u = y[slot] - x_edge;
            g[EV_EDGE + e] = if sides[e] { u } else { -u };
        }
        let floor = model.c.pressure_floor;
        for n in 0..s.nodes(sys) {
            g[EV_FLOOR + n] = if m.clamps[n] { q[n] } else { y[node_slot(n)] - floor };
        }
        // the driven spool's travel limits: it moves inside [0, x_max] and is held at either end
        // (its velocity is 0 there, [`crate::valve::SpoolDrive::velocity`]), so each function
        // stays >= 0 and fires only when a step runs past the limit
        if model.c.spool_drive.is_some() {
            g[EV_SPOOL] = y[SPOOL];
            g[EV_SPOOL + 1] = model.c.spool_stroke - y[SPOOL];
        }
        g
    }

    /// Which side of each edge its body is on at `y`.
    fn sides(&self, y: &Vector<N>) -> Sides {
        let mut s = [false; MAX_EDGES];
        let (edges, n_edges) = &self.edges;
        for (side, &(slot, x_edge)) in s.iter_mut().zip(edges.iter()).take(*n_edges) {
            *side = y[slot] >= x_edge;
        }
        s
    }

    /// One accepted step from `y` (derivative `p0`) in modes `m`, not past `bound`, shortened to
    /// the first state event on it: rejected attempts shrink the step, an event found inside
    /// the step is aimed at by a retry of the right length. `h` is the step to try, updated to
    /// the proposal for the next one; `attempts` counts tries against the chattering guard;
    /// `phase` is where the right-hand side is evaluated and `t_now` the time errors name.
    #[allow(clippy::too_many_arguments)]
    fn accepted_step(
        &mut self,
        phase: f64,
        y: &Vector<N>,
        p0: &Point<N>,
        modes: &Modes,
        bound: &Bound,
        h: &mut f64,
        attempts: &mut u64,
        t_now: f64,
        keep_h_at_bound: bool,
        att: &mut Attempt<N>,
    ) -> Result<Accepted, Error> {
        let sides = self.sides(y);
        let g0 = self.events(y, &p0.q, modes, &sides);
        let mut aim: Option<usize> = None;
        let mut forced_h: Option<f64> = None;
        let (h_used, reached) = loop {
            let mut hs = forced_h.unwrap_or(*h);
            if hs > self.opts.h_max {
                hs = self.opts.h_max;
            }
            let mut reached = false;
            if hs >= bound.h * (1.0 - 1e-9) {
                hs = bound.h;
                reached = true;
            } else if forced_h.is_none() && hs > 0.5 * bound.h {
                hs = 0.5 * bound.h;
            }
            *attempts += 1;
            if *attempts > MAX_ATTEMPTS_PER_PERIOD {
                return Err(Error::StepTooSmall { t: t_now, state: self.model.named(&state(self.model, y)) });
            }
            self.attempt_into(phase, hs, y, p0, modes, att);
            if att.err.is_nan() || att.err > 1.0 {
                self.stats.rejected += 1;
                if self.kept_ratio.is_some() {
                    // a kept LU: renew what the rejected step may have suffered from, the
                    // Jacobian when it is not fresh, else the factors (for the next h)
                    if self.jac_age > 0 && self.opts.kept_lu.is_some_and(|k| k.refresh_on_reject) {
                        self.jac_valid = false;
                    } else {
                        self.lu_hg = None;
                    }
                }
                let fac = if att.err.is_finite() {
                    let f = 0.9 * step_factor(att.err, self.low_order());
                    if f < 0.2 { 0.2 } else { f }
                } else {
                    0.2
                };
                *h = hs * fac;
                forced_h = None;
                aim = None;
                if *h < MIN_STEP {
                    return Err(Error::StepTooSmall { t: t_now, state: self.model.named(&state(self.model, y)) });
                }
                continue;
            }
            // events on [0, hs]
            let g1 = self.events(&att.y1, &att.end.q, modes, &sides);
            let mut first: Option<(usize, f64)> = None;
            for k in 0..N_EVENTS {
                if g1[k] < 0.0 && g0[k] != INACTIVE {
                    // bisection on the interpolant for the far side of the crossing
                    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
                    if g0[k] >= 0.0 && is_release(k, modes) {
                        // leaving a stop or the floor: the event function is a smooth function
                        // of the pressures; the secant on the step's own end values is robust
                        // where the cubic interpolant of stiff pressures is not
                        hi = g0[k] / (g0[k] - g1[k]);
                    } else if g0[k] >= 0.0 {
                        while (hi - lo) * hs > EVENT_TIME_TOL {
                            let mid = 0.5 * (lo + hi);
                            let ym = hermite(y, &p0.d, &att.y1, &att.end.d, hs, mid, 0..self.len);
                            let mut qm = [0.0; MAX_NODES];
                            for (n, qn) in qm.iter_mut().enumerate() {
                                *qn = p0.q[n] + mid * (att.end.q[n] - p0.q[n]);
                            }
                            let gm = self.events(&ym, &qm, modes, &sides)[k];
                            if gm < 0.0 {
                                hi = mid;
                            } else {
                                lo = mid;
                            }
                        }
                    } else {
                        hi = 0.0;
                    }
                    if first.is_none_or(|(_, t)| hi < t) {
                        first = Some((k, hi));
                    }
                }
            }
            match first {
                Some((k, th)) if (1.0 - th) * hs > EVENT_TIME_TOL && aim.is_none() => {
                    // shorten the step to just past the event and take it again
                    let mut hn = th * hs;
                    let floor = if MIN_EVENT_STEP < 0.5 * hs { MIN_EVENT_STEP } else { 0.5 * hs };
                    if hn < floor {
                        hn = floor;
                    }
                    aim = Some(k);
                    forced_h = Some(hn);
                    self.stats.rejected += 1;
                    continue;
                }
                Some((k, _)) => {
                    aim = Some(k);
                    break (hs, reached);
                }
                None => break (hs, reached),
            }
        };
        // the step-size proposal for the next step
        if forced_h.is_none() || h_used >= *h {
            let err = if att.err > 1e-10 { att.err } else { 1e-10 };
            let mut fac = 0.9 * step_factor(err, self.low_order());
            if fac > 5.0 {
                fac = 5.0;
            }
            // keep the step (and the factored W) unless it would grow by more than a quarter
            let proposal = if (1.0..1.25).contains(&fac) { h_used } else { h_used * fac };
            // a step cut short by the end of a co-simulation stretch keeps the size it had
            *h = if keep_h_at_bound && reached && h_used < *h && proposal < *h { *h } else { proposal };
        }
        Ok(Accepted { h_used, reached, aim, sides })
    }

    /// The spool's next time boundary from `phase` and spool position `spool` in `motion`: the
    /// next schedule breakpoint, or the instant the prescribed spool reaches a port edge or a
    /// travel limit first. The driven spool's edges and limits are state events instead
    /// ([`Integrator::events`]): its velocity depends on the state.
    fn bound(&self, phase: f64, spool: f64, motion: SpoolMotion, sched_next: f64) -> Bound {
        let c = &self.model.c;
        let mut b = Bound { h: sched_next - phase, phase: Some(sched_next), spool: None };
        if c.spool_drive.is_some() {
            return b;
        }
        let v = valve::spool_velocity(spool, motion, c.spool_stroke, c.spool_speed_load, c.spool_speed_tank);
        let edges = [0.0, c.load_port_height, c.tank_start, c.spool_stroke];
        let mut best: Option<(f64, f64)> = None;
        for &e in edges.iter() {
            let ahead = if v > 0.0 {
                e > spool
            } else if v < 0.0 {
                e < spool
            } else {
                false
            };
            if ahead {
                let t = (e - spool) / v;
                if best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, e));
                }
            }
        }
        if let Some((t, e)) = best {
            if t < b.h * (1.0 - 1e-12) {
                b = Bound { h: t, phase: None, spool: Some(e) };
            } else if t <= b.h * (1.0 + 1e-12) {
                b.spool = Some(e);
            }
        }
        b
    }
}

/// err^(-1/(q+1)) for an embedded solution of order q (cube root for the order-2 formulas).
#[inline]
fn step_factor(err: f64, low_order: f64) -> f64 {
    if low_order == 2.0 {
        1.0 / libm::cbrt(err)
    } else if low_order == 3.0 {
        1.0 / crate::math::sqrt(crate::math::sqrt(err))
    } else {
        libm::pow(err, -1.0 / (low_order + 1.0))
    }
}

/// Whether event `k` in modes `m` is a body leaving its stop or a pressure leaving the floor.
fn is_release(k: usize, m: &Modes) -> bool {
    if k < EV_EDGE {
        m.bodies[k / 2] != Contact::Free
    } else if (EV_FLOOR..EV_SPOOL).contains(&k) {
        m.clamps[k - EV_FLOOR]
    } else {
        false
    }
}

/// The next schedule breakpoint (or the period end T) strictly after `phase`.
fn next_breakpoint(s: &Schedule, phase: f64) -> f64 {
    let mut next = s.period;
    for b in s.breakpoints() {
        if b > phase && b < next {
            next = b;
        }
    }
    next
}

/// Modes implied by a state: bodies on a stop and pressing into it are held there.
fn settle<const N: usize>(model: &Model, y: &mut Vector<N>, m: &mut Modes) {
    for (i, b) in model.system().bodies().iter().enumerate() {
        if b.is_free() {
            settle_body(model, y, m, i);
        }
    }
}

/// Snap body `i` onto a stop it has reached and choose its contact.
fn settle_body<const N: usize>(model: &Model, y: &mut Vector<N>, m: &mut Modes, i: usize) {
    let sys = model.system();
    let ix = sys.body_slot(i);
    let iv = ix + 1;
    let max = sys.bodies[i].travel;
    let mut at_rest = *y;
    at_rest[iv] = 0.0;
    let a = model.acceleration(i, &state(model, &at_rest));
    let contact = &mut m.bodies[i];
    if y[ix] <= 0.0 && y[iv] <= 0.0 {
        y[ix] = 0.0;
        y[iv] = 0.0;
        *contact = if a > 0.0 { Contact::Free } else { Contact::AtLow };
    } else if y[ix] >= max && y[iv] >= 0.0 {
        y[ix] = max;
        y[iv] = 0.0;
        *contact = if a < 0.0 { Contact::Free } else { Contact::AtHigh };
    } else {
        *contact = Contact::Free;
    }
}

/// Simulate a case to cyclic steady state with the adaptive solver, showing each accepted step
/// to `obs`. Same report as the thesis solver's [`crate::simulate::simulate_with`].
pub fn simulate_with<O: Observer>(case: &Case, opts: &Options, obs: &mut O) -> Result<Outcome, Error> {
    let mut model = Model::new(case)?;
    model.set_laminar_pressure(opts.laminar_pressure);
    let model = model;
    // compiled for three sizes: the single soft switch circuits (9 components at most), the
    // twin and accumulator circuits (16), and the largest the component lists allow
    match model.len() {
        0..=9 => run_sized::<9, O>(&model, opts, obs),
        10..=16 => run_sized::<16, O>(&model, opts, obs),
        _ => run_sized::<MAX_STATES, O>(&model, opts, obs),
    }
}

/// [`simulate_with`] with vectors of `N` components (`N` at least the model's length).
fn run_sized<const N: usize, O: Observer>(model: &Model, opts: &Options, obs: &mut O) -> Result<Outcome, Error> {
    assert!(model.len() <= N, "a model of {} components does not fit vectors of {N}", model.len());
    let mut run = AdaptiveRun::<N>::new(model, opts, obs.sample_interval().filter(|d| *d > 0.0));
    let done = run_periods(model, &mut run, obs)?;
    let evidence = SolverEvidence { adaptive_tolerances: Some((opts.rtol, opts.atol)), ..SolverEvidence::default() };
    Ok(done.into_outcome(model, &evidence, run.it.stats, state(model, &run.y)))
}

/// The adaptive solver's march through a periodic run: the integrator, the continuous and
/// discrete state, and what carries over from step to step.
struct AdaptiveRun<'m, const N: usize> {
    model: &'m Model,
    it: Integrator<'m, N>,
    opts: Options,
    y: Vector<N>,
    modes: Modes,
    prev_open: (bool, bool),
    h: f64,
    /// Whether `p0` is the last accepted step's end point (first same as last), ...
    fsal: bool,
    /// ... the point the next step starts from (a kept buffer, as is `att`).
    p0: Point<N>,
    /// The step being attempted.
    att: Attempt<N>,
    total_steps: u64,
    sample_dt: Option<f64>,
    next_sample: u64,
    /// The instruments' meters, carried from period to period (rig option `instrument`).
    meters: Option<crate::instrument::Meters>,
}

impl<'m, const N: usize> AdaptiveRun<'m, N> {
    /// A run at time 0 from the initial state, bodies settled on their stops; with
    /// `sample_dt`, the observer is shown the dense output at its multiples.
    fn new(model: &'m Model, opts: &Options, sample_dt: Option<f64>) -> Self {
        let mut y = leading::<N>(&model.initial_state().y);
        let mut modes = Modes::FREE;
        settle(model, &mut y, &mut modes);
        let first = model.ports_open(&model.eval(&state(model, &y)));
        AdaptiveRun {
            model,
            it: Integrator::new(model, *opts),
            opts: *opts,
            y,
            modes,
            prev_open: first,
            h: 1e-6_f64.min(opts.h_max),
            fsal: false,
            p0: Point::zero(),
            att: Attempt::zero(),
            total_steps: 0,
            sample_dt,
            next_sample: 1,
            meters: crate::instrument::Meters::for_model(model),
        }
    }
}

impl<const N: usize> PeriodStepper for AdaptiveRun<'_, N> {
    fn period<O: Observer>(&mut self, period: u32, obs: &mut O) -> Result<PeriodAccumulator, Error> {
        let model = self.model;
        let c = &model.c;
        let opts = &self.opts;
        let sched = c.schedule;
        let period_len = sched.period;
        let it = &mut self.it;
        let (mut y, mut modes, mut prev_open, mut phase, mut h) = (self.y, self.modes, self.prev_open, 0.0, self.h);
        let mut fsal = self.fsal;
        let p0 = &mut self.p0;
        let att = &mut self.att;
        let mut total_steps = self.total_steps;
        let mut it_count: u64 = 0;
        let sample_dt = self.sample_dt;
        let mut next_sample = self.next_sample;
        let mut acc = PeriodAccumulator::new(model, &state(model, &y));
        acc.start_instrument(model, self.meters);
        let n_nodes = model.system().n_nodes;
        loop {
            // --- the segment: constant spool motion up to the next time boundary
            let sched_next = next_breakpoint(&sched, phase);
            let seg_phase = 0.5 * (phase + sched_next);
            let motion = sched.motion(seg_phase);
            let bound = it.bound(phase, y[SPOOL], motion, sched_next);
            if !fsal {
                it.point_into(seg_phase, &y, &modes, p0);
            }
            fsal = false;
            // --- one accepted step (possibly shortened to an event)
            let t_now = period as f64 * period_len + phase;
            let Accepted { h_used, reached: reached_bound, aim, sides } =
                it.accepted_step(seg_phase, &y, p0, &modes, &bound, &mut h, &mut it_count, t_now, false, att)?;
            // where the spool is over the step: the prescribed spool mid-segment, the driven one
            // mid-step (its edges end steps, so a step is on one side of each)
            let s_mid = if c.spool_drive.is_some() {
                0.5 * (y[SPOOL] + att.y1[SPOOL])
            } else {
                let v = valve::spool_velocity(y[SPOOL], motion, c.spool_stroke, c.spool_speed_load, c.spool_speed_tank);
                y[SPOOL] + 0.5 * bound.h * v
            };
            let load_open =
                crate::components::load_path::load_port_area(s_mid, c.load_port_height, c.load_port_base) > 0.0;
            let tank_open = s_mid > c.tank_start;
            let y0 = y;
            let mut y1 = att.y1;
            let phase0 = phase;
            phase = match (reached_bound, bound.phase) {
                (true, Some(p)) => p,
                _ => phase + h_used,
            };
            if let (true, Some(sp)) = (reached_bound, bound.spool) {
                y1[SPOOL] = sp;
            }
            pin_held_bodies(model, &mut y1);
            model.check(period as f64 * period_len + phase, &state(model, &y1))?;
            // --- apply the event at the step's end
            let mut stop_energy = 0.0;
            let mut changed = reached_bound;
            if let Some(k) = aim {
                it.stats.events += 1;
                changed = true;
                apply_event(model, &it.edges, k, &mut y1, &mut modes, &att.end, &mut stop_energy, &sides);
            }
            if reached_bound {
                it.stats.events += 1;
            }
            it.stats.steps += 1;
            total_steps += 1;
            let before = state(model, &y0);
            let after = state(model, &y1);
            if opts.dense_peaks {
                let nodes = node_slot(0)..node_slot(n_nodes);
                for th in [0.25, 0.5, 0.75] {
                    let ym = hermite(&y0, &p0.d, &att.y1, &att.end.d, h_used, th, nodes.clone());
                    acc.note_pressures(&ym, n_nodes);
                }
            }
            acc.add_span(
                model,
                &SpanRecord {
                    phase_start: phase0,
                    phase_end: phase,
                    dt: h_used,
                    before: &before,
                    after: &after,
                    integrals: &att.integrals,
                    motion,
                    load_open,
                    tank_open,
                    prev_open,
                    stop_energy,
                    clamped: modes.any_clamped(),
                },
            );
            prev_open = (load_open, tank_open);
            y = y1;
            match sample_dt {
                None => obs.observe(&Sample {
                    model,
                    period,
                    t: period as f64 * period_len + phase,
                    phase,
                    load_command: sched.load_command(phase0),
                    state: &after,
                    eval: &att.end.eval,
                }),
                Some(dt_s) => {
                    // dense output: the step's cubic Hermite interpolant at each sample time in it
                    let t0 = period as f64 * period_len + phase0;
                    loop {
                        let ts = next_sample as f64 * dt_s;
                        let th = (ts - t0) / h_used;
                        if th > 1.0 + 1e-9 {
                            break;
                        }
                        let ys = if th >= 1.0 {
                            after
                        } else {
                            let mut v = hermite(
                                &y0,
                                &p0.d,
                                &att.y1,
                                &att.end.d,
                                h_used,
                                if th > 0.0 { th } else { 0.0 },
                                0..it.len,
                            );
                            // the prescribed spool moves linearly over a step; the driven
                            // spool keeps the interpolant's value
                            if c.spool_drive.is_none() {
                                v[SPOOL] = y0[SPOOL] + (y1[SPOOL] - y0[SPOOL]) * th;
                            }
                            state(model, &v)
                        };
                        let ph = phase0 + th * h_used;
                        let eval = model.eval(&ys);
                        obs.observe(&Sample {
                            model,
                            period,
                            t: ts,
                            phase: ph,
                            load_command: sched.load_command(ph),
                            state: &ys,
                            eval: &eval,
                        });
                        next_sample += 1;
                    }
                }
            }
            if !changed {
                // the end point becomes the next start; the old start is the next attempt's buffer
                core::mem::swap(p0, &mut att.end);
                fsal = true;
            }
            it.jac_age += 1;
            if changed || it.jac_age >= it.jac_max_age {
                it.jac_valid = false;
            }
            if !(reached_bound && bound.phase == Some(period_len)) {
                if total_steps % STOP_CHECK_STEPS == 0 && obs.stop_requested() {
                    return Err(Error::Interrupted { t: period as f64 * period_len + phase });
                }
                continue;
            }
            // --- period boundary
            self.y = y;
            self.modes = modes;
            self.prev_open = prev_open;
            self.h = h;
            self.fsal = fsal;
            self.total_steps = total_steps;
            self.next_sample = next_sample;
            self.meters = acc.instrument_meters();
            return Ok(acc);
        }
    }

    fn state(&self) -> State {
        state(self.model, &self.y)
    }

    fn total_steps(&self) -> u64 {
        self.total_steps
    }

    fn stats(&self) -> SolveStats {
        self.it.stats
    }
}

/// Apply state event `k` at the end state `y` of the step that reached it (`edges`: the
/// integrator's edges; `sides`: which side of each its body was on at the step's start).
#[allow(clippy::too_many_arguments)]
fn apply_event<const N: usize>(
    model: &Model,
    edges: &([(usize, f64); MAX_EDGES], usize),
    k: usize,
    y: &mut Vector<N>,
    m: &mut Modes,
    end: &Point<N>,
    stop_energy: &mut f64,
    sides: &Sides,
) {
    let sys = model.system();
    if k < EV_EDGE {
        let (i, high) = (k / 2, k % 2 == 1);
        let b = &sys.bodies[i];
        let ix = sys.body_slot(i);
        let iv = ix + 1;
        let contact = m.bodies[i];
        if contact == Contact::Free {
            // impact: snap onto the stop; a piston's kinetic energy goes to the ledger
            if b.energy.is_some() {
                *stop_energy += 0.5 * b.mass * y[iv] * y[iv];
            }
            y[ix] = if high { b.travel } else { 0.0 };
            y[iv] = 0.0;
            let a = model.acceleration(i, &state(model, y));
            m.bodies[i] = match (high, a) {
                (false, a) if a > 0.0 => Contact::Free,
                (false, _) => Contact::AtLow,
                (true, a) if a < 0.0 => Contact::Free,
                _ => Contact::AtHigh,
            };
        } else {
            let a = model.acceleration(i, &state(model, y));
            let leaves = if contact == Contact::AtLow { a > 0.0 } else { a < 0.0 };
            if leaves {
                m.bodies[i] = Contact::Free;
            }
        }
    } else if k < EV_FLOOR {
        // an edge (the lock port's unlock point): land on the far side of it
        let e = k - EV_EDGE;
        let (slot, xu) = edges.0[e];
        if sides[e] {
            if y[slot] >= xu {
                y[slot] = xu - 4.0 * f64::EPSILON * xu;
            }
        } else if y[slot] < xu {
            y[slot] = xu;
        }
    } else if k >= EV_SPOOL {
        // the driven spool at a travel limit: land on it, where its velocity is 0
        y[SPOOL] = if k == EV_SPOOL { 0.0 } else { model.c.spool_stroke };
    } else {
        let n = k - EV_FLOOR;
        let q = end.q[n];
        if m.clamps[n] {
            if q > 0.0 {
                m.clamps[n] = false;
            }
        } else {
            y[node_slot(n)] = model.c.pressure_floor;
            m.clamps[n] = q < 0.0;
        }
    }
}

#[cfg(all(test, feature = "preset"))]
mod tests {
    use super::*;
    use crate::periodic::NoObserver;

    fn model(name: &str) -> Model {
        let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
        let case = crate::preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case;
        let mut m = Model::new(&case).unwrap_or_else(|e| panic!("{e}"));
        m.set_laminar_pressure(Options::from_case(&case).laminar_pressure);
        m
    }

    /// Two periods at vector length `N` (the run's outcome as text, so NaNs compare too).
    fn outcome<const N: usize>(m: &Model) -> String {
        let mut opts = Options::from_case(&m.case);
        opts.rtol = 1e-4;
        let mut run = AdaptiveRun::<N>::new(m, &opts, None);
        let mut obs = NoObserver;
        let mut text = String::new();
        for period in 0..2 {
            let acc = run.period(period, &mut obs).unwrap_or_else(|e| panic!("{e}"));
            let y = state(m, &run.y);
            text += &format!("{:?} {y:?}\n", acc.finish(m, &y));
        }
        text + &format!("{:?}", run.it.stats)
    }

    /// The size `simulate_with` picks changes nothing: the baseline (a 9-component circuit) and
    /// the twin (16) give the same bits at their own size as at the largest.
    #[test]
    fn every_compiled_size_gives_the_same_bits() {
        let base = model("baseline.toml");
        assert!(base.len() <= 9, "the baseline has {} components", base.len());
        assert_eq!(outcome::<9>(&base), outcome::<MAX_STATES>(&base));
        let twin = model("twin.toml");
        assert!((10..=16).contains(&twin.len()), "the twin has {} components", twin.len());
        assert_eq!(outcome::<16>(&twin), outcome::<MAX_STATES>(&twin));
    }
}
