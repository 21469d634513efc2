//! The fixed-displacement pump: a constant flow source from tank into its node (Table 2.1's
//! Q_pump). The rig's pump leakage is an option, off by default: [`super::pump_leakage`].

use super::{Env, Law, Line, Partials, Port, Pressures};

/// The pump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pump {
    /// The node it delivers into.
    pub to: Port,
    /// Q_pump, m^3/s.
    pub flow: f64,
}

impl Law for Pump {
    fn ports(&self) -> (Port, Port) {
        (Port::TANK, self.to)
    }
    #[inline(always)]
    fn at_ports(&self, _from: Port, to: Port) -> Self {
        Self { to, ..*self }
    }
    #[inline(always)]
    fn flow(&self, _env: &Env, _p: &Pressures, _y: &[f64], _area: f64) -> f64 {
        self.flow
    }
    #[inline(always)]
    fn partials(&self, _env: &Env, _p: &Pressures, _y: &[f64], _area: f64) -> Partials {
        Partials::default()
    }
    /// The pump's line is the ledger's input: (P_to - P_tank) Q_pump.
    fn line(&self) -> Line {
        Line::Pump
    }
}

crate::params::param_specs! {
    /// Rig option: the pump's outlet volume (docs/model.md).
    pub PARAMS;
    "pump_outlet_volume_cm3", "cm^3", 1e-6, 0.0, 1000.0, false, Real, Operating, |c| c.params.rig.pump_outlet_volume, "Rig option: oil in the pump's outlet, added to V_switch; 0 off (our choice, docs/model.md; the rig's pump: Fig 3.13, Table 3.2)";
}
