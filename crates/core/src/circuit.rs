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
//! | `twin` | two, free (the second sized by `switch2_*`) | - | valve + check valve | - | yes |
//! | `accumulator` | held at 0 | - | valve + check valve | - (an accumulator on the switched volume) | yes |
//! | `throttling` | - | - | a throttle | - | no: efficiency = flow fraction |
//!
//! Held pistons keep their hardware (leakage, back volume and check valves), as the thesis'
//! "PWM without soft switch" of Fig 4.13 does: an architecture then differs from `none` by
//! exactly the components it adds.

use crate::components::accumulator::{GasCharge, Inlet};
use crate::components::body::Presence;
use crate::components::check_valve::{self, CheckValve};
use crate::components::leakage::{BackGap, FrontGap, LeakGeometry, annulus_conductance};
use crate::components::load_line;
use crate::components::load_path::{LoadPath, Route};
use crate::components::lock_port::{self, LockPort};
use crate::components::pump::Pump;
use crate::components::pump_leakage::PumpLeakage;
use crate::components::relief::Relief;
use crate::components::tank_port::{self, TankPort};
use crate::components::volume::{Compliance, Volume};
use crate::components::{Line, Port, Restriction, System, locking_piston, passive};
use crate::fluid::BulkModulus;
use crate::params::{Circuit, Params};

/// The components of one circuit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Components {
    /// The locking soft switch piston (Eqs 2.8, 2.21-2.28, 4.2).
    pub lock_piston: Presence,
    /// The passive soft switch: a spring-loaded piston chamber on the switched volume, back side
    /// vented to tank, no lock ([`crate::components::passive`]).
    pub passive_piston: Presence,
    /// The load path.
    pub load_path: Route,
    /// A relief valve from the switched volume to tank ([`crate::components::relief`]).
    pub relief_valve: bool,
    /// A second locking soft switch on the switched volume, with its own back volume and check
    /// valves (sized by the `switch2_*` keys).
    pub second_switch: bool,
    /// A gas-charged accumulator on the switched volume
    /// ([`crate::components::accumulator`]).
    pub accumulator: bool,
}

impl Components {
    /// The component that keys of `group` size, when this circuit lacks it (its keys then have
    /// no effect); `None` when the circuit has it or the group sizes a shared component.
    pub fn lacks(&self, group: crate::params::Group) -> Option<&'static str> {
        use crate::params::Group;
        match group {
            Group::Passive if self.passive_piston == Presence::Absent => Some("passive soft switch chamber"),
            Group::Relief if !self.relief_valve => Some("relief valve"),
            Group::Switch2 if !self.second_switch => Some("second soft switch"),
            Group::Accumulator if !self.accumulator => Some("accumulator"),
            _ => None,
        }
    }
}

/// Which instance plays which part in the report, the traces and the FMU outputs: the valve's
/// two ports, the pump, and the parts of the first soft switch (the thesis' figures are of
/// one switch), and the second soft switch's piston, back volume and lock port (its trace
/// columns, circuit `twin`). Indices into [`System::restrictions`] and [`System::bodies`]; `None` where the
/// circuit has no such part.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Roles {
    /// The pump.
    pub pump: usize,
    /// The valve's load path.
    pub load_path: usize,
    /// The valve's tank port.
    pub tank_port: usize,
    /// The back volume behind the first locking piston (a node index).
    pub back: Option<usize>,
    /// The first locking piston (a body index).
    pub piston: Option<usize>,
    /// Its lock port.
    pub lock_port: Option<usize>,
    /// Its front leakage gap.
    pub front_gap: Option<usize>,
    /// Its back leakage gap.
    pub back_gap: Option<usize>,
    /// Its back-to-load check valve, and that valve's disc.
    pub load_cv: Option<(usize, usize)>,
    /// Its tank-to-back check valve, and that valve's disc.
    pub tank_cv: Option<(usize, usize)>,
    /// The passive piston (a body index).
    pub passive: Option<usize>,
    /// The relief valve.
    pub relief: Option<usize>,
    /// The accumulator's node (a node index).
    pub accumulator: Option<usize>,
    /// The accumulator's inlet.
    pub accumulator_inlet: Option<usize>,
    /// The load-line node (rig option `load_line`; a node index).
    pub load_line: Option<usize>,
    /// The load relief valve from the load-line node to tank.
    pub load_relief: Option<usize>,
    /// The back volume behind the second locking piston (circuit `twin`; a node index).
    pub back2: Option<usize>,
    /// The second locking piston (circuit `twin`; a body index).
    pub piston2: Option<usize>,
    /// Its lock port.
    pub lock_port2: Option<usize>,
}

/// Adds a locking soft switch to a system under construction: its back volume first (nodes come
/// before bodies in the layout), then its bodies, then its restrictions.
struct SwitchBuilder {
    back: Port,
    back_node: usize,
    /// Where its load check valve delivers: [`Port::LOAD`] or the load-line node.
    load: Port,
}

impl SwitchBuilder {
    /// The back volume behind the piston (Eq 2.13: V_dead plus the piston's swept volume).
    fn node(sys: &mut System, p: &Params) -> Self {
        let back = sys.add_node(Volume::oil(
            "back volume",
            "back",
            p.dead_volume,
            BulkModulus::new(p.bulk_modulus, p.gamma, p.atmospheric_pressure, p.air_back, p.pressure_floor),
        ));
        SwitchBuilder { back, back_node: sys.n_nodes - 1, load: Port::LOAD }
    }

    /// The piston and its two check-valve discs; their body indices.
    fn bodies(&self, sys: &mut System, p: &Params, presence: Presence) -> (usize, usize, usize) {
        let switch = Port::node(0);
        // rig option: the discs' flow force, K_f Cd (0: off, the thesis' discs)
        let flow_force = p.rig.check_valve_flow_force * p.discharge_coefficient;
        sys.add_body(locking_piston::piston(switch, 0, self.back, self.back_node, p, presence));
        sys.add_body(check_valve::disc(
            "load check valve disc",
            "load_cv",
            self.back,
            self.load,
            &p.load_cv,
            p.viscosity,
            flow_force,
        ));
        sys.add_body(check_valve::disc(
            "tank check valve disc",
            "tank_cv",
            Port::TANK,
            self.back,
            &p.tank_cv,
            p.viscosity,
            flow_force,
        ));
        let n = sys.n_bodies;
        (n - 3, n - 2, n - 1)
    }

    /// Its restrictions, in the order the back volume's net inflow sums them (Eq 2.13): the tank
    /// check valve, the front leakage, the load check valve, the lock port, the back leakage.
    fn restrictions(&self, sys: &mut System, p: &Params, bodies: (usize, usize, usize), roles: &mut Roles) {
        let switch = Port::node(0);
        let (piston, load_disc, tank_disc) = bodies;
        let x = sys.body_slot(piston);
        let geometry = LeakGeometry {
            front_land: p.front_land,
            rear_land: p.rear_land,
            shim: p.sleeve_shim,
            close_travel: p.lock_close_travel(),
            open_travel: p.lock_open_travel,
            min_len: p.min_leak_length,
            conductance: annulus_conductance(p.piston_diameter, p.piston_gap, p.viscosity),
        };
        let unlock_distance = p.unlock_distance();
        let (d, w, n) = (p.sleeve_hole_diameter, p.groove_width, p.sleeve_hole_count as f64);
        let (x_load_disc, x_tank_disc) = (sys.body_slot(load_disc), sys.body_slot(tank_disc));
        let add = |sys: &mut System, r: Restriction| {
            sys.add(r);
            sys.n_restrictions - 1
        };
        let tank_cv = add(
            sys,
            Restriction::CheckValve(CheckValve {
                from: Port::TANK,
                to: self.back,
                diameter: p.tank_cv.diameter,
                crack: p.tank_cv.crack_pressure,
                disc: x_tank_disc,
                to_load: false,
            }),
        );
        let front_gap = add(sys, Restriction::FrontGap(FrontGap { from: switch, to: self.back, piston: x, geometry }));
        let load_cv = add(
            sys,
            Restriction::CheckValve(CheckValve {
                from: self.back,
                to: self.load,
                diameter: p.load_cv.diameter,
                crack: p.load_cv.crack_pressure,
                disc: x_load_disc,
                to_load: true,
            }),
        );
        let lock_port = add(
            sys,
            Restriction::LockPort(LockPort {
                from: self.back,
                piston: x,
                unlock_distance,
                hole_diameter: d,
                groove_width: w,
                hole_count: n,
                max_displacement: p.max_displacement,
                area_at_stop: lock_port::lock_port_area(p.max_displacement - unlock_distance, d, w, n),
                internal_cda: if p.lock_port_series {
                    Some(p.discharge_coefficient * p.internal_port_area)
                } else {
                    None
                },
            }),
        );
        let back_gap = add(sys, Restriction::BackGap(BackGap { from: self.back, piston: x, geometry }));
        if roles.piston.is_none() {
            roles.back = Some(self.back_node);
            roles.piston = Some(piston);
            roles.lock_port = Some(lock_port);
            roles.front_gap = Some(front_gap);
            roles.back_gap = Some(back_gap);
            roles.load_cv = Some((load_cv, load_disc));
            roles.tank_cv = Some((tank_cv, tank_disc));
        } else if roles.piston2.is_none() {
            roles.back2 = Some(self.back_node);
            roles.piston2 = Some(piston);
            roles.lock_port2 = Some(lock_port);
        }
    }
}

/// The switched volume (Eqs 2.9-2.12): V_switch plus the rig options' hose and pump-outlet oil
/// (docs/model.md "Rig options"), with the hoses' wall compliance when it is set. With every
/// option off (0) this is Table 2.2's oil chamber bit for bit (V_switch + 0 + 0 is V_switch).
fn switched_volume(p: &Params, oil: BulkModulus) -> Volume {
    let r = &p.rig;
    let base = p.switch_volume + r.hose_volume + r.pump_outlet_volume;
    let c_wall = r.wall_compliance();
    let law = if c_wall > 0.0 { Compliance::Walled(c_wall) } else { Compliance::Oil };
    Volume { name: "switched volume", key: "switch", base, bulk: oil, law }
}

impl Circuit {
    /// The circuit's system of components, built from the parameters (SI), and the roles its
    /// instances play. The lists' order is the layout's and every sum's: the switched volume,
    /// the soft switch's back volume; the locking piston, its discs, the passive piston; the
    /// pump, the valve's load path and tank port, the soft switch's five restrictions, the relief
    /// valve, the accumulator's inlet, the pump's leakage and the load relief valve (rig options).
    /// The accumulator's node follows the back volumes, and the load-line node (rig option
    /// `load_line`) comes last; with it, every restriction that ends at the load (the valve's
    /// load path, each back-to-load check valve) ends at that node instead of the fixed port.
    pub fn system(&self, p: &Params) -> (System, Roles) {
        let comps = self.components();
        let mut sys = System::empty();
        let mut roles = Roles::default();
        let oil = BulkModulus::new(p.bulk_modulus, p.gamma, p.atmospheric_pressure, p.air_switch, p.pressure_floor);
        let switch = sys.add_node(switched_volume(p, oil));
        let mut soft_switch = SwitchBuilder::node(&mut sys, p);
        let p2 = p.switch2.over(p);
        let mut second = comps.second_switch.then(|| SwitchBuilder::node(&mut sys, &p2));
        let accumulator = comps.accumulator.then(|| {
            let a = &p.accumulator;
            sys.add_node(Volume {
                name: "accumulator",
                key: "accumulator",
                base: a.port_volume,
                bulk: oil,
                law: Compliance::GasCharged(GasCharge::new(p.atmospheric_pressure + a.precharge, a.volume, a.exponent)),
            })
        });
        let ll = &p.rig.load_line;
        let load_line = ll.enabled.then(|| sys.add_node(load_line::node(ll, p.atmospheric_pressure, oil)));
        let load = load_line.unwrap_or(Port::LOAD);
        soft_switch.load = load;
        if let Some(s) = second.as_mut() {
            s.load = load;
        }
        let bodies = soft_switch.bodies(&mut sys, p, comps.lock_piston);
        if comps.passive_piston.is_free() {
            sys.add_body(passive::piston(switch, 0, &p.passive));
            roles.passive = Some(sys.n_bodies - 1);
        }
        let second = second.map(|s| {
            let b = s.bodies(&mut sys, &p2, Presence::Free);
            (s, b)
        });
        sys.add(Restriction::Pump(Pump { to: switch, flow: p.pump_flow }));
        roles.pump = sys.n_restrictions - 1;
        sys.add(Restriction::LoadPath(LoadPath {
            from: switch,
            to: load,
            route: comps.load_path,
            port_height: p.load_port_height,
            port_base: p.load_port_base,
            check_cda: p.load_line_cda,
            crack: p.load_line_crack,
        }));
        roles.load_path = sys.n_restrictions - 1;
        sys.add(Restriction::TankPort(TankPort::new(
            switch,
            tank_port::tank_port_start(p.load_port_height, p.port_overlap),
            tank_port::tank_depth_per_travel(p.tank_port_radius, p.tank_port_angle, p.tank_port_height),
            p.tank_port_radius,
            p.spool_stroke(),
        )));
        roles.tank_port = sys.n_restrictions - 1;
        soft_switch.restrictions(&mut sys, p, bodies, &mut roles);
        if let Some((s, b)) = second {
            s.restrictions(&mut sys, &p2, b, &mut roles);
        }
        if comps.relief_valve {
            sys.add(Restriction::Relief(Relief {
                from: switch,
                gain: p.relief.gain,
                crack: p.relief.crack_pressure,
                line: Line::ReliefValve,
            }));
            roles.relief = Some(sys.n_restrictions - 1);
        }
        if let Some(to) = accumulator {
            sys.add(Restriction::AccumulatorInlet(Inlet { from: switch, to, area: p.accumulator.inlet_area }));
            roles.accumulator_inlet = Some(sys.n_restrictions - 1);
            roles.accumulator = to.node_index();
        }
        if p.rig.pump_leakage > 0.0 {
            sys.add(Restriction::PumpLeakage(PumpLeakage { from: switch, coefficient: p.rig.pump_leakage }));
        }
        if let Some(from) = load_line {
            // cracking at the case's load pressure, so `load_pressure_mpa` keeps its meaning
            let crack = p.load_pressure - p.tank_pressure;
            sys.add(Restriction::Relief(Relief { from, gain: ll.relief_gain, crack, line: Line::Load }));
            roles.load_relief = Some(sys.n_restrictions - 1);
            roles.load_line = from.node_index();
        }
        (sys, roles)
    }
}

impl Circuit {
    /// Every simulated circuit, the locked one at displacement 0.
    pub const ALL: [Circuit; 9] = [
        Circuit::SoftSwitch,
        Circuit::Locked { displacement: 0.0 },
        Circuit::NoSoftSwitch,
        Circuit::Passive,
        Circuit::Dual,
        Circuit::CheckValve,
        Circuit::Relief,
        Circuit::Twin,
        Circuit::Accumulator,
    ];

    /// The components of this circuit.
    pub fn components(&self) -> Components {
        let base = Components {
            lock_piston: Presence::Held(0.0),
            passive_piston: Presence::Absent,
            load_path: Route::Valve,
            relief_valve: false,
            second_switch: false,
            accumulator: false,
        };
        match *self {
            Circuit::SoftSwitch => Components { lock_piston: Presence::Free, ..base },
            Circuit::Locked { displacement } => Components { lock_piston: Presence::Held(displacement), ..base },
            Circuit::NoSoftSwitch => base,
            Circuit::Passive => Components { passive_piston: Presence::Free, ..base },
            Circuit::Dual => Components { lock_piston: Presence::Free, passive_piston: Presence::Free, ..base },
            Circuit::CheckValve => Components { load_path: Route::CheckValve, ..base },
            Circuit::Relief => Components { relief_valve: true, ..base },
            Circuit::Twin => Components { lock_piston: Presence::Free, second_switch: true, ..base },
            Circuit::Accumulator => Components { accumulator: true, ..base },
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
            Circuit::Twin => Architecture::Twin,
            Circuit::Accumulator => Architecture::Accumulator,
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
    /// [`Circuit::Twin`].
    Twin,
    /// [`Circuit::Accumulator`].
    Accumulator,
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
pub static ARCHITECTURES: [ArchitectureSpec; 10] = [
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
        architecture: Architecture::Twin,
        name: "twin",
        label: "two soft switches",
        description: "two locking soft switches on the switched volume, the second sized by the switch2_* keys",
    },
    ArchitectureSpec {
        architecture: Architecture::Accumulator,
        name: "accumulator",
        label: "PWM with accumulator",
        description: "no soft switch, a gas-charged accumulator on the switched volume (the rig's, Fig 3.13, moved off the load line)",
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
    pub const ALL: [Architecture; 10] = [
        Architecture::SoftSwitch,
        Architecture::Locked,
        Architecture::None,
        Architecture::Passive,
        Architecture::Dual,
        Architecture::CheckValve,
        Architecture::Relief,
        Architecture::Twin,
        Architecture::Accumulator,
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
            Architecture::Twin => Circuit::Twin,
            Architecture::Accumulator => Circuit::Accumulator,
            Architecture::Throttling => return None,
        })
    }

    /// The names of every architecture, for error messages: `"soft-switch", "locked", ...`.
    pub fn names_quoted(simulated_only: bool) -> &'static str {
        if simulated_only {
            "\"soft-switch\", \"locked\", \"none\", \"passive\", \"dual\", \"check-valve\", \"relief\", \"twin\", \"accumulator\""
        } else {
            "\"soft-switch\", \"locked\", \"none\", \"passive\", \"dual\", \"check-valve\", \"relief\", \"twin\", \"accumulator\", \"throttling\""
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
        assert_eq!(Circuit::Accumulator.components(), Components { accumulator: true, ..none });
        // the accumulator's keys have no effect on a circuit without one
        use crate::params::Group;
        for c in Circuit::ALL {
            let lacks = c.components().lacks(Group::Accumulator);
            assert_eq!(lacks.is_none(), c == Circuit::Accumulator, "{}", c.name());
        }
        assert_eq!(none.lacks(Group::Accumulator), Some("accumulator"));
        assert_eq!(Circuit::CheckValve.components(), Components { load_path: Route::CheckValve, ..none });
        assert_eq!(Circuit::Passive.components(), Components { passive_piston: Presence::Free, ..none });
        let dual = Circuit::Dual.components();
        assert!(dual.lock_piston.is_free() && dual.passive_piston.is_free());
        assert_eq!(Circuit::Locked { displacement: 1e-3 }.held_at(), Some(1e-3));
        assert_eq!(Circuit::SoftSwitch.held_at(), None);
    }
}
