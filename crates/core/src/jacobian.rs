//! The analytic Jacobian of [`Model::rhs`] (Eqs 2.3-2.35 and 4.2 differentiated by the chain
//! rule), for the adaptive solver's linearly implicit steps, assembled from the components'
//! own partial derivatives ([`crate::components::Law::partials`]).
//!
//! Rows and columns follow the state layout. The spool column is zero: port areas are smooth
//! inside a step, which ends at every port edge. The spool's row is zero for the prescribed
//! spool (Eq 4.3); for the driven spool (rig option `spool_flow_force_coefficient`) it is its
//! velocity's partials ([`crate::valve::SpoolDrive::velocity_partials`]) under the motion
//! commanded at the time the Jacobian is taken. Where an orifice law has a kink
//! (a check valve's threshold, a leakage length's branch) the one-sided derivative of the branch
//! the state is on is used; stops and clamps are applied by the solver. Each entry sums its
//! terms in the order the net inflows sum their flows: the restrictions, then the bodies'
//! displacement flows.

use crate::components::with_shape;
use crate::components::{
    Env, Law, MAX_NODES, MAX_RESTRICTIONS, MAX_STATES, PORTS, Pressures, RestrictionVisitor, SPOOL, Shape, System,
    node_slot, port_slot,
};
use crate::model::{Eval, Model};
use crate::state::State;

/// A square matrix over the state's components, row-major: `m[row][column]`.
pub type Matrix = [[f64; MAX_STATES]; MAX_STATES];

impl Model {
    /// d f / d y of Eqs 2.9-2.35 (the right-hand side [`Model::rhs`]) at time `t` (the spool
    /// motion it commands) and state `y`.
    pub fn jacobian(&self, t: f64, y: &State) -> Matrix {
        self.jacobian_with(t, y, &self.eval(y))
    }

    /// [`Model::jacobian`] given the areas and flows `e` at `y` (from [`Model::eval`]).
    pub fn jacobian_with(&self, t: f64, y: &State, e: &Eval) -> Matrix {
        let mut j = [[0.0; MAX_STATES]; MAX_STATES];
        self.jacobian_into(t, y, e, &mut j);
        j
    }

    /// [`Model::jacobian_with`] into the first `y.len` rows of `j`, a matrix of any size `N` at
    /// least `y.len` (later rows are left as they are: the solver keeps one matrix and never
    /// reads outside the leading block; columns past `y.len` are zero).
    pub fn jacobian_into<const N: usize>(&self, t: f64, y: &State, e: &Eval, j: &mut [[f64; N]; N]) {
        with_shape!(self.system(), s => self.jacobian_into_in(t, y, e, j, s))
    }

    /// [`Model::jacobian_into`] for a system of shape `s`.
    #[inline(always)]
    fn jacobian_into_in<const N: usize, S: Shape>(&self, t: f64, y: &State, e: &Eval, j: &mut [[f64; N]; N], s: S) {
        let sys = self.system();
        let (n_nodes, n_bodies) = (s.nodes(sys), s.bodies(sys));
        let nodes = &sys.nodes[..n_nodes];
        let bodies = || sys.bodies[..n_bodies].iter().enumerate().map(move |(i, b)| (s.body_slot(sys, i), b));
        // each body's displacement, with its nodes from the shape
        let displacing = || (0..n_bodies).filter_map(move |i| s.displaces(sys, i).map(|d| (s.body_slot(sys, i), d)));
        let env = &self.c.env;
        // y.len, from the shape: the thesis shape's constant 9 gives the loops over it known trip
        // counts
        let len = s.len(sys);
        assert!(len <= N, "a Jacobian of {len} components does not fit a {N} x {N} matrix");
        for row in j.iter_mut().take(len) {
            *row = [0.0; N];
        }

        // partial derivatives of each node's net inflow (Eqs 2.12-2.13): the restrictions' ...
        // one row per port: the tank's and the load's collect what leaves the circuit, unused
        let mut dq = [[0.0; N]; PORTS];
        let p = self.pressures_in(y, s);
        s.each_restriction(
            sys,
            &mut NetInflowPartials { env, p: &p, y: &y.y, areas: &e.areas, sys, shape: s, dq: &mut dq },
        );
        // ... then the bodies' displacement flows
        for (ix, d) in displacing() {
            dq[d.grows][ix + 1] -= d.area;
            if let Some(s) = d.shrinks {
                dq[s][ix + 1] += d.area;
            }
        }

        // Eqs 2.9-2.13: dP/dt = beta_e(P) / V(x) q (a gas-charged node's modulus in beta_e's place)
        let q = self.net_inflows_in(&e.flows, y, s);
        let vol = self.volumes_in(y, s);
        // every node's modulus and slope first, back to back: their chains of divisions are
        // independent, and the processor overlaps them only when nothing waits on one between
        let mut moduli = [(0.0, 0.0); MAX_NODES];
        for (n, (node, m)) in nodes.iter().zip(&mut moduli).enumerate() {
            *m = node.modulus_and_slope(y.y[node_slot(n)]);
        }
        for (n, &(b, db)) in moduli[..n_nodes].iter().enumerate() {
            let row = node_slot(n);
            let v = vol[n];
            for col in 0..len {
                j[row][col] = b / v * dq[n][col];
            }
            j[row][row] += db / v * q[n];
            for (ix, d) in displacing() {
                if d.grows == n {
                    j[row][ix] -= b * d.area / (v * v) * q[n];
                }
                if d.shrinks == Some(n) {
                    j[row][ix] += b * d.area / (v * v) * q[n];
                }
            }
        }

        // Eqs 2.25, 2.29-2.34: each moving body (a held body's rows stay zero), with a disc's flow
        // force when that option is on
        for (ix, body) in bodies() {
            if !body.is_free() {
                continue;
            }
            let d = &body.dynamics;
            j[ix][ix + 1] = 1.0;
            let (front, rear) = body.force_slots();
            if let Some(f) = front {
                j[ix + 1][f] += d.area_over_mass;
            }
            if let Some(r) = rear {
                j[ix + 1][r] -= d.area_over_mass;
            }
            j[ix + 1][ix] = -d.rate_over_mass;
            j[ix + 1][ix + 1] = -d.friction_over_mass;
            // a disc's flow force g x (dP - P_crack) (rig option; off: no entry changes):
            // d/dP_front = -g x, d/dP_rear = +g x, d/dx = -g (dP - P_crack)
            if let Some(ff) = body.flow_force {
                let x = y.y[ix];
                let dp = p[body.front.ix()] - p[body.rear.ix()];
                if let Some(f) = front {
                    j[ix + 1][f] -= ff.gain_over_mass * x;
                }
                if let Some(r) = rear {
                    j[ix + 1][r] += ff.gain_over_mass * x;
                }
                j[ix + 1][ix] -= ff.gain_over_mass * (dp - ff.crack);
            }
        }

        // Eq 2.2 / 4.3 driven: the spool's row (zero for the prescribed spool)
        if let Some(d) = &self.c.spool_drive {
            let dv = d.velocity_partials(env, &p, y.y[SPOOL], self.motion(t));
            let (lp, tp) = (&d.load_path, &d.tank_port);
            for (port, v) in [(lp.from, dv.load_from), (lp.to, dv.load_to), (tp.from, dv.tank_from)] {
                if let Some(slot) = port_slot(port) {
                    j[SPOOL][slot] += v;
                }
            }
            j[SPOOL][SPOOL] = dv.position;
        }
    }
}

/// Each restriction's partial derivatives into the rows of the net inflows of its two ports
/// (Eqs 2.12-2.13 differentiated): the Jacobian's visit of the restrictions.
struct NetInflowPartials<'a, const N: usize, S: Shape> {
    env: &'a Env,
    p: &'a Pressures,
    y: &'a [f64],
    areas: &'a [f64; MAX_RESTRICTIONS],
    sys: &'a System,
    shape: S,
    dq: &'a mut [[f64; N]; PORTS],
}

impl<const N: usize, S: Shape> RestrictionVisitor for NetInflowPartials<'_, N, S> {
    #[inline(always)]
    fn visit<L: Law>(&mut self, i: usize, r: &L) {
        let m = self.shape.meta(self.sys, i);
        for &(slot, d) in r.partials(self.env, self.p, self.y, self.areas[i]).iter() {
            self.dq[m.from.ix()][slot] -= d;
            self.dq[m.to.ix()][slot] += d;
        }
    }
}
