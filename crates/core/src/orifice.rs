//! Turbulent orifice flow (Eq 2.3), orifices in series (Eqs 2.15-2.16, 4.2), and the opening
//! of a round hole crossed by an edge (the circular segment of Eqs 2.6, 2.8).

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

/// Area of a circular segment of a circle of radius `r` cut at depth `h` from its edge:
/// r^2 acos(1 - h/r) - (r - h) sqrt((2r - h) h); 0 for h <= 0, the full circle for h >= 2r.
/// Used by Eq 2.6 (tank port) and Eq 2.8 (sleeve holes).
pub fn circular_segment(r: f64, h: f64) -> f64 {
    if h <= 0.0 {
        0.0
    } else if h >= 2.0 * r {
        core::f64::consts::PI * r * r
    } else {
        r * r * math::acos(1.0 - h / r) - (r - h) * math::sqrt((2.0 * r - h) * h)
    }
}

/// d/dh of [`circular_segment`]: the chord 2 sqrt(h (2r - h)) inside the circle, else 0.
pub fn circular_segment_slope(r: f64, h: f64) -> f64 {
    if h <= 0.0 || h >= 2.0 * r { 0.0 } else { 2.0 * math::sqrt((2.0 * r - h) * h) }
}
