//! Turbulent orifice flow (Eq 2.3) and orifices in series (Eqs 2.15-2.16, 4.2).

use crate::math;

/// Eq 2.3 with sign: Q = Cd*A * sqrt(2/rho * |dp|) * sgn(dp) (as used in Eqs 2.14, 2.19).
///
/// `cda` is Cd*A in m^2 and `sqrt_2_rho` is sqrt(2/rho), precomputed.
#[inline]
pub fn flow(cda: f64, sqrt_2_rho: f64, dp: f64) -> f64 {
    cda * sqrt_2_rho * math::signed_sqrt(dp)
}

/// Eqs 2.16 and 4.2: effective Cd*A of two orifices in series, a*b / sqrt(a^2 + b^2).
#[inline]
pub fn series(a: f64, b: f64) -> f64 {
    let den = math::sqrt(a * a + b * b);
    if den > 0.0 { a * b / den } else { 0.0 }
}

/// d/db of [`series`]: a^3 / (a^2 + b^2)^(3/2).
#[inline]
pub fn series_slope(a: f64, b: f64) -> f64 {
    let s = a * a + b * b;
    if s > 0.0 { a * a * a / (s * math::sqrt(s)) } else { 0.0 }
}

/// Eq 2.16: flow through the valve load port and the load-line check valve in series.
/// No flow (the check valve is shut) unless P_switch > P_load + P_ll.
#[inline]
pub fn load_path_flow(cda_port: f64, cda_check: f64, sqrt_2_rho: f64, dp_over_crack: f64) -> f64 {
    if dp_over_crack > 0.0 && cda_port > 0.0 {
        series(cda_port, cda_check) * sqrt_2_rho * math::sqrt(dp_over_crack)
    } else {
        0.0
    }
}

/// Eq 2.3 with a laminar core below the transition pressure `p_tr` (the adaptive solver's
/// regularisation, docs/solver.md): [`flow`] for |dp| >= p_tr, and for p_tr = 0 exactly [`flow`].
#[inline]
pub fn flow_laminar(cda: f64, sqrt_2_rho: f64, dp: f64, p_tr: f64, sqrt_p_tr: f64) -> f64 {
    cda * sqrt_2_rho * math::signed_sqrt_laminar(dp, p_tr, sqrt_p_tr)
}

/// Eq 2.16 with the laminar core of [`flow_laminar`] above the cracking pressure.
#[inline]
pub fn load_path_flow_laminar(
    cda_port: f64,
    cda_check: f64,
    sqrt_2_rho: f64,
    dp_over_crack: f64,
    p_tr: f64,
    sqrt_p_tr: f64,
) -> f64 {
    if dp_over_crack > 0.0 && cda_port > 0.0 {
        series(cda_port, cda_check) * sqrt_2_rho * math::signed_sqrt_laminar(dp_over_crack, p_tr, sqrt_p_tr)
    } else {
        0.0
    }
}
