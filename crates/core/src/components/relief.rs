//! The relief valve on the switched volume (the reference circuit of the energy-loss reductions
//! quoted in thesis chapter 1): a linear pressure-flow characteristic above its cracking pressure.
//!
//! Our model: Q = K (P_from - P_tank - P_crack) for a positive argument, else 0, with the
//! cracking pressure P_crack and the pressure-flow gain K as preset keys. The linear law is the
//! usual catalogue characteristic of a direct-acting relief valve past cracking; the valve's own
//! dynamics (a poppet far faster than the 3-way valve's 12-22 ms transitions) are neglected.

use super::{Env, Law, Line, Partials, Port, Pressures, port_slot};

/// A relief valve from a node to tank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relief {
    /// The node it relieves.
    pub from: Port,
    /// Pressure-flow gain K, m^3/(s Pa).
    pub gain: f64,
    /// Cracking pressure over tank, Pa.
    pub crack: f64,
    /// The ledger line its throttling (P_from - P_tank) Q goes to: [`Line::ReliefValve`] on the
    /// switched volume; [`Line::Load`] as the rig's load relief valve (rig option `load_line`,
    /// [`super::load_line`]), whose throttling is the energy the load takes.
    pub line: Line,
}

/// Relief flow to tank at pressure `p`, m^3/s.
#[inline]
pub fn flow(gain: f64, p: f64, p_tank: f64, crack: f64) -> f64 {
    let dp = p - p_tank - crack;
    if dp > 0.0 { gain * dp } else { 0.0 }
}

/// d/dp of [`flow`] (the branch the state is on).
#[inline]
pub fn flow_slope(gain: f64, p: f64, p_tank: f64, crack: f64) -> f64 {
    if p - p_tank - crack > 0.0 { gain } else { 0.0 }
}

impl Law for Relief {
    fn ports(&self) -> (Port, Port) {
        (self.from, Port::TANK)
    }
    #[inline(always)]
    fn at_ports(&self, from: Port, _to: Port) -> Self {
        Self { from, ..*self }
    }
    #[inline(always)]
    fn flow(&self, env: &Env, p: &Pressures, _y: &[f64], _area: f64) -> f64 {
        flow(self.gain, p[self.from.ix()], env.tank_pressure, self.crack)
    }
    #[inline(always)]
    fn partials(&self, env: &Env, p: &Pressures, _y: &[f64], _area: f64) -> Partials {
        let mut d = Partials::default();
        d.push(port_slot(self.from), flow_slope(self.gain, p[self.from.ix()], env.tank_pressure, self.crack));
        d
    }
    fn line(&self) -> Line {
        self.line
    }
}

crate::params::param_specs! {
    /// The relief valve circuit's valve (our sizing, docs/model.md).
    pub PARAMS;
    "relief_crack_pressure_mpa", "MPa", 1e6, 0.0, 100.0, true, Real, Relief, |c| c.params.relief.crack_pressure, "Relief valve cracking pressure, switched over tank (our sizing: above the load pressure)";
    "relief_gain_lpm_mpa", "L/min/MPa", 1e-3 / 60.0 / 1e6, 0.0, 1e4, true, Real, Relief, |c| c.params.relief.gain, "Relief valve pressure-flow gain past cracking (our sizing, docs/model.md)";
}
