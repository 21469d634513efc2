//! A moving body: a mass on a spring between two stops, pushed by the pressure difference of two
//! ports (Eqs 2.25-2.28 for the locking piston, 2.29-2.35 for the check-valve discs, and the
//! passive piston's balance of [`super::passive`]), displacing volume in its nodes.
//!
//! The three bodies share one law: (P_front - P_rear) A - k x - F_pre - c v, over the mass.
//! A held body (a locked piston, or one a circuit does without but whose hardware it keeps)
//! stays where it is held and adds only its volume.

use super::{Port, Pressures, port_slot};

/// Whether a moving body is part of the circuit, and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Presence {
    /// The body moves under its force balance.
    Free,
    /// The body is held at this displacement, m (its hardware is there, it does not move).
    Held(f64),
    /// The body is not in the circuit: its state stays at zero and it adds no flow.
    Absent,
}

impl Presence {
    /// Whether the body moves.
    #[inline]
    pub fn is_free(&self) -> bool {
        matches!(self, Presence::Free)
    }

    /// The displacement a held or absent body stays at, or `None` when it moves.
    #[inline]
    pub fn hold(&self) -> Option<f64> {
        match *self {
            Presence::Free => None,
            Presence::Held(x) => Some(x),
            Presence::Absent => Some(0.0),
        }
    }
}

/// What a body is, for names, verdicts and the ledger.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A locking soft switch piston (Eq 2.25).
    LockingPiston,
    /// A check-valve disc (Eqs 2.29, 2.32).
    Disc,
    /// The passive soft switch piston.
    PassivePiston,
}

/// How a body's motion changes its nodes' volumes: the node on its front grows by A x, the node
/// behind it (if it is a node) shrinks by the same, from A x_max at x = 0 (Eqs 2.12-2.13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Displacement {
    /// Face area A, m^2.
    pub area: f64,
    /// The node in front (index in [`super::System::nodes`]).
    pub grows: usize,
    /// The node behind, if the rear is a node and not a line.
    pub shrinks: Option<usize>,
}

/// The energy a body keeps and loses, for the ledger: its spring, its mass and its friction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energy {
    /// Viscous friction coefficient c, N s/m.
    pub friction: f64,
    /// Spring preload F_pre, N.
    pub preload: f64,
    /// Spring rate k, N/m.
    pub spring_rate: f64,
}

/// Eq 2.25's coefficients divided by the mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dynamics {
    /// A / m.
    pub area_over_mass: f64,
    /// k / m.
    pub rate_over_mass: f64,
    /// F_pre / m (a disc's cracking force P_crack A_d).
    pub preload_over_mass: f64,
    /// c / m.
    pub friction_over_mass: f64,
}

/// The steady flow (Bernoulli, jet momentum) force on a check-valve disc, a rig option
/// (docs/model.md "Flow forces on the check-valve discs"): F = K_f Cd pi d x (dP - P_crack),
/// acting to close the disc, dP = P_front - P_rear. It is the jet's momentum flux
/// rho Q |Q| cos(theta) / (Cd A) with Eqs 2.17-2.18's Q, and K_f = 2 cos(theta).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowForce {
    /// K_f Cd pi d / m: force per metre of lift and pascal of driving pressure, over the mass.
    pub gain_over_mass: f64,
    /// The cracking pressure P_crack of the valve's flow law, Pa.
    pub crack: f64,
}

impl FlowForce {
    /// The flow force over the mass at lift `x` and pressure drop `dp` (positive: closing).
    #[inline(always)]
    pub fn over_mass(&self, x: f64, dp: f64) -> f64 {
        self.gain_over_mass * x * (dp - self.crack)
    }
}

/// A body of the circuit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// What it is.
    pub kind: Kind,
    /// Short name for messages ("piston", "load check valve disc", ...).
    pub name: &'static str,
    /// Key of its state components and trace columns (`x_piston`, `v_load_cv`: "piston",
    /// "load_cv").
    pub key: &'static str,
    /// The port whose pressure pushes it open (toward x_max).
    pub front: Port,
    /// The port whose pressure pushes it closed.
    pub rear: Port,
    /// Its force balance over the mass.
    pub dynamics: Dynamics,
    /// Travel between its stops, m.
    pub travel: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Free, or held at a displacement.
    pub presence: Presence,
    /// The volume it displaces, if any (the discs' is neglected, as in the thesis).
    pub displaces: Option<Displacement>,
    /// Its energy terms, if they are in the ledger (the pistons; the discs' were never counted,
    /// as in the thesis' energy analysis).
    pub energy: Option<Energy>,
    /// The flow force on a check-valve disc, when that rig option is on (`None`: off, and the
    /// force balance is exactly the thesis').
    pub flow_force: Option<FlowForce>,
}

impl Body {
    /// Fills unused entries of [`super::System::bodies`].
    pub const PLACEHOLDER: Body = Body {
        kind: Kind::Disc,
        name: "",
        key: "",
        front: Port::TANK,
        rear: Port::TANK,
        dynamics: Dynamics {
            area_over_mass: 0.0,
            rate_over_mass: 0.0,
            preload_over_mass: 0.0,
            friction_over_mass: 0.0,
        },
        travel: 0.0,
        mass: 0.0,
        presence: Presence::Absent,
        displaces: None,
        energy: None,
        flow_force: None,
    };

    /// Eqs 2.25, 2.29, 2.32: acceleration at position `x` and velocity `v` with port pressures `p`
    /// ((P_front - P_rear) A - k x - F_pre - c v, over m), less a disc's flow force when that
    /// option is on ([`FlowForce`]); 0 for a held body.
    #[inline(always)]
    pub fn acceleration(&self, p: &Pressures, x: f64, v: f64) -> f64 {
        if self.presence != Presence::Free {
            return 0.0;
        }
        let d = &self.dynamics;
        let dp = p[self.front.ix()] - p[self.rear.ix()];
        let a = dp * d.area_over_mass - d.rate_over_mass * x - d.preload_over_mass - d.friction_over_mass * v;
        // off: exactly the thesis' expression (no term added, so no bit can change)
        match self.flow_force {
            Some(f) => a - f.over_mass(x, dp),
            None => a,
        }
    }

    /// The position a held body stays at, or `None` when it moves.
    #[inline(always)]
    pub fn hold(&self) -> Option<f64> {
        self.presence.hold()
    }

    /// Whether it moves.
    #[inline(always)]
    pub fn is_free(&self) -> bool {
        self.presence == Presence::Free
    }

    /// Kinetic plus spring energy at (x, v), J (0 outside the ledger).
    #[inline]
    pub fn mechanical_energy(&self, x: f64, v: f64) -> f64 {
        match self.energy {
            Some(e) => 0.5 * self.mass * v * v + e.preload * x + 0.5 * e.spring_rate * x * x,
            None => 0.0,
        }
    }

    /// The slots of the pressures that push it, with the sign of their force.
    #[inline(always)]
    pub fn force_slots(&self) -> (Option<usize>, Option<usize>) {
        (port_slot(self.front), port_slot(self.rear))
    }
}

/// Eqs 2.28 and 2.35: clamp a position to [0, max] and zero a velocity that points into a stop.
/// Returns (x, v, whether a stop acted on the velocity).
#[inline]
pub fn apply_stops(x: f64, v: f64, max: f64) -> (f64, f64, bool) {
    let x = if x < 0.0 {
        0.0
    } else if x > max {
        max
    } else {
        x
    };
    if (v < 0.0 && x <= 0.0) || (v > 0.0 && x >= max) { (x, 0.0, true) } else { (x, v, false) }
}
