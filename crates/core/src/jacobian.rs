//! The analytic Jacobian of [`Model::rhs`] (Eqs 2.3-2.35 and 4.2 differentiated by the chain
//! rule), for the adaptive solver's linearly implicit steps.
//!
//! Rows and columns follow [`State::to_array`]. The spool column is zero: the spool's motion is
//! prescribed (Eq 4.3) and port areas are smooth inside a step. Where an orifice law has a kink
//! (a check valve's threshold, a leakage length's branch) the one-sided derivative of the branch
//! the state is on is used; stops and clamps are applied by the solver.

use crate::circuit::LoadPath;
use crate::math;
use crate::model::{Eval, Model};
use crate::orifice;
use crate::piston;
use crate::relief;
use crate::state::State;

/// A square matrix over [`State::to_array`]'s components, row-major: `m[row][column]`.
pub type Matrix = [[f64; State::LEN]; State::LEN];

const PS: usize = 1;
const PB: usize = 2;
const XP: usize = 3;
const VP: usize = 4;
const XL: usize = 5;
const VL: usize = 6;
const XT: usize = 7;
const VT: usize = 8;
const XPP: usize = 9;
const VPP: usize = 10;

impl Model {
    /// d f / d y of Eqs 2.9-2.35 (the right-hand side [`Model::rhs`]) at state `y`.
    pub fn jacobian(&self, y: &State) -> Matrix {
        self.jacobian_with(y, &self.eval(y))
    }

    /// [`Model::jacobian`] given the areas and flows `e` at `y` (from [`Model::eval`]).
    pub fn jacobian_with(&self, y: &State, e: &Eval) -> Matrix {
        let c = &self.c;
        let mut j = [[0.0; State::LEN]; State::LEN];
        let a = &e.areas;
        let f = &e.flows;
        let k = c.sqrt_2_rho;
        let (pl, sp) = (c.laminar_pressure, c.sqrt_laminar_pressure);
        let slope = |dp: f64| math::signed_sqrt_laminar_slope(dp, pl, sp);
        let root = |dp: f64| math::signed_sqrt_laminar(dp, pl, sp);

        // partial derivatives of the net inflows q_s (Eq 2.12) and q_b (Eq 2.13)
        let mut dqs = [0.0; State::LEN];
        let mut dqb = [0.0; State::LEN];

        // Eq 2.16: valve load port and load-line check valve in series (or the check valve alone)
        let dp_load = y.p_switch - c.load_path_threshold;
        match c.components.load_path {
            LoadPath::Valve if dp_load > 0.0 && a.load_port > 0.0 => {
                dqs[PS] -= orifice::series(c.cd * a.load_port, c.load_line_cda) * k * slope(dp_load);
            }
            LoadPath::CheckValve if dp_load > 0.0 => dqs[PS] -= c.load_line_cda * k * slope(dp_load),
            _ => {}
        }
        // the relief valve
        if c.components.relief_valve {
            dqs[PS] -= relief::flow_slope(c.relief_gain, y.p_switch, c.tank_pressure, c.relief_crack);
        }
        // Eq 2.14: valve tank port
        dqs[PS] -= c.cd * a.tank_port * k * slope(y.p_switch - c.tank_pressure);
        // Eq 2.17: back check valve to load
        let dp_lcv = y.p_back - c.load_pressure - c.load_cv_crack;
        dqb[PB] -= c.cd * a.load_cv * k * slope(dp_lcv);
        dqb[XL] -= c.cd * core::f64::consts::PI * c.load_cv_diameter * k * root(dp_lcv);
        // Eq 2.18: tank check valve into the back volume
        let dp_tcv = c.tank_pressure - y.p_back - c.tank_cv_crack;
        dqb[PB] -= c.cd * a.tank_cv * k * slope(dp_tcv);
        dqb[XT] += c.cd * core::f64::consts::PI * c.tank_cv_diameter * k * root(dp_tcv);
        // Eqs 2.19 / 4.2: lock port (in series with the internal port)
        let dp_lock = y.p_back - c.tank_pressure;
        let area = c.cd * a.lock_port;
        let (lock_cda, dcda_darea) = match c.internal_port_cda {
            Some(cda_in) => (orifice::series(cda_in, area), orifice::series_slope(cda_in, area)),
            None => (area, 1.0),
        };
        let darea_dx = c.cd
            * piston::lock_port_area_slope(
                y.x_piston - c.unlock_distance,
                c.hole_diameter,
                c.groove_width,
                c.hole_count,
            );
        dqb[PB] -= lock_cda * k * slope(dp_lock);
        dqb[XP] -= dcda_darea * darea_dx * k * root(dp_lock);
        // Eqs 2.23-2.24: leakage past the piston
        let (lf_ps, lf_pb, lf_x) = c.leak.front_flow_partials(y.x_piston, y.p_switch, y.p_back);
        dqs[PS] -= lf_ps;
        dqs[PB] -= lf_pb;
        dqs[XP] -= lf_x;
        dqb[PS] += lf_ps;
        dqb[PB] += lf_pb;
        dqb[XP] += lf_x;
        let (lb_pb, lb_x) = c.leak.back_flow_partials(y.x_piston, y.p_back, c.tank_pressure);
        dqb[PB] -= lb_pb;
        dqb[XP] -= lb_x;
        // piston displacement flows
        dqs[VP] -= c.piston_area;
        dqb[VP] += c.piston_area;
        let passive = c.components.passive_piston.is_free();
        if passive {
            dqs[VPP] -= c.passive_area;
        }

        // Eqs 2.9-2.13: dP/dt = beta_e(P) / V(x) q
        let (q_s, q_b) = self.net_inflows(f, y.v_piston, y.v_passive);
        let (b_s, db_s) = c.bulk_switch.at_and_slope(y.p_switch);
        let (b_b, db_b) = c.bulk_back.at_and_slope(y.p_back);
        let (v_s, v_b) = self.volumes(y.x_piston, y.x_passive);
        for col in 0..State::LEN {
            j[PS][col] = b_s / v_s * dqs[col];
            j[PB][col] = b_b / v_b * dqb[col];
        }
        j[PS][PS] += db_s / v_s * q_s;
        j[PB][PB] += db_b / v_b * q_b;
        j[PS][XP] -= b_s * c.piston_area / (v_s * v_s) * q_s;
        j[PB][XP] += b_b * c.piston_area / (v_b * v_b) * q_b;
        if passive {
            j[PS][XPP] -= b_s * c.passive_area / (v_s * v_s) * q_s;
            // the passive piston ([`crate::passive`]): Eq 2.25 with the back side at tank
            let p = &c.passive;
            j[XPP][VPP] = 1.0;
            j[VPP][PS] = p.area_over_mass;
            j[VPP][XPP] = -p.rate_over_mass;
            j[VPP][VPP] = -p.friction_over_mass;
        }

        // Eq 2.25: the piston (its rows stay zero when it is held)
        if c.piston_hold.is_none() {
            let p = &c.piston;
            j[XP][VP] = 1.0;
            j[VP][PS] = p.area_over_mass;
            j[VP][PB] = -p.area_over_mass;
            j[VP][XP] = -p.rate_over_mass;
            j[VP][VP] = -p.friction_over_mass;
        }
        // Eqs 2.29-2.34: the discs
        let (dl, dt) = (&c.load_disc, &c.tank_disc);
        j[XL][VL] = 1.0;
        j[VL][PB] = dl.area_over_mass;
        j[VL][XL] = -dl.rate_over_mass;
        j[VL][VL] = -dl.friction_over_mass;
        j[XT][VT] = 1.0;
        j[VT][PB] = -dt.area_over_mass;
        j[VT][XT] = -dt.rate_over_mass;
        j[VT][VT] = -dt.friction_over_mass;
        j
    }
}
