//! The locking soft switch piston (Eqs 2.25-2.28): a spring-loaded piston between the switched
//! volume and its back volume, whose groove opens the lock port ([`super::lock_port`]) once it
//! has travelled past the unlock point, with laminar leakage past its lands
//! ([`super::leakage`]).

use super::Port;
use super::body::{Body, Displacement, Dynamics, Energy, Kind, Presence};
use crate::params::Params;

/// The locking piston between `front` (the switched volume, node index `front_node`) and its
/// back volume `back` (node index `back_node`), free or held as `presence` says. Eq 2.25:
/// (P_switch - P_back) A_p - k_s x - F_s - c v, over m_p, with c = mu A_p,surf / c_p.
pub fn piston(front: Port, front_node: usize, back: Port, back_node: usize, p: &Params, presence: Presence) -> Body {
    let friction = p.viscosity * p.piston_surface / p.piston_gap;
    Body {
        kind: Kind::LockingPiston,
        name: "piston",
        key: "piston",
        front,
        rear: back,
        dynamics: Dynamics {
            area_over_mass: p.piston_area / p.piston_mass,
            rate_over_mass: p.spring_rate / p.piston_mass,
            preload_over_mass: p.preload / p.piston_mass,
            friction_over_mass: friction / p.piston_mass,
        },
        travel: p.max_displacement,
        mass: p.piston_mass,
        presence,
        displaces: Some(Displacement { area: p.piston_area, grows: front_node, shrinks: Some(back_node) }),
        energy: Some(Energy { friction, preload: p.preload, spring_rate: p.spring_rate }),
        flow_force: None,
    }
}

crate::params::param_specs! {
    /// The locking piston's body (Tables 2.3, 2.4).
    pub BODY_PARAMS;
    "piston_diameter_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Piston, |c| c.params.piston_diameter, "Piston diameter d_p (Table 2.3)";
    "piston_area_mm2", "mm^2", 1e-6, 0.0, 1e6, true, Real, Piston, |c| c.params.piston_area, "Piston face area A_p (Table 2.4)";
    "piston_surface_mm2", "mm^2", 1e-6, 0.0, 1e7, true, Real, Piston, |c| c.params.piston_surface, "Piston surface facing the sleeve (Table 2.4)";
    "piston_mass_g", "g", 1e-3, 0.0, 1e5, true, Real, Piston, |c| c.params.piston_mass, "Piston mass (Table 2.4)";
}

crate::params::param_specs! {
    /// The locking piston's spring and travel (Tables 2.4, 4.1, 4.4).
    pub SPRING_PARAMS;
    "preload_n", "N", 1.0, 0.0, 1e5, false, Real, Piston, |c| c.params.preload, "Spring preload F_s (Tables 2.4, 4.1)";
    "spring_rate_kn_m", "kN/m", 1e3, 0.0, 1e4, false, Real, Piston, |c| c.params.spring_rate, "Spring rate k_s (Tables 2.4, 4.4)";
    "max_displacement_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Piston, |c| c.params.max_displacement, "Maximum piston displacement (Table 2.4)";
}

crate::params::param_specs! {
    /// The twin's second soft switch: its own piston, spring, gap, lock port and back volume.
    pub SECOND_SWITCH_PARAMS;
    "switch2_preload_n", "N", 1.0, 0.0, 1e5, false, Real, Switch2, |c| c.params.switch2.preload, "Second soft switch: spring preload (our sizing; default the design model's, Table 2.4)";
    "switch2_spring_rate_kn_m", "kN/m", 1e3, 0.0, 1e4, false, Real, Switch2, |c| c.params.switch2.spring_rate, "Second soft switch: spring rate (default Table 2.4)";
    "switch2_gap_um", "um", 1e-6, 0.0, 1000.0, true, Real, Switch2, |c| c.params.switch2.piston_gap, "Second soft switch: piston/sleeve radial clearance (default Table 2.3)";
    "switch2_sleeve_shim_mm", "mm", 1e-3, 0.0, 1000.0, false, Real, Switch2, |c| c.params.switch2.sleeve_shim, "Second soft switch: sleeve shim (default Table 2.3)";
    "switch2_lock_open_travel_mm", "mm", 1e-3, 0.0, 1000.0, false, Real, Switch2, |c| c.params.switch2.lock_open_travel, "Second soft switch: travel to the sleeve hole edge without shim (default Table 2.3)";
    "switch2_max_displacement_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Switch2, |c| c.params.switch2.max_displacement, "Second soft switch: maximum piston displacement (default Table 2.4)";
    "switch2_dead_volume_cm3", "cm^3", 1e-6, 0.0, 100000.0, true, Real, Switch2, |c| c.params.switch2.dead_volume, "Second soft switch: dead volume behind its piston (default Table 2.2)";
    "switch2_sleeve_hole_diameter_mm", "mm", 1e-3, 0.0, 100.0, true, Real, Switch2, |c| c.params.switch2.sleeve_hole_diameter, "Second soft switch: sleeve tank-port hole diameter (default Table 2.1)";
}
