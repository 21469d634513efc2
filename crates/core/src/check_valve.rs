//! Disc check valves behind the piston: open area (Eq 2.7), flows (Eqs 2.17-2.18) and disc
//! dynamics (Eqs 2.29-2.35).
//!
//! The open area uses Eq 2.7 with the effective diameters of Table 2.1 as printed. The Cd*A these
//! give at full lift (5.94 / 15.67 mm^2) differ from the tabulated 4.50 / 14.1 mm^2; model-notes
//! finds the effect well under a percentage point and keeps Eq 2.7.

use crate::math;

/// Eq 2.7: open area of a disc check valve, pi * d * x.
#[inline]
pub fn open_area(diameter: f64, lift: f64) -> f64 {
    core::f64::consts::PI * diameter * lift
}

/// Eqs 2.17-2.18: flow through an open disc with the cracking pressure inside the root, as
/// printed: Cd A(x) sqrt(2 |dp - P_crack| / rho) sgn(dp - P_crack). Reverse flow is possible
/// while the disc is off its seat (intended: backflow during reseating).
#[inline]
pub fn flow(cd_area: f64, sqrt_2_rho: f64, dp_minus_crack: f64) -> f64 {
    cd_area * sqrt_2_rho * math::signed_sqrt(dp_minus_crack)
}

/// Eqs 2.17-2.18 with the laminar core of [`crate::orifice::flow_laminar`] below `p_tr`
/// (adaptive solver only; p_tr = 0 gives exactly [`flow`]).
#[inline]
pub fn flow_laminar(cd_area: f64, sqrt_2_rho: f64, dp_minus_crack: f64, p_tr: f64, sqrt_p_tr: f64) -> f64 {
    cd_area * sqrt_2_rho * math::signed_sqrt_laminar(dp_minus_crack, p_tr, sqrt_p_tr)
}

/// Eqs 2.29 / 2.32 coefficients divided by the disc mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscDynamics {
    /// A_d / m.
    pub area_over_mass: f64,
    /// k / m.
    pub rate_over_mass: f64,
    /// P_crack A_d / m.
    pub crack_over_mass: f64,
    /// mu A_surf / (c m).
    pub friction_over_mass: f64,
    /// Maximum lift.
    pub max_lift: f64,
}

impl DiscDynamics {
    /// Eqs 2.29 / 2.32: disc acceleration for an opening pressure difference `dp` (upstream minus
    /// downstream), spring, cracking preload and viscous friction.
    #[inline]
    pub fn acceleration(&self, dp: f64, x: f64, v: f64) -> f64 {
        dp * self.area_over_mass - self.rate_over_mass * x - self.crack_over_mass - self.friction_over_mass * v
    }
}
