//! The passive soft switch: a spring-loaded piston chamber on the switched volume with its back
//! side vented to tank and no lock (thesis chapter 1: Rannow and Li's first phase, Van de Ven's
//! passive switch). It absorbs flow whenever the switched pressure exceeds its spring pressure
//! and gives it back as the pressure falls.
//!
//! Our model, built from the thesis' own pieces: the force balance of Eq 2.25 with the back
//! pressure at tank, the displacement flow A v of Eq 2.12, and the stops of Eq 2.28. The piston
//! is taken as sealed (no leakage path: an O-ring piston; the locking piston's annulus leakage
//! of Eqs 2.23-2.24 belongs to its sleeve ports, which this chamber does not have).

/// Coefficients of the passive piston's force balance, divided by its mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassiveDynamics {
    /// A / m.
    pub area_over_mass: f64,
    /// k / m.
    pub rate_over_mass: f64,
    /// F_pre / m, with F_pre = p_spring A.
    pub preload_over_mass: f64,
    /// c / m, c the viscous friction coefficient.
    pub friction_over_mass: f64,
}

impl PassiveDynamics {
    /// Eq 2.25 with the back side at tank: (P_switch - P_tank) A - F_pre - k x - c v, over m.
    #[inline]
    pub fn acceleration(&self, p_switch: f64, p_tank: f64, x: f64, v: f64) -> f64 {
        (p_switch - p_tank) * self.area_over_mass
            - self.rate_over_mass * x
            - self.preload_over_mass
            - self.friction_over_mass * v
    }
}
