//! Oil with entrained air: the effective bulk modulus of Cho et al. (Eq 2.10).

use crate::math;

/// Constants of Eq 2.10 for one chamber, precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BulkModulus {
    /// Bulk modulus of air-free oil beta, Pa.
    pub beta: f64,
    /// 1 / beta.
    pub inv_beta: f64,
    /// 1 / gamma.
    pub inv_gamma: f64,
    /// Atmospheric pressure P0, Pa absolute.
    pub p0: f64,
    /// 1 / P0.
    pub inv_p0: f64,
    /// Entrained air fraction R.
    pub air: f64,
    /// R / gamma * beta.
    pub air_beta_over_gamma: f64,
    /// Pressure floor used as a guard, Pa absolute.
    pub p_floor: f64,
}

impl BulkModulus {
    /// Precompute Eq 2.10's constants.
    pub fn new(beta: f64, gamma: f64, p0: f64, air: f64, p_floor: f64) -> Self {
        BulkModulus {
            beta,
            inv_beta: 1.0 / beta,
            inv_gamma: 1.0 / gamma,
            p0,
            inv_p0: 1.0 / p0,
            air,
            air_beta_over_gamma: air / gamma * beta,
            p_floor,
        }
    }

    /// Eq 2.10's gas term at absolute pressure `p` (floored): (P, X) with
    /// X = (P/P0)^(1/gamma) e^((P0-P)/beta), computed as one `exp` of (ln(P/P0)/gamma + (P0-P)/beta).
    /// Always inlined: the two chambers' terms are independent chains of dependent divisions, which
    /// the processor overlaps only when both sit in the caller's code.
    #[inline(always)]
    fn gas_term(&self, p: f64) -> (f64, f64) {
        let p = if p > self.p_floor { p } else { self.p_floor };
        (p, math::exp(math::ln(p * self.inv_p0) * self.inv_gamma + (self.p0 - p) * self.inv_beta))
    }

    /// Eq 2.10: effective bulk modulus at absolute pressure `p`, evaluated at max(p, p_floor):
    /// beta_e = beta * (X + R) / (R/gamma * beta/P + X).
    #[inline(always)]
    pub fn at(&self, p: f64) -> f64 {
        let (p, x) = self.gas_term(p);
        self.beta * (x + self.air) / (self.air_beta_over_gamma / p + x)
    }

    /// Eq 2.10 and its slope: (beta_e, d(beta_e)/dP) at `p`; the slope is zero below the floor,
    /// where [`BulkModulus::at`] is constant. beta_e is bit-identical to [`BulkModulus::at`].
    #[inline(always)]
    pub fn at_and_slope(&self, p: f64) -> (f64, f64) {
        let floored = p <= self.p_floor;
        let (p, x) = self.gas_term(p);
        let den = self.air_beta_over_gamma / p + x;
        let beta_e = self.beta * (x + self.air) / den;
        if floored {
            return (beta_e, 0.0);
        }
        let dx = x * (self.inv_gamma / p - self.inv_beta);
        let dden = -self.air_beta_over_gamma / (p * p) + dx;
        (beta_e, self.beta * (dx * den - (x + self.air) * dden) / (den * den))
    }
}

crate::params::param_specs! {
    /// The oil and its entrained air (Tables 2.2-2.4, 4.4).
    pub PARAMS;
    "discharge_coefficient", "(-)", 1.0, 0.0, 1.0, true, Real, Fluid, |c| c.params.discharge_coefficient, "Generic discharge coefficient Cd (Table 2.3)";
    "density_kg_m3", "kg/m^3", 1.0, 500.0, 2000.0, false, Real, Fluid, |c| c.params.density, "Oil density (Table 2.3)";
    "viscosity_pa_s", "Pa s", 1.0, 0.0, 10.0, true, Real, Fluid, |c| c.params.viscosity, "Dynamic viscosity (Tables 2.4, 4.4)";
    "bulk_modulus_gpa", "GPa", 1e9, 0.1, 10.0, false, Real, Fluid, |c| c.params.bulk_modulus, "Bulk modulus of air-free oil (Table 2.2)";
    "gamma_air", "(-)", 1.0, 1.0, 2.0, false, Real, Fluid, |c| c.params.gamma, "Ratio of specific heats of air (Table 2.2)";
    "atmospheric_kpa", "kPa", 1e3, 50.0, 200.0, false, Real, Fluid, |c| c.params.atmospheric_pressure, "Atmospheric pressure P0 of Eq 2.10 (Table 2.2)";
    "air_switch_pct", "%", 1e-2, 0.0, 50.0, false, Real, Fluid, |c| c.params.air_switch, "Entrained air in the switched volume (Tables 2.2, 4.4)";
    "air_back_pct", "%", 1e-2, 0.0, 50.0, false, Real, Fluid, |c| c.params.air_back, "Entrained air behind the piston (Tables 2.2, 4.4)";
}
