//! The lock port: the sleeve holes a locking piston's groove sweeps past its unlock point
//! (Eq 2.8), in series with the piston's internal port where it has one (Eq 4.2, else Eq 2.19).

use super::{Env, Law, Line, Partials, Port, Pressures, port_slot};
use crate::math;
use crate::orifice::{self, circular_segment, circular_segment_slope};

/// The lock port from a back volume to tank, opened by its piston.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LockPort {
    /// The back volume it drains.
    pub from: Port,
    /// Slot of its piston's position.
    pub piston: usize,
    /// Unlock distance x_s + l_pre,r: the piston position at which the port starts to open, m.
    pub unlock_distance: f64,
    /// Sleeve hole diameter, m.
    pub hole_diameter: f64,
    /// Groove width w, m.
    pub groove_width: f64,
    /// Number of sleeve holes.
    pub hole_count: f64,
    /// The piston's maximum displacement x_p,max, m.
    pub max_displacement: f64,
    /// The area with the piston on its end stop, computed once (the same bits).
    pub area_at_stop: f64,
    /// Cd * A_t,in when the internal port is in series (Eq 4.2), else `None` (Eq 2.19).
    pub internal_cda: Option<f64>,
}

/// Eq 2.8 in general form (model-notes): open area of `n` sleeve holes of diameter `d` swept by a
/// groove of width `w`, at travel `u` past the unlock point:
/// n * (seg(min(u, d)) - seg(max(0, u - w))) for u > 0, else 0.
pub fn lock_port_area(u: f64, d: f64, w: f64, n: f64) -> f64 {
    if u <= 0.0 {
        return 0.0;
    }
    let r = 0.5 * d;
    let lead = if u < d { u } else { d };
    let trail = u - w;
    let open = circular_segment(r, lead) - circular_segment(r, trail);
    if open > 0.0 { n * open } else { 0.0 }
}

/// d/du of Eq 2.8's [`lock_port_area`] (for the adaptive solver's Jacobian).
pub fn lock_port_area_slope(u: f64, d: f64, w: f64, n: f64) -> f64 {
    if u <= 0.0 {
        return 0.0;
    }
    let r = 0.5 * d;
    let lead = if u < d { u } else { d };
    let trail = u - w;
    // the open area (segment at `lead` minus segment at `trail`) is zero once the groove's
    // trailing edge has caught up with the leading one
    if trail >= lead {
        return 0.0;
    }
    let lead_slope = if u < d { circular_segment_slope(r, u) } else { 0.0 };
    n * (lead_slope - circular_segment_slope(r, trail))
}

impl LockPort {
    /// Cd*A of the path at open area `area` (with the internal port in series), and its slope
    /// with respect to Cd*A_lock.
    #[inline(always)]
    fn cda(&self, cd_area: f64) -> (f64, f64) {
        match self.internal_cda {
            Some(cda_in) => (orifice::series(cda_in, cd_area), orifice::series_slope(cda_in, cd_area)),
            None => (cd_area, 1.0),
        }
    }
}

impl Law for LockPort {
    fn ports(&self) -> (Port, Port) {
        (self.from, Port::TANK)
    }
    #[inline(always)]
    fn at_ports(&self, from: Port, _to: Port) -> Self {
        Self { from, ..*self }
    }

    #[inline(always)]
    fn area(&self, y: &[f64]) -> f64 {
        let x = y[self.piston];
        if x == self.max_displacement {
            self.area_at_stop
        } else {
            lock_port_area(x - self.unlock_distance, self.hole_diameter, self.groove_width, self.hole_count)
        }
    }

    /// Eqs 2.19 / 4.2.
    #[inline(always)]
    fn flow(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> f64 {
        let lock_cda = match self.internal_cda {
            Some(cda_in) => orifice::series(cda_in, env.cd * area),
            None => env.cd * area,
        };
        let dp = p[self.from.ix()] - env.tank_pressure;
        orifice::flow_laminar(lock_cda, env.sqrt_2_rho, dp, env.laminar_pressure, env.sqrt_laminar_pressure)
    }

    #[inline(always)]
    fn partials(&self, env: &Env, p: &Pressures, y: &[f64], area: f64) -> Partials {
        let (pl, sp) = (env.laminar_pressure, env.sqrt_laminar_pressure);
        let k = env.sqrt_2_rho;
        let dp = p[self.from.ix()] - env.tank_pressure;
        let (lock_cda, dcda_darea) = self.cda(env.cd * area);
        let darea_dx = env.cd
            * lock_port_area_slope(
                y[self.piston] - self.unlock_distance,
                self.hole_diameter,
                self.groove_width,
                self.hole_count,
            );
        let mut d = Partials::default();
        d.push(port_slot(self.from), lock_cda * k * math::signed_sqrt_laminar_slope(dp, pl, sp));
        d.push(Some(self.piston), dcda_darea * darea_dx * k * math::signed_sqrt_laminar(dp, pl, sp));
        d
    }

    fn line(&self) -> Line {
        Line::LockPort
    }

    /// The unlock point (x_p = x_unlock), where Eq 2.24's leakage changes branch and Eq 2.8's
    /// area starts.
    fn edge(&self) -> Option<(usize, f64)> {
        Some((self.piston, self.unlock_distance))
    }
}

crate::params::param_specs! {
    /// The lock port: the sleeve holes the piston uncovers and the internal port (Tables 2.1, 2.3, 4.4, section 4.2).
    pub PARAMS;
    "lock_open_travel_mm", "mm", 1e-3, 0.0, 1000.0, false, Real, Piston, |c| c.params.lock_open_travel, "Travel to the sleeve hole edge without shim l_pre,r (Table 2.3)";
    "sleeve_shim_mm", "mm", 1e-3, 0.0, 1000.0, false, Real, Piston, |c| c.params.sleeve_shim, "Sleeve shim x_s (Tables 2.3, 4.4)";
    "sleeve_hole_diameter_mm", "mm", 1e-3, 0.0, 100.0, true, Real, Piston, |c| c.params.sleeve_hole_diameter, "Sleeve tank-port hole diameter (Tables 2.1, 4.4)";
    "sleeve_hole_count", "(count)", 1.0, 1.0, 100.0, false, Integer, Piston, |c| c.params.sleeve_hole_count, "Number of sleeve tank-port holes (Table 2.1)";
    "internal_port_area_mm2", "mm^2", 1e-6, 0.0, 1e4, true, Real, Piston, |c| c.params.internal_port_area, "Internal piston port area A_t,in (section 4.2)";
    "lock_port_series", "(bool)", 1.0, 0.0, 1.0, false, Bool, Piston, |c| c.params.lock_port_series, "Lock flow through the internal port in series (Eq 4.2) or not (Eq 2.19)";
}
