//! The valve's load path: the load port (Eqs 2.4-2.5) in series with the load-line check valve
//! (Eqs 2.15-2.16), or the check valve alone in the check-valve control circuit (section 4.3).
//! It ends at the fixed-pressure load port, or at the load-line node when rig option `load_line`
//! is on ([`super::load_line`]).

use super::{Env, Law, Line, Partials, Port, Pressures, SPOOL, port_slot};
use crate::math;
use crate::orifice;

/// How the switched volume delivers to the load: the route of the load path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// The 3-way valve's load port in series with the load-line check valve (Eq 2.16).
    Valve,
    /// The load-line check valve alone, in place of the valve's load port (Van de Ven's check
    /// valve control case, section 4.3): the PWM valve only opens and closes the tank path.
    CheckValve,
}

/// The load path from the switched volume to the load line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadPath {
    /// The node it drains (the switched volume).
    pub from: Port,
    /// Where it delivers: [`Port::LOAD`] (the fixed load pressure), or the load-line node.
    pub to: Port,
    /// Through the valve's load port, or the check valve alone.
    pub route: Route,
    /// Load port height x_l, m.
    pub port_height: f64,
    /// Load port base b_l, m.
    pub port_base: f64,
    /// Cd*A of the load-line check valve, m^2.
    pub check_cda: f64,
    /// The load-line check valve's cracking pressure P_ll, Pa: no flow below P_to + P_ll.
    pub crack: f64,
}

/// Eqs 2.4-2.5: load port area A_l = b_l * max(x_l - s, 0).
pub fn load_port_area(s: f64, load_port_height: f64, load_port_base: f64) -> f64 {
    let open = load_port_height - s;
    if open > 0.0 { load_port_base * open } else { 0.0 }
}

impl Law for LoadPath {
    fn ports(&self) -> (Port, Port) {
        (self.from, self.to)
    }
    #[inline(always)]
    fn at_ports(&self, from: Port, to: Port) -> Self {
        Self { from, to, ..*self }
    }

    /// The valve's load port area (also in the check-valve circuit, where the valve only opens
    /// and closes the tank path but its load port still defines the control valve duty).
    #[inline(always)]
    fn area(&self, y: &[f64]) -> f64 {
        load_port_area(y[SPOOL], self.port_height, self.port_base)
    }

    /// Eq 2.16 (with the laminar core of [`orifice::flow_laminar`]); the static check valve
    /// alone passes no flow below its cracking pressure. The drop over cracking is
    /// P_from - (P_to + P_ll): with the fixed load port that is the thesis' P_switch - (P_load +
    /// P_ll), the same operations bit for bit.
    #[inline(always)]
    fn flow(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> f64 {
        let (pl, sp) = (env.laminar_pressure, env.sqrt_laminar_pressure);
        let dp = p[self.from.ix()] - (p[self.to.ix()] + self.crack);
        match self.route {
            Route::Valve => orifice::load_path_flow_laminar(env.cd * area, self.check_cda, env.sqrt_2_rho, dp, pl, sp),
            Route::CheckValve if dp > 0.0 => orifice::flow_laminar(self.check_cda, env.sqrt_2_rho, dp, pl, sp),
            Route::CheckValve => 0.0,
        }
    }

    #[inline(always)]
    fn partials(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> Partials {
        let (pl, sp) = (env.laminar_pressure, env.sqrt_laminar_pressure);
        let k = env.sqrt_2_rho;
        let dp = p[self.from.ix()] - (p[self.to.ix()] + self.crack);
        let slope = math::signed_sqrt_laminar_slope(dp, pl, sp);
        let dq = match self.route {
            Route::Valve if dp > 0.0 && area > 0.0 => orifice::series(env.cd * area, self.check_cda) * k * slope,
            Route::CheckValve if dp > 0.0 => self.check_cda * k * slope,
            _ => return Partials::default(),
        };
        let mut d = Partials::default();
        d.push(port_slot(self.from), dq);
        // the load-line node (a fixed load port has no slot and is skipped)
        d.push(port_slot(self.to), -dq);
        d
    }

    fn line(&self) -> Line {
        Line::ValveLoadPath
    }

    /// Its flow is the valve's load flow Q_HSV,l (the flow duty's), wherever it ends.
    fn delivers(&self) -> Option<Line> {
        Some(Line::Load)
    }
}

crate::params::param_specs! {
    /// The load path's check valve (Tables 2.3, 4.4).
    pub PARAMS;
    "load_line_cv_cda_mm2", "mm^2", 1e-6, 0.0, 1000.0, true, Real, Valve, |c| c.params.load_line_cda, "Cd*A of the load-line check valve (Tables 2.3, 4.4)";
    "load_line_cv_crack_kpa", "kPa", 1e3, 0.0, 10000.0, false, Real, Valve, |c| c.params.load_line_crack, "Cracking pressure of the load-line check valve P_ll (Tables 2.3, 4.4)";
}
