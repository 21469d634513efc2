//! The relief valve on the switched volume (the reference circuit of the energy-loss reductions
//! quoted in thesis chapter 1): a linear pressure-flow characteristic above its cracking pressure.
//!
//! Our model: Q = K (P_switch - P_tank - P_crack) for a positive argument, else 0, with the
//! cracking pressure P_crack and the pressure-flow gain K as preset keys. The linear law is the
//! usual catalogue characteristic of a direct-acting relief valve past cracking; the valve's own
//! dynamics (a poppet far faster than the 3-way valve's 12-22 ms transitions) are neglected.

/// Relief flow from the switched volume to tank, m^3/s.
#[inline]
pub fn flow(gain: f64, p_switch: f64, p_tank: f64, crack: f64) -> f64 {
    let dp = p_switch - p_tank - crack;
    if dp > 0.0 { gain * dp } else { 0.0 }
}

/// d/dP_switch of [`flow`] (the adaptive solver's Jacobian; the branch the state is on).
#[inline]
pub fn flow_slope(gain: f64, p_switch: f64, p_tank: f64, crack: f64) -> f64 {
    if p_switch - p_tank - crack > 0.0 { gain } else { 0.0 }
}
