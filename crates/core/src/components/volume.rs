//! A pressure node: a chamber whose pressure rises with the net inflow against its compliance
//! (Eqs 2.9-2.13). Two compliance laws ([`Compliance`]): a chamber of oil with entrained air (the
//! effective bulk modulus of Eq 2.10), and the gas-charged accumulator's
//! ([`super::accumulator::GasCharge`]), whose oil volume grows with the pressure once its gas is
//! compressed past the precharge.
//!
//! Every node is stepped as dP/dt = M(P) / V * Q_net, with V its volume ([`Volume::base`] plus
//! what the bodies add) and M(P) its modulus referred to that volume ([`Volume::modulus`]): for
//! oil M = beta_e (Eq 2.10), so dP/dt = beta_e / V * Q_net exactly as before; for a gas-charged
//! node M = V / C(P), C its total compliance. The model, the Euler step (compliance V / M), the
//! Jacobian (dM/dP) and the ledger's stored energy ((P - P_tank) V / M dP) loop over nodes
//! without knowing which law each has.

use super::accumulator::GasCharge;
use crate::fluid::BulkModulus;

/// How a node's volume yields to pressure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Compliance {
    /// A rigid chamber of oil with entrained air: compliance V / beta_e (Eqs 2.9-2.11).
    Oil,
    /// The oil in an accumulator's port (compliance V / beta_e) plus the oil side of its gas
    /// charge, dV_f/dP ([`GasCharge`]).
    GasCharged(GasCharge),
    /// Oil (compliance V / beta_e) plus a constant compliance C_w of its walls, m^3/Pa: the
    /// switched volume's hoses and fittings (docs/model.md "Rig options"). Our extension, not
    /// the thesis'.
    Walled(f64),
}

/// A pressure node: its volume with every body at x = 0 and its oil's bulk modulus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Volume {
    /// Name for messages and traces ("switched volume", "back volume").
    pub name: &'static str,
    /// Key of its pressure in the state and the traces (`p_switch`: "switch").
    pub key: &'static str,
    /// Volume with every displacing body at its zero position, m^3 (V_switch; the back
    /// volume's V_dead, to which its piston adds A (x_max - x)).
    pub base: f64,
    /// Eq 2.10 for this chamber's oil.
    pub bulk: BulkModulus,
    /// Its compliance law.
    pub law: Compliance,
}

impl Volume {
    /// Fills unused entries of [`super::System::nodes`].
    pub const PLACEHOLDER: Volume = Volume {
        name: "",
        key: "",
        base: 0.0,
        bulk: BulkModulus {
            beta: 0.0,
            inv_beta: 0.0,
            inv_gamma: 0.0,
            p0: 0.0,
            inv_p0: 0.0,
            air: 0.0,
            air_beta_over_gamma: 0.0,
            p_floor: 0.0,
        },
        law: Compliance::Oil,
    };

    /// An oil chamber.
    pub const fn oil(name: &'static str, key: &'static str, base: f64, bulk: BulkModulus) -> Self {
        Volume { name, key, base, bulk, law: Compliance::Oil }
    }

    /// Its modulus at absolute pressure `p`, referred to its volume: dP/dt = M / V * Q_net.
    /// Oil: Eq 2.10's beta_e, bit for bit.
    #[inline(always)]
    pub fn modulus(&self, p: f64) -> f64 {
        match self.law {
            Compliance::Oil => self.bulk.at(p),
            Compliance::GasCharged(g) => g.modulus(self.base, self.bulk.at_and_slope(p), p).0,
            Compliance::Walled(c_wall) => walled(self.base, self.bulk.at_and_slope(p), c_wall).0,
        }
    }

    /// [`Volume::modulus`] and its slope dM/dP at `p` (the Jacobian's compliance term).
    #[inline]
    pub fn modulus_and_slope(&self, p: f64) -> (f64, f64) {
        match self.law {
            Compliance::Oil => self.bulk.at_and_slope(p),
            Compliance::GasCharged(g) => g.modulus(self.base, self.bulk.at_and_slope(p), p),
            Compliance::Walled(c_wall) => walled(self.base, self.bulk.at_and_slope(p), c_wall),
        }
    }
}

/// Eq 2.10 with a wall compliance added (compliances add, as for the accumulator's gas): the
/// modulus M = V / C of a chamber of volume `base` whose oil has modulus `beta` (slope `dbeta`)
/// and whose walls yield by `c_wall` m^3/Pa, C = V / beta_e + C_w; with its slope dM/dP.
///
/// Referred to the base volume: a body displacing volume in the node scales C_w by V / V_base
/// (docs/model.md "Rig options" bounds this; 0 with the piston locked at 0).
#[inline]
pub fn walled(base: f64, (beta, dbeta): (f64, f64), c_wall: f64) -> (f64, f64) {
    let c = base / beta + c_wall;
    let dc = -base * dbeta / (beta * beta);
    let m = base / c;
    (m, -m * dc / c)
}

/// Eqs 2.9 and 2.11 combined: dP/dt = beta_e / V * Q_net.
#[inline(always)]
pub fn rate(beta_e: f64, volume: f64, q_net: f64) -> f64 {
    beta_e / volume * q_net
}

crate::params::param_specs! {
    /// The switched volume and the dead volume behind the piston (Table 2.2).
    pub PARAMS;
    "switch_volume_cm3", "cm^3", 1e-6, 0.0, 100000.0, true, Real, Fluid, |c| c.params.switch_volume, "Switched volume (Table 2.2)";
    "dead_volume_cm3", "cm^3", 1e-6, 0.0, 100000.0, true, Real, Fluid, |c| c.params.dead_volume, "Dead volume behind the piston (Table 2.2)";
}

crate::params::param_specs! {
    /// Rig option: hose and fitting compliance of the switched volume (docs/model.md).
    pub HOSE_PARAMS;
    "hose_volume_cm3", "cm^3", 1e-6, 0.0, 1000.0, false, Real, Fluid, |c| c.params.rig.hose_volume, "Rig option: oil in hoses and fittings on the switched volume, added to V_switch; 0 off (our choice, docs/model.md: a hose of the rig's size)";
    "hose_wall_modulus_gpa", "GPa", 1e9, 0.0, 1000.0, false, Real, Fluid, |c| c.params.rig.hose_wall_modulus, "Rig option: effective bulk modulus of the hose walls, compliance V_hose / beta_wall; 0 rigid (our choice, docs/model.md: catalogue range of braided hose)";
}
