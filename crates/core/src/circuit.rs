//! The circuit architectures, described once: which components each has, and whether each
//! moving body is free, held or absent (thesis chapter 1 and section 4.3).
//!
//! Every architecture shares the same pump, 3-way valve, switched volume, load and tank, and the
//! same model of each shared component, so they compare at one operating point:
//!
//! | architecture | locking piston | passive chamber | load path | relief valve | simulated |
//! |---|---|---|---|---|---|
//! | `soft-switch` | free | - | valve + load-line check valve | - | yes |
//! | `locked` | held at `locked_displacement_mm` | - | valve + check valve | - | yes |
//! | `none` | held at 0 | - | valve + check valve | - | yes |
//! | `passive` | held at 0 | free | valve + check valve | - | yes |
//! | `dual` | free | free | valve + check valve | - | yes |
//! | `check-valve` | held at 0 | - | check valve only | - | yes |
//! | `relief` | held at 0 | - | valve + check valve | on the switched volume | yes |
//! | `throttling` | - | - | a throttle | - | no: efficiency = flow fraction |
//!
//! Held pistons keep their hardware (leakage, back volume and check valves), as the thesis'
//! "PWM without soft switch" of Fig 4.13 does: an architecture then differs from `none` by
//! exactly the components it adds.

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

/// How the switched volume delivers to the load.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadPath {
    /// The 3-way valve's load port in series with the load-line check valve (Eq 2.16).
    Valve,
    /// The load-line check valve alone, in place of the valve's load port (Van de Ven's check
    /// valve control case, section 4.3): the PWM valve only opens and closes the tank path.
    CheckValve,
}

/// The components of one circuit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Components {
    /// The locking soft switch piston (Eqs 2.8, 2.21-2.28, 4.2).
    pub lock_piston: Presence,
    /// The passive soft switch: a spring-loaded piston chamber on the switched volume, back side
    /// vented to tank, no lock ([`crate::passive`]).
    pub passive_piston: Presence,
    /// The load path.
    pub load_path: LoadPath,
    /// A relief valve from the switched volume to tank ([`crate::relief`]).
    pub relief_valve: bool,
}

impl Components {
    /// The component that keys of `group` size, when this circuit lacks it (its keys then have
    /// no effect); `None` when the circuit has it or the group sizes a shared component.
    pub fn lacks(&self, group: crate::params::Group) -> Option<&'static str> {
        use crate::params::Group;
        match group {
            Group::Passive if self.passive_piston == Presence::Absent => Some("passive soft switch chamber"),
            Group::Relief if !self.relief_valve => Some("relief valve"),
            _ => None,
        }
    }
}

/// Which variant of the circuit is simulated (preset key `circuit`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case", tag = "kind"))]
pub enum Circuit {
    /// The soft switch piston moves freely (Figs 2.9, 4.2).
    SoftSwitch,
    /// The piston is locked at a displacement below the unlock point (thesis control case).
    Locked {
        /// Locked piston displacement, m.
        displacement: f64,
    },
    /// PWM without a soft switch (Fig 4.13): the piston is held at zero.
    /// Same dynamics as `Locked { displacement: 0.0 }`.
    NoSoftSwitch,
    /// PWM with a passive soft switch only: the locking piston held at zero.
    Passive,
    /// A passive and a locking soft switch on the same switched volume (Van de Ven, chapter 1).
    Dual,
    /// A check valve in place of the valve's load port, no soft switch (section 4.3).
    CheckValve,
    /// PWM without soft switch, a relief valve managing the switched volume's pressure spikes:
    /// the reference of the published energy-loss reductions (chapter 1).
    Relief,
}

impl Circuit {
    /// Every simulated circuit, the locked one at displacement 0.
    pub const ALL: [Circuit; 7] = [
        Circuit::SoftSwitch,
        Circuit::Locked { displacement: 0.0 },
        Circuit::NoSoftSwitch,
        Circuit::Passive,
        Circuit::Dual,
        Circuit::CheckValve,
        Circuit::Relief,
    ];

    /// The components of this circuit.
    pub fn components(&self) -> Components {
        let base = Components {
            lock_piston: Presence::Held(0.0),
            passive_piston: Presence::Absent,
            load_path: LoadPath::Valve,
            relief_valve: false,
        };
        match *self {
            Circuit::SoftSwitch => Components { lock_piston: Presence::Free, ..base },
            Circuit::Locked { displacement } => Components { lock_piston: Presence::Held(displacement), ..base },
            Circuit::NoSoftSwitch => base,
            Circuit::Passive => Components { passive_piston: Presence::Free, ..base },
            Circuit::Dual => Components { lock_piston: Presence::Free, passive_piston: Presence::Free, ..base },
            Circuit::CheckValve => Components { load_path: LoadPath::CheckValve, ..base },
            Circuit::Relief => Components { relief_valve: true, ..base },
        }
    }

    /// The piston displacement at which the locking piston is held, or `None` when it moves.
    pub fn held_at(&self) -> Option<f64> {
        match self.components().lock_piston {
            Presence::Free => None,
            p => p.hold(),
        }
    }

    /// Short name used in presets, tables and file names.
    pub fn name(&self) -> &'static str {
        self.architecture().name()
    }

    /// The architecture this circuit is.
    pub fn architecture(&self) -> Architecture {
        match self {
            Circuit::SoftSwitch => Architecture::SoftSwitch,
            Circuit::Locked { .. } => Architecture::Locked,
            Circuit::NoSoftSwitch => Architecture::None,
            Circuit::Passive => Architecture::Passive,
            Circuit::Dual => Architecture::Dual,
            Circuit::CheckValve => Architecture::CheckValve,
            Circuit::Relief => Architecture::Relief,
        }
    }
}

/// Every architecture a sweep can compare: the simulated circuits and the analytic throttling
/// reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Architecture {
    /// [`Circuit::SoftSwitch`].
    SoftSwitch,
    /// [`Circuit::Locked`] at the preset's locked displacement (0 unless the preset says).
    Locked,
    /// [`Circuit::NoSoftSwitch`].
    None,
    /// [`Circuit::Passive`].
    Passive,
    /// [`Circuit::Dual`].
    Dual,
    /// [`Circuit::CheckValve`].
    CheckValve,
    /// [`Circuit::Relief`].
    Relief,
    /// Throttling control: a throttle passing the delivered fraction of the pump flow at load
    /// pressure, efficiency equal to that fraction (Fig 4.13); analytic, not simulated.
    Throttling,
}

/// One architecture's description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArchitectureSpec {
    /// The architecture.
    pub architecture: Architecture,
    /// Name in presets, sweep files and outputs.
    pub name: &'static str,
    /// Legend label in plots.
    pub label: &'static str,
    /// One line on what it is, with its source.
    pub description: &'static str,
}

/// The table of every architecture, in the order tables and plots list them.
pub static ARCHITECTURES: [ArchitectureSpec; 8] = [
    ArchitectureSpec {
        architecture: Architecture::SoftSwitch,
        name: "soft-switch",
        label: "PWM with soft switch",
        description: "the thesis' locking soft switch, piston free (Figs 2.9, 4.2)",
    },
    ArchitectureSpec {
        architecture: Architecture::Locked,
        name: "locked",
        label: "PWM, soft switch locked",
        description: "the locking piston held at locked_displacement_mm (control case, section 4.1)",
    },
    ArchitectureSpec {
        architecture: Architecture::None,
        name: "none",
        label: "PWM without soft switch",
        description: "the locking piston held at 0 (Fig 4.13)",
    },
    ArchitectureSpec {
        architecture: Architecture::Passive,
        name: "passive",
        label: "PWM with passive soft switch",
        description: "a spring-loaded chamber on the switched volume, no lock (chapter 1, Rannow and Li's phase 1)",
    },
    ArchitectureSpec {
        architecture: Architecture::Dual,
        name: "dual",
        label: "PWM with passive + locking soft switch",
        description: "the passive chamber and the locking soft switch together (chapter 1, Van de Ven)",
    },
    ArchitectureSpec {
        architecture: Architecture::CheckValve,
        name: "check-valve",
        label: "PWM, check valve to load",
        description: "the load-line check valve in place of the valve's load port, no soft switch (section 4.3)",
    },
    ArchitectureSpec {
        architecture: Architecture::Relief,
        name: "relief",
        label: "PWM with relief valve",
        description: "no soft switch, a relief valve on the switched volume (reference of chapter 1's reductions)",
    },
    ArchitectureSpec {
        architecture: Architecture::Throttling,
        name: "throttling",
        label: "throttling control",
        description: "a throttle: efficiency equals the flow fraction delivered (Fig 4.13); not simulated",
    },
];

impl Architecture {
    /// Every architecture, in [`ARCHITECTURES`] order.
    pub const ALL: [Architecture; 8] = [
        Architecture::SoftSwitch,
        Architecture::Locked,
        Architecture::None,
        Architecture::Passive,
        Architecture::Dual,
        Architecture::CheckValve,
        Architecture::Relief,
        Architecture::Throttling,
    ];

    /// Its description.
    pub fn spec(self) -> &'static ArchitectureSpec {
        let i = Architecture::ALL.iter().position(|a| *a == self).unwrap_or(0);
        &ARCHITECTURES[i]
    }

    /// Name as written in presets, sweep files and outputs.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// Legend label in plots.
    pub fn label(self) -> &'static str {
        self.spec().label
    }

    /// The architecture of a name given by [`Architecture::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        ARCHITECTURES.iter().find(|a| a.name == s).map(|a| a.architecture)
    }

    /// Whether the architecture is simulated (all but the throttling reference).
    pub fn simulated(self) -> bool {
        self != Architecture::Throttling
    }

    /// The simulated circuit, with `locked_displacement` for [`Architecture::Locked`]; `None`
    /// for the analytic throttling reference.
    pub fn circuit(self, locked_displacement: f64) -> Option<Circuit> {
        Some(match self {
            Architecture::SoftSwitch => Circuit::SoftSwitch,
            Architecture::Locked => Circuit::Locked { displacement: locked_displacement },
            Architecture::None => Circuit::NoSoftSwitch,
            Architecture::Passive => Circuit::Passive,
            Architecture::Dual => Circuit::Dual,
            Architecture::CheckValve => Circuit::CheckValve,
            Architecture::Relief => Circuit::Relief,
            Architecture::Throttling => return None,
        })
    }

    /// The names of every architecture, for error messages: `"soft-switch", "locked", ...`.
    pub fn names_quoted(simulated_only: bool) -> &'static str {
        if simulated_only {
            "\"soft-switch\", \"locked\", \"none\", \"passive\", \"dual\", \"check-valve\", \"relief\""
        } else {
            "\"soft-switch\", \"locked\", \"none\", \"passive\", \"dual\", \"check-valve\", \"relief\", \"throttling\""
        }
    }
}

/// The throttling reference delivering flow fraction `flow_fraction` of the pump flow (Fig
/// 4.13): a throttle at load pressure passes that fraction, so its efficiency equals it.
pub fn throttling_efficiency(flow_fraction: f64) -> f64 {
    flow_fraction
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_quoted_lists_match_the_table() {
        for a in Architecture::ALL {
            assert_eq!(Architecture::from_name(a.name()), Some(a));
            assert!(Architecture::names_quoted(false).contains(&std::format!("\"{}\"", a.name())));
            assert_eq!(Architecture::names_quoted(true).contains(&std::format!("\"{}\"", a.name())), a.simulated());
            if let Some(c) = a.circuit(0.0) {
                assert_eq!(c.architecture(), a);
            }
        }
        assert_eq!(Architecture::from_name("nope"), None);
    }

    #[test]
    fn components_differ_from_none_by_what_each_adds() {
        let none = Circuit::NoSoftSwitch.components();
        assert_eq!(Circuit::Relief.components(), Components { relief_valve: true, ..none });
        assert_eq!(Circuit::CheckValve.components(), Components { load_path: LoadPath::CheckValve, ..none });
        assert_eq!(Circuit::Passive.components(), Components { passive_piston: Presence::Free, ..none });
        let dual = Circuit::Dual.components();
        assert!(dual.lock_piston.is_free() && dual.passive_piston.is_free());
        assert_eq!(Circuit::Locked { displacement: 1e-3 }.held_at(), Some(1e-3));
        assert_eq!(Circuit::SoftSwitch.held_at(), None);
    }
}
