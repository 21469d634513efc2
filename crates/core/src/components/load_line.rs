//! The rig's load line (rig option `load_line`; thesis section 3.3.1, Fig 3.13; docs/model.md
//! "Rig load line"): the node the valve's load port feeds through the load-line check valve (E),
//! with the 1.0 L diaphragm accumulator (F) on it, drained through the gear flow meter (R) by
//! the proportional pressure relief valve (G) that makes the load, then a cooling coil to tank.
//!
//! Two components:
//!
//! - a **node** ([`node`]): the line's oil plus the accumulator's gas, the
//!   [`Compliance::GasCharged`] law of [`super::accumulator::GasCharge`], with its own pressure
//!   P_L. No orifice between the line and the accumulator: on the rig the accumulator sits on a
//!   tee of the load line, whose bore passes the line's few L/min at a negligible drop, so the
//!   gas and the line share one pressure (our reading of Fig 3.13);
//! - a **restriction**: the relief valve from the node to tank, a [`super::relief::Relief`] (its
//!   linear law Q = K (P_L - P_tank - P_crack) past cracking) booked on [`super::Line::Load`], cracking at the case's
//!   load pressure, so the line sits at that pressure plus the override Q / K. The gear meter and
//!   the cooling coil are in series with it and take nothing the model needs: the meter reads its
//!   flow, the coil returns it to tank.
//!
//! The energy the relief valve takes from the line, (P_L - P_tank) Q_relief, is what the load
//! receives (Eq 4.1's numerator as the rig measures it: load pressure times the gear meter's
//! flow, downstream of the accumulator): its ledger line is [`super::Line::Load`].

use super::accumulator::GasCharge;
use super::volume::{Compliance, Volume};
use crate::fluid::BulkModulus;
use crate::params::LoadLineParams;

/// The load-line node: the line's oil (Eq 2.10 with `oil`'s entrained air) plus the
/// accumulator's gas charge (precharge over atmospheric `atmospheric`), or the oil alone when
/// the gas volume is 0.
pub fn node(l: &LoadLineParams, atmospheric: f64, oil: BulkModulus) -> Volume {
    let law = if l.gas_volume > 0.0 {
        Compliance::GasCharged(GasCharge::new(atmospheric + l.precharge, l.gas_volume, l.exponent))
    } else {
        Compliance::Oil
    };
    Volume { name: "load line", key: "load_line", base: l.volume, bulk: oil, law }
}

crate::params::param_specs! {
    /// Rig option: the rig's load line (docs/model.md).
    pub PARAMS;
    "load_line", "(bool)", 1.0, 0.0, 1.0, false, Bool, LoadLine, |c| c.params.rig.load_line.enabled, "Rig option: the rig's load line (section 3.3.1, Fig 3.13): check valve, accumulator and relief valve as a node in place of the fixed load pressure; false off (docs/model.md)";
    "load_line_volume_cm3", "cm^3", 1e-6, 0.0, 100000.0, true, Real, LoadLine, |c| c.params.rig.load_line.volume, "Load line: oil from the valve's load port to the relief valve (our choice, 100: about 1.3 m of 10 mm bore hose; no rig value)";
    "load_accumulator_precharge_mpa", "MPa", 1e6, 0.0, 100.0, true, Real, LoadLine, |c| c.params.rig.load_line.precharge, "Load line: accumulator gas precharge over atmospheric (Fig 3.13: 4.27 MPa)";
    "load_accumulator_volume_l", "L", 1e-3, 0.0, 1000.0, false, Real, LoadLine, |c| c.params.rig.load_line.gas_volume, "Load line: accumulator gas volume at the precharge, 0 no gas (Fig 3.13, Table 3.2: 1.0 L)";
    "load_accumulator_exponent", "(-)", 1.0, 1.0, 2.0, false, Real, LoadLine, |c| c.params.rig.load_line.exponent, "Load line: polytropic exponent of the accumulator's gas (our choice: 1.4 adiabatic nitrogen, as accumulator_exponent)";
    "load_relief_gain_lpm_mpa", "L/min/MPa", 1e-3 / 60.0 / 1e6, 0.0, 100000.0, true, Real, LoadLine, |c| c.params.rig.load_line.relief_gain, "Load line: relief valve gain past its setting, the load pressure (our choice, 50: a proportional relief's small override, 0.08 MPa at the pump's 3.8 L/min; Table 3.2 gives the valve, not its characteristic)";
}
