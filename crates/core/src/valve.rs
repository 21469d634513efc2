//! The high-speed 3-way valve's spool: timing (Eqs 2.1-2.2, 4.3) and motion. Its ports are
//! components: [`crate::components::load_path`], [`crate::components::tank_port`].

use crate::components::load_path::{LoadPath, Route, load_port_area};
use crate::components::tank_port::{TankPort, tank_port_area, tank_port_depth};
use crate::components::{Env, Pressures};
use crate::orifice::circular_segment_slope;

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

/// The driven spool (rig option `spool_flow_force_coefficient` > 0, docs/model.md "Driven spool
/// and spool flow forces"): between the schedule's phases (Eq 4.3, kept) the spool is pushed by a
/// drive force F_d (toward tank the solenoid, toward load the return spring) against viscous
/// damping c and the ports' flow forces, its mass neglected (overdamped). c = F_d / v_nominal per
/// direction, so with no flow force it moves at exactly the Eq 2.2 speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpoolDrive {
    /// K_f Cd: flow force per unit geometric port area and unit pressure drop (K_f = 2 cos(theta)).
    pub gain: f64,
    /// Drive force toward tank F_d,t (the solenoid), N.
    pub drive_tank: f64,
    /// Drive force toward load F_d,l (the return spring), N.
    pub drive_load: f64,
    /// The valve's load path (its load port's area and the series check valve, Eq 2.16).
    pub load_path: LoadPath,
    /// The valve's tank port (Eqs 2.4, 2.6).
    pub tank_port: TankPort,
    /// Spool stroke x_max (its travel limits are 0 and this), m.
    pub stroke: f64,
    /// Eq 2.2's speed toward load with no flow force, v_l, m/s.
    pub speed_load: f64,
    /// Eq 2.2's speed toward tank with no flow force, v_t, m/s.
    pub speed_tank: f64,
}

/// The flow forces on the spool's two ports at one instant, N: each the magnitude of the force
/// that acts to close its port (negative only with reverse flow through the tank port).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpoolForces {
    /// Load port: K_f Cd A_l dP_l, pushing toward tank (s increasing closes the load port).
    pub load_port: f64,
    /// Tank port: K_f Cd A_t (P_switch - P_tank), pushing toward load (s decreasing closes it).
    pub tank_port: f64,
}

impl SpoolForces {
    /// The net flow force along s (toward tank positive), N: F_load - F_tank.
    #[inline]
    pub fn toward_tank(&self) -> f64 {
        self.load_port - self.tank_port
    }
}

/// The ports' open areas and pressure drops at one spool position (the driven spool's flow
/// forces and their partials are made of them).
#[derive(Clone, Copy, Debug)]
struct PortDrops {
    /// Load port area A_l, m^2.
    a_l: f64,
    /// Drop over the load path's cracking, P_from - (P_to + P_ll), Pa.
    dp_l: f64,
    /// (Cd A_l, the check valve's Cd*A) while the valve's load port passes flow; `None` when it
    /// is closed, the drop is not positive or the circuit has no valve load port.
    load_cda: Option<(f64, f64)>,
    /// Tank port depth, m.
    depth: f64,
    /// Tank port area A_t, m^2.
    a_t: f64,
    /// P_switch - P_tank, Pa.
    dp_t: f64,
}

/// The partial derivatives of the driven spool's velocity ([`SpoolDrive::velocity_partials`]),
/// 1/s for the position and m/(s Pa) for the pressures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpoolPartials {
    /// With respect to the pressure the load path drains (the switched volume).
    pub load_from: f64,
    /// With respect to the pressure the load path delivers to (the load line's node, or the fixed
    /// load port, which has no state slot).
    pub load_to: f64,
    /// With respect to the pressure the tank port drains (the switched volume).
    pub tank_from: f64,
    /// With respect to the spool position itself.
    pub position: f64,
}

impl SpoolDrive {
    /// The ports' flow forces with the drops of Eqs 2.14 and 2.16: Merritt's steady jet force
    /// (docs/model.md) on both ports at spool position `s` with port
    /// pressures `p`: F = K_f Cd A(s) dP_port. The load port's drop is its share of the series
    /// path's (Eq 2.16): with a = Cd A_l and b the check valve's Cd*A, the same flow through both
    /// gives dP_l = dP b^2 / (a^2 + b^2), dP = P_switch - P_to - P_ll (P_to the load, or the
    /// load line's node); 0 with the port closed, no flow (dP <= 0, the check valve shut) or the
    /// check-valve circuit (no flow through the valve's load port).
    #[inline]
    pub fn forces(&self, env: &Env, p: &Pressures, s: f64) -> SpoolForces {
        self.forces_of(&self.drops(env, p, s))
    }

    /// The ports' open areas and pressure drops at spool position `s` with port pressures `p`,
    /// which [`Self::forces`] and [`Self::velocity_partials`] are made of.
    #[inline]
    fn drops(&self, env: &Env, p: &Pressures, s: f64) -> PortDrops {
        let lp = &self.load_path;
        let a_l = load_port_area(s, lp.port_height, lp.port_base);
        let dp_l = p[lp.from.ix()] - (p[lp.to.ix()] + lp.crack);
        let load_cda = (lp.route == Route::Valve && a_l > 0.0 && dp_l > 0.0).then_some((env.cd * a_l, lp.check_cda));
        let tp = &self.tank_port;
        let depth = tank_port_depth(s, tp.start, tp.depth_per_travel);
        PortDrops {
            a_l,
            dp_l,
            load_cda,
            depth,
            a_t: tank_port_area(depth, tp.radius),
            dp_t: p[tp.from.ix()] - env.tank_pressure,
        }
    }

    /// [`Self::forces`] from the ports' drops `d`.
    #[inline]
    fn forces_of(&self, d: &PortDrops) -> SpoolForces {
        let load_port = match d.load_cda {
            Some((a, b)) => self.gain * d.a_l * d.dp_l * (b * b / (a * a + b * b)),
            None => 0.0,
        };
        SpoolForces { load_port, tank_port: self.gain * d.a_t * d.dp_t }
    }

    /// Eq 2.2 / 4.3 driven (our extension): the spool velocity with the net flow force `f` toward
    /// tank. Overdamped, c v = F_d + F_flow along the commanded motion, with c = F_d / v_nominal:
    /// toward tank v = v_t (1 + f / F_d,t), toward load v = -v_l (1 - f / F_d,l); a move whose
    /// opposing force exceeds its drive stalls at 0 (never reverses: that would need the spool's
    /// mass and spring rate, which the data do not give); held on hold and at the travel limits.
    #[inline]
    pub fn velocity(&self, s: f64, motion: SpoolMotion, f: f64) -> f64 {
        match motion {
            SpoolMotion::TowardLoad if s > 0.0 => {
                let v = self.speed_load * (1.0 - f / self.drive_load);
                if v > 0.0 { -v } else { 0.0 }
            }
            SpoolMotion::TowardTank if s < self.stroke => {
                let v = self.speed_tank * (1.0 + f / self.drive_tank);
                if v > 0.0 { v } else { 0.0 }
            }
            _ => 0.0,
        }
    }

    /// Eq 2.2 / 4.3 driven, differentiated: the partial derivatives of [`Self::velocity`] at
    /// position `s` with port pressures `p`, on the branch the state is on (zero when held, at a
    /// travel limit or stalled). v is linear in the net flow force f along a move (dv/df = v_t /
    /// F_d,t toward tank, v_l / F_d,l toward load), and f = F_load - F_tank of [`Self::forces`]:
    /// dF_l/dP_from = -dF_l/dP_to = K_f Cd A_l S with the series share S = b^2 / (a^2 + b^2),
    /// dF_l/ds = K_f Cd dP (dA_l/ds) S (b^2 - a^2) / (a^2 + b^2) (a = Cd A_l varies with s),
    /// dF_t/dP_from = K_f Cd A_t, dF_t/ds = K_f Cd (P_from - P_tank) dA_t/ds (Eq 2.6's chord
    /// times the depth per travel).
    #[inline]
    pub fn velocity_partials(&self, env: &Env, p: &Pressures, s: f64, motion: SpoolMotion) -> SpoolPartials {
        let ports = self.drops(env, p, s);
        if self.velocity(s, motion, self.forces_of(&ports).toward_tank()) == 0.0 {
            return SpoolPartials::default();
        }
        // dv/df on the moving branch (the motion is a move: a hold's velocity is 0 above)
        let k = match motion {
            SpoolMotion::TowardTank => self.speed_tank / self.drive_tank,
            _ => self.speed_load / self.drive_load,
        };
        let mut d = SpoolPartials::default();
        if let Some((a, b)) = ports.load_cda {
            let share = b * b / (a * a + b * b);
            let dp_gain = self.gain * ports.a_l * share;
            d.load_from = k * dp_gain;
            d.load_to = -k * dp_gain;
            // dA_l/ds = -b_l while the port is open (Eqs 2.4-2.5)
            let da_l = -self.load_path.port_base;
            d.position += k * self.gain * ports.dp_l * da_l * share * (b * b - a * a) / (a * a + b * b);
        }
        d.tank_from = -k * self.gain * ports.a_t;
        if ports.depth > 0.0 {
            let tp = &self.tank_port;
            let da_t = circular_segment_slope(tp.radius, ports.depth) * tp.depth_per_travel;
            d.position -= k * self.gain * ports.dp_t * da_t;
        }
        d
    }

    /// Eq 2.2 / 4.3 driven, one thesis Euler step: [`Self::velocity`] from `s` with the
    /// start-of-step pressures `p` (section 2.3: the spool first), then the travel limits, as
    /// [`spool_step`].
    #[inline]
    pub fn step(&self, env: &Env, p: &Pressures, s: f64, motion: SpoolMotion, dt: f64) -> f64 {
        if motion == SpoolMotion::Hold {
            return s;
        }
        let f = self.forces(env, p, s).toward_tank();
        let n = s + self.velocity(s, motion, f) * dt;
        n.clamp(0.0, self.stroke)
    }
}

crate::params::param_specs! {
    /// The 3-way valve's ports, transitions and delays (Table 2.1, Table 4.4).
    pub PARAMS;
    "load_port_height_um", "um", 1e-6, 0.0, 10000.0, true, Real, Valve, |c| c.params.load_port_height, "Load port axial length x_l (Table 2.1)";
    "tank_port_height_um", "um", 1e-6, 0.0, 10000.0, true, Real, Valve, |c| c.params.tank_port_height, "Tank port axial length x_t (Table 2.1)";
    "port_overlap_um", "um", 1e-6, 0.0, 10000.0, false, Real, Valve, |c| c.params.port_overlap, "Overlap between the ports x_tt (Table 2.1)";
    "tank_port_angle_rad", "rad", 1.0, 0.0, 2.0 * core::f64::consts::PI, true, Real, Valve, |c| c.params.tank_port_angle, "Central angle of the open tank segment (Table 2.1)";
    "load_port_base_mm", "mm", 1e-3, 0.0, 1000.0, true, Real, Valve, |c| c.params.load_port_base, "Effective load port base b_l (Table 2.1)";
    "tank_port_radius_mm", "mm", 1e-3, 0.0, 100.0, true, Real, Valve, |c| c.params.tank_port_radius, "Effective tank port radius r_t (Table 2.1)";
    "load_transition_ms", "ms", 1e-3, 0.0, 1000.0, true, Real, Valve, |c| c.params.load_transition, "Spool full-stroke time toward load tt_l (Table 2.1)";
    "tank_transition_ms", "ms", 1e-3, 0.0, 1000.0, true, Real, Valve, |c| c.params.tank_transition, "Spool full-stroke time toward tank tt_t (Table 2.1)";
    "load_delay_ms", "ms", 1e-3, 0.0, 1000.0, false, Real, Valve, |c| c.params.load_delay, "Delay of the load command l_d (Table 4.4)";
    "tank_delay_ms", "ms", 1e-3, 0.0, 1000.0, false, Real, Valve, |c| c.params.tank_delay, "Delay of the tank command t_d (Table 4.4)";
}

crate::params::param_specs! {
    /// Rig option: the driven spool and its ports' flow forces (docs/model.md).
    pub SPOOL_DRIVE_PARAMS;
    "spool_flow_force_coefficient", "(-)", 1.0, 0.0, 2.0, false, Real, Valve, |c| c.params.rig.spool_flow_force, "Rig option: flow (Bernoulli) force coefficient K_f = 2 cos(theta) of the 3-way valve's ports, closing force K_f Cd A dP on each port; > 0 makes the spool driven instead of prescribed; 0 off (our choice, docs/model.md: 0.72, theta = 69 deg, as for the check valves)";
    "spool_drive_force_tank_n", "N", 1.0, 1.0, 1e4, false, Real, Valve, |c| c.params.rig.spool_drive_force_tank, "Driven spool: solenoid force toward tank F_d,t, the damping set so it alone gives the Eq 2.2 speed (our choice, 50: a small solenoid's tens of N, no rig value; up to 1e4 to approach the prescribed spool, docs/model.md)";
    "spool_drive_force_load_n", "N", 1.0, 1.0, 1e4, false, Real, Valve, |c| c.params.rig.spool_drive_force_load, "Driven spool: return-spring force toward load F_d,l, the damping set so it alone gives the Eq 2.2 speed (our choice, 50, as above)";
}
