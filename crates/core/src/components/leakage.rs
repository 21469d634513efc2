//! Laminar leakage past the soft switch piston (Eqs 2.20-2.24).
//!
//! Every leakage length is floored at `min_len` (model-notes: Eq 2.24's left length goes to zero
//! exactly at the unlock point, which would make the leakage infinite). The floor is our
//! regularisation, not the thesis'.

/// Geometry of the leakage paths, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeakGeometry {
    /// Front land length x_pre,p.
    pub front_land: f64,
    /// Rear land length x_post,p.
    pub rear_land: f64,
    /// Sleeve shim x_s.
    pub shim: f64,
    /// Travel to start closing the tank port l_pre,l.
    pub close_travel: f64,
    /// Travel to open the tank port l_pre,r.
    pub open_travel: f64,
    /// Floor on every length.
    pub min_len: f64,
    /// Eq 2.20's coefficient for the annulus: 2 pi d_p h_p^3 / (3 mu), h_p = c_p / 2.
    pub conductance: f64,
}

/// Eq 2.20 coefficient for an annulus of diameter `d`, radial clearance `c` (h = c/2), viscosity `mu`.
pub fn annulus_conductance(d: f64, c: f64, mu: f64) -> f64 {
    let h = 0.5 * c;
    2.0 * core::f64::consts::PI * d * h * h * h / (3.0 * mu)
}

impl LeakGeometry {
    /// Eq 2.21's front path (switched volume to the groove) before the floor: (length, d/dx).
    fn front_path(&self, x: f64) -> (f64, f64) {
        if x < self.shim {
            (self.front_land - self.shim + x, 1.0)
        } else if x < self.close_travel + self.shim {
            (self.front_land, 0.0)
        } else {
            (self.front_land + self.close_travel + self.shim - x, -1.0)
        }
    }

    /// Eq 2.22a's right-hand back path before the floor: (length, d/dx).
    fn back_right_path(&self, x: f64) -> (f64, f64) {
        let half = 0.5 * self.rear_land;
        if x < half + self.shim { (half - self.shim + x, 1.0) } else { (self.rear_land, 0.0) }
    }

    /// Eq 2.22b's left-hand back path (to the sleeve holes) before the floor: (length, d/dx).
    fn back_left_path(&self, x: f64) -> (f64, f64) {
        (self.open_travel + self.shim - x, -1.0)
    }

    /// A path's floored length and its slope (0 where the floor holds).
    fn floored(&self, (l, slope): (f64, f64)) -> (f64, f64) {
        if l > self.min_len { (l, slope) } else { (self.min_len, 0.0) }
    }

    /// Eq 2.21: length of the front path (switched volume to the groove), floored.
    pub fn front_length(&self, x: f64) -> f64 {
        self.floored(self.front_path(x)).0
    }

    /// Eq 2.22a: length of the right-hand back path, floored.
    pub fn back_right_length(&self, x: f64) -> f64 {
        self.floored(self.back_right_path(x)).0
    }

    /// Eq 2.22b: length of the left-hand back path (to the sleeve holes), floored.
    pub fn back_left_length(&self, x: f64) -> f64 {
        self.floored(self.back_left_path(x)).0
    }

    /// Partial derivatives of Eq 2.23's front leakage: (d/dP_switch, d/dP_back, d/dx).
    pub fn front_flow_partials(&self, x: f64, p_switch: f64, p_back: f64) -> (f64, f64, f64) {
        let (l, slope) = self.floored(self.front_path(x));
        let g = self.conductance / l;
        (g, -g, -g * (p_switch - p_back) / l * slope)
    }

    /// Partial derivatives of Eq 2.24's back leakage: (d/dP_back, d/dx).
    pub fn back_flow_partials(&self, x: f64, p_back: f64, p_tank: f64) -> (f64, f64) {
        let dp = p_back - p_tank;
        let (right, right_slope) = self.floored(self.back_right_path(x));
        if x < self.open_travel + self.shim {
            let (left, left_slope) = self.floored(self.back_left_path(x));
            let k = self.conductance * (1.0 / right + 1.0 / left);
            let dk = -self.conductance * (right_slope / (right * right) + left_slope / (left * left));
            (k, dk * dp)
        } else {
            (self.conductance / right, -self.conductance * dp * right_slope / (right * right))
        }
    }

    /// Eq 2.23: leakage from the switched volume to the back volume, m^3/s.
    pub fn front_flow(&self, x: f64, p_switch: f64, p_back: f64) -> f64 {
        self.conductance * (p_switch - p_back) / self.front_length(x)
    }

    /// Eq 2.24: leakage from the back volume to tank, m^3/s: two paths in parallel before the
    /// unlock point, the right-hand path alone beyond it.
    pub fn back_flow(&self, x: f64, p_back: f64, p_tank: f64) -> f64 {
        let dp = p_back - p_tank;
        let right = self.back_right_length(x);
        if x < self.open_travel + self.shim {
            let left = self.back_left_length(x);
            self.conductance * dp * (left + right) / (right * left)
        } else {
            self.conductance * dp / right
        }
    }
}

/// Eq 2.23: the leakage past the piston's front land, from the switched volume to its back
/// volume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontGap {
    /// The switched volume.
    pub from: super::Port,
    /// The back volume.
    pub to: super::Port,
    /// Slot of the piston's position.
    pub piston: usize,
    /// The gap's geometry.
    pub geometry: LeakGeometry,
}

/// Eq 2.24: the leakage past the piston's rear land, from its back volume to tank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BackGap {
    /// The back volume.
    pub from: super::Port,
    /// Slot of the piston's position.
    pub piston: usize,
    /// The gap's geometry.
    pub geometry: LeakGeometry,
}

impl super::Law for FrontGap {
    fn ports(&self) -> (super::Port, super::Port) {
        (self.from, self.to)
    }
    #[inline(always)]
    fn at_ports(&self, from: super::Port, to: super::Port) -> Self {
        Self { from, to, ..*self }
    }

    #[inline(always)]
    fn flow(&self, _env: &super::Env, p: &super::Pressures, y: &[f64], _area: f64) -> f64 {
        self.geometry.front_flow(y[self.piston], p[self.from.ix()], p[self.to.ix()])
    }

    #[inline(always)]
    fn partials(&self, _env: &super::Env, p: &super::Pressures, y: &[f64], _area: f64) -> super::Partials {
        let (ps, pb, px) = self.geometry.front_flow_partials(y[self.piston], p[self.from.ix()], p[self.to.ix()]);
        let mut d = super::Partials::default();
        d.push(super::port_slot(self.from), ps);
        d.push(super::port_slot(self.to), pb);
        d.push(Some(self.piston), px);
        d
    }

    fn line(&self) -> super::Line {
        super::Line::PistonLeakage
    }
}

impl super::Law for BackGap {
    fn ports(&self) -> (super::Port, super::Port) {
        (self.from, super::Port::TANK)
    }
    #[inline(always)]
    fn at_ports(&self, from: super::Port, _to: super::Port) -> Self {
        Self { from, ..*self }
    }

    #[inline(always)]
    fn flow(&self, env: &super::Env, p: &super::Pressures, y: &[f64], _area: f64) -> f64 {
        self.geometry.back_flow(y[self.piston], p[self.from.ix()], env.tank_pressure)
    }

    #[inline(always)]
    fn partials(&self, env: &super::Env, p: &super::Pressures, y: &[f64], _area: f64) -> super::Partials {
        let (pb, px) = self.geometry.back_flow_partials(y[self.piston], p[self.from.ix()], env.tank_pressure);
        let mut d = super::Partials::default();
        d.push(super::port_slot(self.from), pb);
        d.push(Some(self.piston), px);
        d
    }

    fn line(&self) -> super::Line {
        super::Line::PistonLeakage
    }
}

crate::params::param_specs! {
    /// The piston/sleeve radial gap the leakage flows through (Tables 2.3, 4.4).
    pub GAP_PARAMS;
    "gap_um", "um", 1e-6, 0.0, 1000.0, true, Real, Piston, |c| c.params.piston_gap, "Piston/sleeve radial clearance c_p (Tables 2.3, 4.4)";
}

crate::params::param_specs! {
    /// The piston's lands and groove, which set the leakage lengths (Table 2.3).
    pub LAND_PARAMS;
    "front_land_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Piston, |c| c.params.front_land, "Piston land before the groove x_pre,p (Table 2.3)";
    "rear_land_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Piston, |c| c.params.rear_land, "Piston land after the groove x_post,p (Table 2.3)";
    "groove_width_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Piston, |c| c.params.groove_width, "Piston groove width w (Table 2.3)";
}
