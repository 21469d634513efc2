//! The state vector of a circuit and the names of its components.
//!
//! The layout comes from the circuit's component lists ([`crate::components::System`]): the
//! spool, then each node's pressure, then each body's position and velocity. Solvers work on the
//! first [`State::len`] components; nothing outside the components knows which slot is which.

use crate::components::MAX_STATES;

/// Dynamic state of a circuit, SI: a vector laid out by its [`crate::components::System`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    /// The components; those past `len` are zero.
    pub y: [f64; MAX_STATES],
    /// How many components the circuit has.
    pub len: usize,
}

impl Default for State {
    fn default() -> Self {
        State { y: [0.0; MAX_STATES], len: 0 }
    }
}

impl State {
    /// A state of `len` components, all zero.
    pub fn zeros(len: usize) -> Self {
        State { y: [0.0; MAX_STATES], len }
    }

    /// The circuit's components.
    #[inline(always)]
    pub fn as_slice(&self) -> &[f64] {
        &self.y[..self.len]
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.as_slice().iter().all(|v| v.is_finite())
    }
}

/// What a state component is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Quantity {
    /// The spool position, m.
    #[default]
    Spool,
    /// A node's pressure, Pa.
    Pressure,
    /// A body's position, m.
    Position,
    /// A body's velocity, m/s.
    Velocity,
}

impl Quantity {
    /// The SI unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Quantity::Spool | Quantity::Position => "m",
            Quantity::Pressure => "Pa",
            Quantity::Velocity => "m/s",
        }
    }
}

/// A component of a [`State`], named by its quantity and its component's key: `p_switch`,
/// `x_piston`, `v_load_cv` (as in JSON and the trace columns).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StateComponent {
    /// What it is.
    pub quantity: Quantity,
    /// The key of its node or body ("switch", "piston", ...; empty for the spool).
    pub key: &'static str,
}

impl core::fmt::Display for StateComponent {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.quantity {
            Quantity::Spool => f.write_str("spool"),
            Quantity::Pressure => write!(f, "p_{}", self.key),
            Quantity::Position => write!(f, "x_{}", self.key),
            Quantity::Velocity => write!(f, "v_{}", self.key),
        }
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for StateComponent {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// A state with the names of its components, for error messages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NamedState {
    /// The state.
    pub state: State,
    /// The name of each component.
    pub names: [StateComponent; MAX_STATES],
}

impl core::fmt::Display for NamedState {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for (i, (v, n)) in self.state.as_slice().iter().zip(&self.names).enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{n} {v:.4e} {}", n.quantity.unit())?;
        }
        Ok(())
    }
}
