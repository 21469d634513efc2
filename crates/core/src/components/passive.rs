//! The passive soft switch: a spring-loaded piston chamber on the switched volume with its back
//! side vented to tank and no lock (thesis chapter 1: Rannow and Li's first phase, Van de Ven's
//! passive switch). It absorbs flow whenever the switched pressure exceeds its spring pressure
//! and gives it back as the pressure falls.
//!
//! Our model, built from the thesis' own pieces: the force balance of Eq 2.25 with the back
//! pressure at tank, the displacement flow A v of Eq 2.12, and the stops of Eq 2.28. The piston
//! is taken as sealed (no leakage path: an O-ring piston; the locking piston's annulus leakage
//! of Eqs 2.23-2.24 belongs to its sleeve ports, which this chamber does not have).

use super::Port;
use super::body::{Body, Displacement, Dynamics, Energy, Kind, Presence};
use crate::params::PassiveParams;

/// The passive piston on node `on` (index `node`): Eq 2.25 with the back side at tank,
/// (P - P_tank) A - F_pre - k x - c v, over m, with F_pre = p_spring A.
pub fn piston(on: Port, node: usize, pp: &PassiveParams) -> Body {
    let area = pp.area();
    Body {
        kind: Kind::PassivePiston,
        name: "passive piston",
        key: "passive",
        front: on,
        rear: Port::TANK,
        dynamics: Dynamics {
            area_over_mass: area / pp.mass,
            rate_over_mass: pp.spring_rate / pp.mass,
            preload_over_mass: pp.spring_pressure * area / pp.mass,
            friction_over_mass: pp.friction / pp.mass,
        },
        travel: pp.stroke,
        mass: pp.mass,
        presence: Presence::Free,
        displaces: Some(Displacement { area, grows: node, shrinks: None }),
        energy: Some(Energy { friction: pp.friction, preload: pp.spring_pressure * area, spring_rate: pp.spring_rate }),
        flow_force: None,
    }
}

crate::params::param_specs! {
    /// The passive soft switch (our sizing, docs/model.md).
    pub PARAMS;
    "passive_diameter_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Passive, |c| c.params.passive.diameter, "Passive soft switch piston diameter (our sizing: the locking piston's bore, Table 2.3)";
    "passive_mass_g", "g", 1e-3, 0.0, 1e5, true, Real, Passive, |c| c.params.passive.mass, "Passive soft switch piston mass (our sizing: the locking piston's, Table 2.4)";
    "passive_spring_pressure_mpa", "MPa", 1e6, 0.0, 100.0, false, Real, Passive, |c| c.params.passive.spring_pressure, "Switched-over-tank pressure at which the passive piston leaves its seat, F_pre / A (our sizing: just above the load pressure)";
    "passive_spring_rate_kn_m", "kN/m", 1e3, 0.0, 1e4, false, Real, Passive, |c| c.params.passive.spring_rate, "Passive soft switch spring rate (our sizing, docs/model.md)";
    "passive_stroke_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Passive, |c| c.params.passive.stroke, "Passive soft switch stroke to its stop (our sizing: the transition flow, docs/model.md)";
    "passive_friction_n_s_m", "N s/m", 1.0, 0.0, 1e5, false, Real, Passive, |c| c.params.passive.friction, "Passive piston viscous friction coefficient (our sizing, docs/model.md)";
}
