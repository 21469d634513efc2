//! The layout of the state vector: which slot holds which component, and the moving bodies
//! solvers, events, traces and metrics loop over.
//!
//! Slots of absent bodies come last, so a circuit uses the first
//! [`crate::model::Model::active_len`] components (the passive chamber's two are the last).

/// Slot of the spool position (prescribed motion, Eq 4.3).
pub const SPOOL: usize = 0;
/// Slot of the switched-volume pressure (Eq 2.12).
pub const P_SWITCH: usize = 1;
/// Slot of the back-volume pressure (Eq 2.13).
pub const P_BACK: usize = 2;

/// A moving body: a mass on a spring between two stops, with a position and a velocity slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// The locking soft switch piston (Eq 2.25).
    Piston,
    /// The back-to-load check valve disc (Eq 2.32).
    LoadDisc,
    /// The tank-to-back check valve disc (Eq 2.29).
    TankDisc,
    /// The passive soft switch piston ([`crate::passive`]).
    Passive,
}

impl Body {
    /// Every body, in slot order.
    pub const ALL: [Body; 4] = [Body::Piston, Body::LoadDisc, Body::TankDisc, Body::Passive];

    /// Its (position, velocity) slots in [`crate::State::to_array`].
    #[inline]
    pub const fn slots(self) -> (usize, usize) {
        match self {
            Body::Piston => (3, 4),
            Body::LoadDisc => (5, 6),
            Body::TankDisc => (7, 8),
            Body::Passive => (9, 10),
        }
    }

    /// Whether its kinetic and spring energy are in the ledger (the pistons; the discs' are
    /// negligible and were never counted, as in the thesis' energy analysis).
    #[inline]
    pub const fn in_ledger(self) -> bool {
        matches!(self, Body::Piston | Body::Passive)
    }

    /// Short name for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Body::Piston => "piston",
            Body::LoadDisc => "load check valve disc",
            Body::TankDisc => "tank check valve disc",
            Body::Passive => "passive piston",
        }
    }
}
