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
    fn flow(&self, _env: &Env, _p: &Pressures, _y: &[f64], _area: f64) -> f64 {
        self.flow
    }
    fn partials(&self, _env: &Env, _p: &Pressures, _y: &[f64], _area: f64) -> Partials {
        Partials::default()
    }
    /// The pump's line is the ledger's input: (P_to - P_tank) Q_pump.
    fn line(&self) -> Line {
        Line::Pump
    }
}
