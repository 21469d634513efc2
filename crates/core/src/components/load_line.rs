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
