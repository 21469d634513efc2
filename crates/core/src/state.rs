//! The state vector of the circuit.
//!
//! Its components are ordered so that a circuit's absent bodies come last: every circuit uses
//! the first [`crate::model::Model::active_len`] of them, and solvers work on those alone.

/// Dynamic state of the circuit: spool, two pressures, piston, two check valve discs and the
/// passive soft switch piston. SI.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    /// Spool position s in [0, x_max]; 0 = load port fully open, x_max = tank port open, m.
    pub spool: f64,
    /// Switched-volume pressure P_switch, Pa absolute.
    pub p_switch: f64,
    /// Back-volume pressure P_back, Pa absolute.
    pub p_back: f64,
    /// Piston displacement x_p, m.
    pub x_piston: f64,
    /// Piston velocity, m/s.
    pub v_piston: f64,
    /// Load check valve disc lift, m.
    pub x_load_cv: f64,
    /// Load check valve disc velocity, m/s.
    pub v_load_cv: f64,
    /// Tank check valve disc lift, m.
    pub x_tank_cv: f64,
    /// Tank check valve disc velocity, m/s.
    pub v_tank_cv: f64,
    /// Passive soft switch piston displacement, m (0 where the circuit has none).
    pub x_passive: f64,
    /// Passive soft switch piston velocity, m/s.
    pub v_passive: f64,
}

impl State {
    /// Number of components.
    pub const LEN: usize = 11;

    /// The components in a fixed order (see [`State::from_array`]).
    pub fn to_array(&self) -> [f64; Self::LEN] {
        [
            self.spool,
            self.p_switch,
            self.p_back,
            self.x_piston,
            self.v_piston,
            self.x_load_cv,
            self.v_load_cv,
            self.x_tank_cv,
            self.v_tank_cv,
            self.x_passive,
            self.v_passive,
        ]
    }

    /// Build from the order of [`State::to_array`].
    pub fn from_array(a: [f64; Self::LEN]) -> Self {
        State {
            spool: a[0],
            p_switch: a[1],
            p_back: a[2],
            x_piston: a[3],
            v_piston: a[4],
            x_load_cv: a[5],
            v_load_cv: a[6],
            x_tank_cv: a[7],
            v_tank_cv: a[8],
            x_passive: a[9],
            v_passive: a[10],
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// A component of [`State`], named as in [`State::to_array`]'s order and the trace columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[allow(missing_docs)]
pub enum StateComponent {
    #[default]
    Spool,
    PSwitch,
    PBack,
    XPiston,
    VPiston,
    XLoadCv,
    VLoadCv,
    XTankCv,
    VTankCv,
    XPassive,
    VPassive,
}

impl StateComponent {
    /// Every component in [`State::to_array`] order.
    pub const ALL: [StateComponent; State::LEN] = [
        StateComponent::Spool,
        StateComponent::PSwitch,
        StateComponent::PBack,
        StateComponent::XPiston,
        StateComponent::VPiston,
        StateComponent::XLoadCv,
        StateComponent::VLoadCv,
        StateComponent::XTankCv,
        StateComponent::VTankCv,
        StateComponent::XPassive,
        StateComponent::VPassive,
    ];
}

impl core::fmt::Display for State {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "spool {:.4e} m, P_switch {:.4e} Pa, P_back {:.4e} Pa, x_p {:.4e} m, v_p {:.4e} m/s, \
             load disc {:.3e} m / {:.3e} m/s, tank disc {:.3e} m / {:.3e} m/s, passive {:.3e} m / {:.3e} m/s",
            self.spool,
            self.p_switch,
            self.p_back,
            self.x_piston,
            self.v_piston,
            self.x_load_cv,
            self.v_load_cv,
            self.x_tank_cv,
            self.v_tank_cv,
            self.x_passive,
            self.v_passive
        )
    }
}
