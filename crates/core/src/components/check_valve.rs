//! Disc check valves behind the piston: the disc (a body, Eqs 2.29-2.35), its open area
//! (Eq 2.7) and its flow (Eqs 2.17-2.18).
//!
//! The open area uses Eq 2.7 with the effective diameters of Table 2.1 as printed. The Cd*A these
//! give at full lift (5.94 / 15.67 mm^2) differ from the tabulated 4.50 / 14.1 mm^2; model-notes
//! finds the effect well under a percentage point and keeps Eq 2.7.

use super::body::{Body, Dynamics, FlowForce, Kind, Presence};
use super::{Env, Law, Line, Partials, Port, Pressures, port_slot};
use crate::math;
use crate::params::CheckValveParams;

/// A disc check valve: flow from `from` to `to` through the area its disc opens.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckValve {
    /// Upstream port (its pressure opens the disc).
    pub from: Port,
    /// Downstream port.
    pub to: Port,
    /// Effective disc diameter d, m.
    pub diameter: f64,
    /// Cracking pressure P_crack, Pa.
    pub crack: f64,
    /// Slot of its disc's lift.
    pub disc: usize,
    /// Whether `to` is the load (the fixed-pressure port, or the load-line node of rig option
    /// `load_line`): its flow is then the back volume's flow to load.
    pub to_load: bool,
}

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

/// Eqs 2.29 / 2.32: the disc of a check valve from `from` to `to`, opened by P_from - P_to
/// against its spring, its cracking preload P_crack A_d and viscous friction mu A_surf / c;
/// with `flow_force` = K_f Cd > 0 (rig option `check_valve_flow_force_coefficient` times the
/// generic Cd) also closed by the jet's flow force K_f Cd A(x) (P_from - P_to - P_crack), A(x) of
/// Eq 2.7 ([`FlowForce`]). 0 leaves the disc exactly the thesis'.
pub fn disc(
    name: &'static str,
    key: &'static str,
    from: Port,
    to: Port,
    cv: &CheckValveParams,
    viscosity: f64,
    flow_force: f64,
) -> Body {
    Body {
        kind: Kind::Disc,
        name,
        key,
        front: from,
        rear: to,
        dynamics: Dynamics {
            area_over_mass: cv.face_area / cv.mass,
            rate_over_mass: cv.spring_rate / cv.mass,
            preload_over_mass: cv.crack_pressure * cv.face_area / cv.mass,
            friction_over_mass: viscosity * cv.surface_area / (cv.clearance * cv.mass),
        },
        travel: cv.max_lift,
        mass: cv.mass,
        presence: Presence::Free,
        displaces: None,
        energy: None,
        flow_force: (flow_force > 0.0).then(|| FlowForce {
            gain_over_mass: flow_force * core::f64::consts::PI * cv.diameter / cv.mass,
            crack: cv.crack_pressure,
        }),
    }
}

impl Law for CheckValve {
    fn ports(&self) -> (Port, Port) {
        (self.from, self.to)
    }
    #[inline(always)]
    fn at_ports(&self, from: Port, to: Port) -> Self {
        Self { from, to, ..*self }
    }

    #[inline(always)]
    fn area(&self, y: &[f64]) -> f64 {
        open_area(self.diameter, y[self.disc])
    }

    #[inline(always)]
    fn flow(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> f64 {
        let dp = p[self.from.ix()] - p[self.to.ix()] - self.crack;
        flow_laminar(env.cd * area, env.sqrt_2_rho, dp, env.laminar_pressure, env.sqrt_laminar_pressure)
    }

    #[inline(always)]
    fn partials(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> Partials {
        let (pl, sp) = (env.laminar_pressure, env.sqrt_laminar_pressure);
        let k = env.sqrt_2_rho;
        let dp = p[self.from.ix()] - p[self.to.ix()] - self.crack;
        let dq_dp = env.cd * area * k * math::signed_sqrt_laminar_slope(dp, pl, sp);
        let mut d = Partials::default();
        d.push(port_slot(self.from), dq_dp);
        d.push(port_slot(self.to), -dq_dp);
        d.push(
            Some(self.disc),
            env.cd * core::f64::consts::PI * self.diameter * k * math::signed_sqrt_laminar(dp, pl, sp),
        );
        d
    }

    fn line(&self) -> Line {
        Line::BackCheckValves
    }

    fn delivers(&self) -> Option<Line> {
        self.to_load.then_some(Line::LoadViaBackCv)
    }
}

crate::params::param_specs! {
    /// The back volume's two check valves and their discs (Tables 2.1, 2.4).
    pub PARAMS;
    "load_cv_diameter_mm", "mm", 1e-3, 0.0, 100.0, true, Real, CheckValve, |c| c.params.load_cv.diameter, "Load check valve effective disc diameter (Table 2.1)";
    "load_cv_face_mm2", "mm^2", 1e-6, 0.0, 1e4, true, Real, CheckValve, |c| c.params.load_cv.face_area, "Load check valve disc face area (Table 2.4)";
    "load_cv_surface_mm2", "mm^2", 1e-6, 0.0, 1e4, true, Real, CheckValve, |c| c.params.load_cv.surface_area, "Load check valve disc surface area (Table 2.4)";
    "load_cv_mass_mg", "mg", 1e-6, 0.0, 1e6, true, Real, CheckValve, |c| c.params.load_cv.mass, "Load check valve disc mass (Table 2.4)";
    "load_cv_clearance_mm", "mm", 1e-3, 0.0, 100.0, true, Real, CheckValve, |c| c.params.load_cv.clearance, "Load check valve disc clearance (Table 2.4)";
    "load_cv_crack_kpa", "kPa", 1e3, 0.0, 10000.0, false, Real, CheckValve, |c| c.params.load_cv.crack_pressure, "Load check valve cracking pressure P_l (Table 2.4)";
    "load_cv_spring_n_m", "N/m", 1.0, 0.0, 1e6, false, Real, CheckValve, |c| c.params.load_cv.spring_rate, "Load check valve spring rate (Table 2.4)";
    "load_cv_max_lift_mm", "mm", 1e-3, 0.0, 100.0, true, Real, CheckValve, |c| c.params.load_cv.max_lift, "Load check valve maximum lift (Table 2.4)";
    "tank_cv_diameter_mm", "mm", 1e-3, 0.0, 100.0, true, Real, CheckValve, |c| c.params.tank_cv.diameter, "Tank check valve effective disc diameter (Table 2.1)";
    "tank_cv_face_mm2", "mm^2", 1e-6, 0.0, 1e4, true, Real, CheckValve, |c| c.params.tank_cv.face_area, "Tank check valve disc face area (Table 2.4)";
    "tank_cv_surface_mm2", "mm^2", 1e-6, 0.0, 1e4, true, Real, CheckValve, |c| c.params.tank_cv.surface_area, "Tank check valve disc surface area (Table 2.4)";
    "tank_cv_mass_mg", "mg", 1e-6, 0.0, 1e6, true, Real, CheckValve, |c| c.params.tank_cv.mass, "Tank check valve disc mass (Table 2.4)";
    "tank_cv_clearance_mm", "mm", 1e-3, 0.0, 100.0, true, Real, CheckValve, |c| c.params.tank_cv.clearance, "Tank check valve disc clearance (Table 2.4)";
    "tank_cv_crack_kpa", "kPa", 1e3, 0.0, 10000.0, false, Real, CheckValve, |c| c.params.tank_cv.crack_pressure, "Tank check valve cracking pressure P_t (Table 2.4)";
    "tank_cv_spring_n_m", "N/m", 1.0, 0.0, 1e6, false, Real, CheckValve, |c| c.params.tank_cv.spring_rate, "Tank check valve spring rate (Table 2.4)";
    "tank_cv_max_lift_mm", "mm", 1e-3, 0.0, 100.0, true, Real, CheckValve, |c| c.params.tank_cv.max_lift, "Tank check valve maximum lift (Table 2.4)";
}

crate::params::param_specs! {
    /// Rig option: flow forces on the check-valve discs (docs/model.md).
    pub FLOW_FORCE_PARAMS;
    "check_valve_flow_force_coefficient", "(-)", 1.0, 0.0, 2.0, false, Real, CheckValve, |c| c.params.rig.check_valve_flow_force, "Rig option: flow (Bernoulli) force coefficient K_f = 2 cos(theta) of both check-valve discs, closing force K_f Cd A(x) (dP - P_crack); 0 off (our choice, docs/model.md: 0.72, theta = 69 deg for a sharp-edged seat, von Mises' jet angle as Merritt gives it)";
}
