//! The valve's tank port: its opening depth (Eq 2.4), its area (Eq 2.6) and its flow (Eq 2.14).

use super::{Env, Law, Line, Partials, Port, Pressures, SPOOL, port_slot};
use crate::math;
use crate::orifice::circular_segment;

/// The tank port from the switched volume to tank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TankPort {
    /// The node it drains.
    pub from: Port,
    /// Spool position at which the port starts to open, x_l + x_tt, m.
    pub start: f64,
    /// Opening depth per spool travel, r_t (1 - cos(theta/2)) / x_t.
    pub depth_per_travel: f64,
    /// Port radius r_t, m.
    pub radius: f64,
    /// Spool stroke x_max, m.
    pub stroke: f64,
    /// The area with the spool at its tank stop, where it rests most of a period: the same
    /// function of the same inputs, computed once (the same bits).
    pub area_at_stroke: f64,
}

impl TankPort {
    /// The tank port of a valve with these dimensions.
    pub fn new(from: Port, start: f64, depth_per_travel: f64, radius: f64, stroke: f64) -> Self {
        let area_at_stroke = tank_port_area(tank_port_depth(stroke, start, depth_per_travel), radius);
        TankPort { from, start, depth_per_travel, radius, stroke, area_at_stroke }
    }
}

/// Eq 2.4: effective opening depth of the tank port, scaled so the full stroke opens the
/// circular port to depth r_t (1 - cos(theta/2)) (model-notes: theta/2, not theta).
pub fn tank_port_depth(s: f64, tank_start: f64, depth_per_travel: f64) -> f64 {
    let d = (s - tank_start) * depth_per_travel;
    if d > 0.0 { d } else { 0.0 }
}

/// Eq 2.6: tank port area, a circle of radius r_t cut at depth h.
pub fn tank_port_area(depth: f64, radius: f64) -> f64 {
    circular_segment(radius, depth)
}

/// The spool position at which the tank port starts to open: x_l + x_tt.
pub fn tank_port_start(load_port_height: f64, port_overlap: f64) -> f64 {
    load_port_height + port_overlap
}

/// Depth per unit spool travel: r_t (1 - cos(theta/2)) / x_t (Eq 2.4, model-notes reading).
pub fn tank_depth_per_travel(radius: f64, angle: f64, tank_port_height: f64) -> f64 {
    radius * (1.0 - math::cos(angle / 2.0)) / tank_port_height
}

impl Law for TankPort {
    fn ports(&self) -> (Port, Port) {
        (self.from, Port::TANK)
    }
    #[inline(always)]
    fn at_ports(&self, from: Port, _to: Port) -> Self {
        Self { from, ..*self }
    }

    #[inline(always)]
    fn area(&self, y: &[f64]) -> f64 {
        let s = y[SPOOL];
        if s == self.stroke {
            self.area_at_stroke
        } else {
            tank_port_area(tank_port_depth(s, self.start, self.depth_per_travel), self.radius)
        }
    }

    /// Eq 2.14.
    #[inline(always)]
    fn flow(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> f64 {
        let dp = p[self.from.ix()] - env.tank_pressure;
        crate::orifice::flow_laminar(env.cd * area, env.sqrt_2_rho, dp, env.laminar_pressure, env.sqrt_laminar_pressure)
    }

    #[inline(always)]
    fn partials(&self, env: &Env, p: &Pressures, _y: &[f64], area: f64) -> Partials {
        let dp = p[self.from.ix()] - env.tank_pressure;
        let slope = math::signed_sqrt_laminar_slope(dp, env.laminar_pressure, env.sqrt_laminar_pressure);
        let mut d = Partials::default();
        d.push(port_slot(self.from), env.cd * area * env.sqrt_2_rho * slope);
        d
    }

    fn line(&self) -> Line {
        Line::ValveTankPort
    }
}
