//! The pump's internal leakage, from its outlet to tank (the case drain): a rig option (issue 24,
//! docs/model.md "Rig options"), off by default.
//!
//! The thesis takes the pump as a constant flow source with no leakage (section 2.2.3); the rig's
//! pump is an axial piston pump with its compensator defeated (Fig 3.13, Table 3.2), whose
//! leakage past the pistons, the valve plate and the slippers grows with the outlet pressure.
//! Those gaps are laminar, so the law is linear: Q = k (P_switch - P_tank), like the piston's
//! own leakage (Eq 2.20) with the geometry lumped into one coefficient k. The Coriolis meter
//! reads the flow into the pump (Fig 3.13), so `pump_flow_lpm` stays the displaced flow and
//! the leakage is taken from it. The pump's outlet volume is not a node of its own: it is
//! added to the switched volume (the 3-way valve's manifold sits on the pump, section 3.3.1),
//! so the leakage leaves the switched volume.

use super::{Env, Law, Line, Partials, Port, Pressures, port_slot};

/// Laminar leakage from a node (the switched volume, the pump's outlet) to tank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PumpLeakage {
    /// The node the pump delivers to.
    pub from: Port,
    /// Laminar coefficient k, m^3/(s Pa).
    pub coefficient: f64,
}

/// Laminar leakage (Eq 2.20's form, lumped): Q = k (P - P_tank), m^3/s.
#[inline]
pub fn flow(coefficient: f64, p: f64, p_tank: f64) -> f64 {
    coefficient * (p - p_tank)
}

impl Law for PumpLeakage {
    fn ports(&self) -> (Port, Port) {
        (self.from, Port::TANK)
    }

    #[inline(always)]
    fn flow(&self, env: &Env, p: &Pressures, _y: &[f64], _area: f64) -> f64 {
        flow(self.coefficient, p[self.from.ix()], env.tank_pressure)
    }

    #[inline(always)]
    fn partials(&self, _env: &Env, _p: &Pressures, _y: &[f64], _area: f64) -> Partials {
        let mut d = Partials::default();
        d.push(port_slot(self.from), self.coefficient);
        d
    }

    fn line(&self) -> Line {
        Line::PumpLeakage
    }
}

crate::params::param_specs! {
    /// Rig option: the pump's leakage to tank (docs/model.md).
    pub PARAMS;
    "pump_leakage_lpm_mpa", "L/min/MPa", 1e-3 / 60.0 / 1e6, 0.0, 100.0, false, Real, Operating, |c| c.params.rig.pump_leakage, "Rig option: laminar pump leakage to tank, Q = k (P_switch - P_tank); 0 off (our choice, docs/model.md: a volumetric efficiency of 90-95 %)";
}
