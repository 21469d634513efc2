//! The high-speed 3-way valve's spool: timing (Eqs 2.1-2.2, 4.3), motion, and the circular
//! segment its tank port and the sleeve holes share (Eqs 2.6, 2.8). Its ports are components:
//! [`crate::components::load_path`], [`crate::components::tank_port`].

use crate::math;

/// Which way the spool is commanded to move at a given instant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SpoolMotion {
    /// Moving toward the load position (s decreasing).
    TowardLoad,
    /// Holding position during the tank delay t_d.
    Hold,
    /// Moving toward the tank position (s increasing).
    TowardTank,
}

/// Valve timing within one period, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    /// Switching period T.
    pub period: f64,
    /// Load command length t_off = duty * T.
    pub t_off: f64,
    /// Load delay l_d.
    pub load_delay: f64,
    /// Tank delay t_d.
    pub tank_delay: f64,
}

impl Schedule {
    /// Eq 4.3 (Eq 2.2 without delays): the commanded spool motion at phase `phase` = t mod T.
    ///
    /// When t_off + t_d runs past the period, the hold and the delayed move toward tank carry
    /// over into the next period instead of being cut at the boundary (model-notes).
    pub fn motion(&self, phase: f64) -> SpoolMotion {
        let carry = self.t_off + self.tank_delay - self.period;
        if carry > 0.0 && phase < carry {
            SpoolMotion::Hold
        } else if phase < self.load_delay {
            SpoolMotion::TowardTank
        } else if phase < self.t_off {
            SpoolMotion::TowardLoad
        } else if phase < self.t_off + self.tank_delay {
            SpoolMotion::Hold
        } else {
            SpoolMotion::TowardTank
        }
    }

    /// Whether the load command is on at `phase` (the valve command signal of Fig 2.6).
    pub fn load_command(&self, phase: f64) -> bool {
        phase < self.t_off
    }

    /// The phases at which the commanded motion can change: known step boundaries for solvers.
    /// Returned sorted, each in [0, T).
    pub fn breakpoints(&self) -> [f64; 4] {
        let wrap = |x: f64| if x >= self.period { x - self.period } else { x };
        let mut b =
            [self.load_delay.min(self.period), self.t_off.min(self.period), wrap(self.t_off + self.tank_delay), 0.0];
        b.sort_unstable_by(|a, b| a.partial_cmp(b).unwrap_or(core::cmp::Ordering::Equal));
        b
    }
}

/// Eq 2.2 / 4.3: advance the spool one step at constant velocity, with its travel limits.
pub fn spool_step(s: f64, motion: SpoolMotion, x_max: f64, v_load: f64, v_tank: f64, dt: f64) -> f64 {
    match motion {
        SpoolMotion::TowardLoad => {
            let n = s - v_load * dt;
            if n <= 0.0 { 0.0 } else { n }
        }
        SpoolMotion::Hold => s,
        SpoolMotion::TowardTank => {
            let n = s + v_tank * dt;
            if n >= x_max { x_max } else { n }
        }
    }
}

/// Spool velocity for continuous-time solvers: the Eq 2.2 velocity, zero at a travel limit.
pub fn spool_velocity(s: f64, motion: SpoolMotion, x_max: f64, v_load: f64, v_tank: f64) -> f64 {
    match motion {
        SpoolMotion::TowardLoad if s > 0.0 => -v_load,
        SpoolMotion::TowardTank if s < x_max => v_tank,
        _ => 0.0,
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
