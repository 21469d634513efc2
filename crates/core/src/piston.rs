//! The soft switch piston: lock port area (Eq 2.8), force balance (Eq 2.25) and stops (Eq 2.28).

use crate::valve::{circular_segment, circular_segment_slope};

/// Eq 2.8 in general form (model-notes): open area of `n` sleeve holes of diameter `d` swept by a
/// groove of width `w`, at travel `u` past the unlock point:
/// n * (seg(min(u, d)) - seg(max(0, u - w))) for u > 0, else 0.
pub fn lock_port_area(u: f64, d: f64, w: f64, n: f64) -> f64 {
    if u <= 0.0 {
        return 0.0;
    }
    let r = 0.5 * d;
    let lead = if u < d { u } else { d };
    let trail = u - w;
    let open = circular_segment(r, lead) - circular_segment(r, trail);
    if open > 0.0 { n * open } else { 0.0 }
}

/// d/du of Eq 2.8's [`lock_port_area`] (for the adaptive solver's Jacobian).
pub fn lock_port_area_slope(u: f64, d: f64, w: f64, n: f64) -> f64 {
    if u <= 0.0 {
        return 0.0;
    }
    let r = 0.5 * d;
    let lead = if u < d { u } else { d };
    let trail = u - w;
    // the open area (segment at `lead` minus segment at `trail`) is zero once the groove's
    // trailing edge has caught up with the leading one
    if trail >= lead {
        return 0.0;
    }
    let lead_slope = if u < d { circular_segment_slope(r, u) } else { 0.0 };
    n * (lead_slope - circular_segment_slope(r, trail))
}

/// Eq 2.25 coefficients divided by the piston mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PistonDynamics {
    /// A_p / m_p.
    pub area_over_mass: f64,
    /// k_s / m_p.
    pub rate_over_mass: f64,
    /// F_s / m_p.
    pub preload_over_mass: f64,
    /// mu A_p,surf / (c_p m_p).
    pub friction_over_mass: f64,
}

impl PistonDynamics {
    /// Eq 2.25: piston acceleration from the pressure difference, spring and viscous friction.
    #[inline]
    pub fn acceleration(&self, p_switch: f64, p_back: f64, x: f64, v: f64) -> f64 {
        (p_switch - p_back) * self.area_over_mass
            - self.rate_over_mass * x
            - self.preload_over_mass
            - self.friction_over_mass * v
    }
}

/// Eqs 2.28 and 2.35: clamp a position to [0, max] and zero a velocity that points into a stop.
/// Returns (x, v, whether a stop acted on the velocity).
#[inline]
pub fn apply_stops(x: f64, v: f64, max: f64) -> (f64, f64, bool) {
    let x = if x < 0.0 {
        0.0
    } else if x > max {
        max
    } else {
        x
    };
    if (v < 0.0 && x <= 0.0) || (v > 0.0 && x >= max) { (x, 0.0, true) } else { (x, v, false) }
}
