//! A gas-charged (diaphragm) accumulator on the switched volume (circuit `accumulator`): the
//! thesis rig carries a 1.0 L diaphragm accumulator pre-charged to 4.27 MPa on its load line
//! (section 3.3.1, Fig 3.13, Table 3.2); here one sits on the switched volume as a third way of
//! absorbing the transition spike, storing the oil it takes instead of throttling it.
//!
//! Two components:
//!
//! - a **node** (a [`super::volume::Volume`] with the [`super::volume::Compliance::GasCharged`]
//!   law): the oil side of the accumulator, with its own pressure P. Its oil volume is that of its
//!   port V_port (oil, Eq 2.10, always there) plus what the gas yields, the polytropic law
//!   P_g V_g^n = P0 V0^n of a charge of volume V0 at precharge P0 (absolute):
//!
//!   V_f(P) = V0 (1 - (P0 / P_g)^(1/n)),  P_g = P0 + w ln(1 + e^((P - P0)/w)),
//!
//!   so C(P) = V_port / beta_e(P) + dV_f/dP with dV_f/dP = V0 / (n P_g) (P0 / P_g)^(1/n) s,
//!   s = 1 / (1 + e^(-(P - P0)/w)). P_g is a smooth max(P, P0): above the precharge (P - P0 >>
//!   w) P_g = P and V_f is the polytropic law; below it the diaphragm rests on its port button
//!   and V_f vanishes (as e^(-(P0 - P)/w), and exactly 50 bands below P0), leaving the port's
//!   oil as the node's compliance. The
//!   band w = [`LIFT_BAND`] P0 is our regularisation: the diaphragm lifting off over a band rather
//!   than at one pressure. Without it the compliance would jump by five decades at P0, and an
//!   explicit step that uses the compliance at the step's start (the thesis Euler, section 2.3)
//!   would, on the step that crosses P0, give the gas a volume the inlet never passed (mass not
//!   conserved); with the band resolved over several steps the error is of order Q dt.
//! - a **restriction** ([`Inlet`]): the orifice between the switched volume and the accumulator's
//!   port, Eq 2.3 through its own Cd*A with the laminar core every orifice has (the adaptive
//!   solver's regularisation), its throttling booked on [`Line::AccumulatorInlet`].
//!
//! The gas's stored energy is the integral of (P - P_tank) C(P) dP, the same compliance term as
//! every node's, so the ledger needs no line of its own for it (stored_change_j).

use super::{Env, Law, Line, Partials, Port, Pressures, port_slot};
use crate::math;

/// Width of the diaphragm's lift-off band, as a fraction of the absolute precharge (our choice:
/// 0.25 %, 16 kPa at the preset's 6.30 MPa, some six Euler steps of the baseline switched
/// volume's fastest pressure rise, about 2.5 kPa per 1 us step; 0.1 % gives the same efficiency
/// to 0.05 percentage points, 1 % lowers the spike's peak by some 0.2 MPa).
pub const LIFT_BAND: f64 = 0.0025;

/// Bands below the precharge past which the gas yields nothing at all (e^-50 = 2e-22 of its
/// volume: below any rounding of the port oil's), so the node is then exactly an oil chamber.
const CUTOFF: f64 = 50.0;

/// The gas charge of an accumulator: precharge, volume and polytropic exponent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GasCharge {
    /// Precharge pressure P0, Pa absolute.
    pub precharge: f64,
    /// Gas volume at the precharge V0, m^3.
    pub volume: f64,
    /// 1 / n, n the polytropic exponent.
    pub inv_n: f64,
    /// Width w of the lift-off band, Pa.
    pub band: f64,
}

impl GasCharge {
    /// A charge of `volume` at absolute `precharge` with polytropic exponent `n`.
    pub fn new(precharge: f64, volume: f64, n: f64) -> Self {
        GasCharge { precharge, volume, inv_n: 1.0 / n, band: LIFT_BAND * precharge }
    }

    /// (V_f, dV_f/dP, d^2V_f/dP^2) at absolute pressure `p`: the oil the gas has yielded and its
    /// slopes.
    #[inline]
    pub fn fluid(&self, p: f64) -> (f64, f64, f64) {
        let w = self.band;
        let x = (p - self.precharge) / w;
        if x < -CUTOFF {
            return (0.0, 0.0, 0.0);
        }
        let e = math::exp(-libm::fabs(x));
        // s = 1 / (1 + e^-x) and w ln(1 + e^x), both from e = e^-|x| (no overflow)
        let (s, soft) = if x >= 0.0 { (1.0 / (1.0 + e), x + libm::log1p(e)) } else { (e / (1.0 + e), libm::log1p(e)) };
        let pg = self.precharge + w * soft;
        // (P0 / P_g)^(1/n) = e^(-ln(P_g / P0) / n)
        let r = math::exp(-libm::log1p(w * soft / self.precharge) * self.inv_n);
        let g = self.volume * r * self.inv_n / pg;
        let c = g * s;
        let dc = g * (s * (1.0 - s) / w - (1.0 + self.inv_n) * s * s / pg);
        (self.volume * (1.0 - r), c, dc)
    }

    /// The node's modulus M = V_port / C referred to its port volume `base`, and dM/dP, given
    /// the port oil's (beta_e, d beta_e / dP) at `p`. Below the band (no gas yield) M is the
    /// oil's beta_e.
    #[inline]
    pub fn modulus(&self, base: f64, (beta, dbeta): (f64, f64), p: f64) -> (f64, f64) {
        let (_, c_gas, dc_gas) = self.fluid(p);
        if c_gas == 0.0 {
            return (beta, dbeta);
        }
        let c = base / beta + c_gas;
        let dc = -base * dbeta / (beta * beta) + dc_gas;
        let m = base / c;
        (m, -m * dc / c)
    }
}

/// The accumulator's inlet: an orifice from the switched volume to the accumulator's port.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inlet {
    /// The node it draws from (the switched volume).
    pub from: Port,
    /// The accumulator's node.
    pub to: Port,
    /// Geometric area, m^2 (multiplied by the generic Cd).
    pub area: f64,
}

impl Law for Inlet {
    fn ports(&self) -> (Port, Port) {
        (self.from, self.to)
    }

    fn area(&self, _y: &[f64]) -> f64 {
        self.area
    }

    /// Eq 2.3 with the laminar core.
    #[inline(always)]
    fn flow(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> f64 {
        let dp = p[self.from.ix()] - p[self.to.ix()];
        crate::orifice::flow_laminar(env.cd * area, env.sqrt_2_rho, dp, env.laminar_pressure, env.sqrt_laminar_pressure)
    }

    #[inline(always)]
    fn partials(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> Partials {
        let dp = p[self.from.ix()] - p[self.to.ix()];
        let d = env.cd
            * area
            * env.sqrt_2_rho
            * math::signed_sqrt_laminar_slope(dp, env.laminar_pressure, env.sqrt_laminar_pressure);
        let mut out = Partials::default();
        out.push(port_slot(self.from), d);
        out.push(port_slot(self.to), -d);
        out
    }

    fn line(&self) -> Line {
        Line::AccumulatorInlet
    }
}

crate::params::param_specs! {
    /// The accumulator on the switched volume (our sizing, docs/model.md).
    pub PARAMS;
    "accumulator_precharge_mpa", "MPa", 1e6, 0.0, 100.0, true, Real, Accumulator, |c| c.params.accumulator.precharge, "Accumulator gas precharge over atmospheric (Fig 3.13: 4.27 MPa; the preset sets it above the load-open level, docs/model.md)";
    "accumulator_volume_l", "L", 1e-3, 0.0, 1000.0, true, Real, Accumulator, |c| c.params.accumulator.volume, "Accumulator gas volume at the precharge (Fig 3.13, Table 3.2: 1.0 L)";
    "accumulator_exponent", "(-)", 1.0, 1.0, 2.0, false, Real, Accumulator, |c| c.params.accumulator.exponent, "Polytropic exponent of the gas, 1 isothermal to 1.4 adiabatic nitrogen (our choice: 1.4, millisecond spikes)";
    "accumulator_inlet_mm2", "mm^2", 1e-6, 0.0, 1000.0, true, Real, Accumulator, |c| c.params.accumulator.inlet_area, "Accumulator inlet area from the switched volume, times the generic Cd (our sizing, docs/model.md)";
    "accumulator_port_volume_cm3", "cm^3", 1e-6, 0.0, 1000.0, true, Real, Accumulator, |c| c.params.accumulator.port_volume, "Oil in the accumulator's port, its compliance below the precharge (our choice, docs/model.md)";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gas_yields_the_polytropic_volume_above_the_band_and_nothing_far_below() {
        let g = GasCharge::new(6.0e6, 1e-3, 1.4);
        // well above the band: the polytropic law
        let p = 9.0e6;
        let (v, c, _) = g.fluid(p);
        let want = 1e-3 * (1.0 - libm::pow(6.0 / 9.0, 1.0 / 1.4));
        assert!((v - want).abs() < 1e-12 * 1e-3, "{v} {want}");
        assert!((c - 1e-3 / (1.4 * p) * libm::pow(6.0 / 9.0, 1.0 / 1.4)).abs() < 1e-9 * c);
        // far below: exactly none
        assert_eq!(g.fluid(1.0e6), (0.0, 0.0, 0.0));
        // the slopes are the derivatives of the volume (central differences)
        for p in [5.9e6, 6.0e6, 6.05e6, 6.3e6, 8.0e6] {
            let h = 1.0;
            let (_, c, dc) = g.fluid(p);
            let (vp, cp, _) = g.fluid(p + h);
            let (vm, cm, _) = g.fluid(p - h);
            assert!(((vp - vm) / (2.0 * h) - c).abs() <= 1e-6 * c, "dV/dP at {p}");
            assert!(((cp - cm) / (2.0 * h) - dc).abs() <= 1e-5 * dc.abs().max(c / 6.0e4), "d2V/dP2 at {p}");
        }
    }
}
