//! The circuit's components, one file each, and the system they are assembled into.
//!
//! A lumped hydraulic circuit splits into three kinds of component (docs/architecture.md):
//!
//! - **nodes** ([`volume::Volume`]): chambers with a pressure state and a compliance (the
//!   switched volume, the back volume behind each locking piston, an accumulator's oil side);
//! - **restrictions** ([`Restriction`]): a flow between two ports from their pressures and an
//!   opening (the pump as a flow source, the valve's load path and tank port, the check valves,
//!   the lock port, the leakage gaps, the relief valve, an accumulator's inlet);
//! - **bodies** ([`body::Body`]): a mass on a spring between two stops, pushed by the pressures
//!   of two ports, whose motion displaces volume in its nodes (the locking and the passive
//!   pistons, the check-valve discs).
//!
//! Each component's file declares its ports, its law (flow or force) with its Jacobian terms,
//! its events (a body's stops, a port's opening edge), its ledger line and its state's nominal
//! scale. A circuit ([`crate::circuit`]) is a [`System`]: lists of instances built from the
//! parameters. The layout of the state vector follows the lists: the spool (slot
//! [`SPOOL`]), then each node's pressure, then each body's position and velocity. Model, solvers,
//! metrics, traces and the Jacobian loop over the lists; none of them knows a component's slots.
//!
//! The order of the lists is the order every sum runs in (net inflows, ledger lines, Jacobian
//! entries), so results are bit-identical whatever the number of instances elsewhere.

pub mod accumulator;
pub mod body;
pub mod check_valve;
pub mod leakage;
pub mod load_line;
pub mod load_path;
pub mod lock_port;
pub mod locking_piston;
pub mod passive;
pub mod pump;
pub mod pump_leakage;
pub mod relief;
pub mod tank_port;
pub mod volume;

use body::{Body, Displacement};
use volume::Volume;

/// Slot of the spool position: the valve's prescribed motion (Eq 4.3) comes first in every layout.
pub const SPOOL: usize = 0;
/// Most nodes a circuit can have.
pub const MAX_NODES: usize = 4;
/// Most bodies a circuit can have.
pub const MAX_BODIES: usize = 8;
/// Most restrictions a circuit can have.
pub const MAX_RESTRICTIONS: usize = 20;
/// Most state components: the spool, every node's pressure, every body's position and velocity.
pub const MAX_STATES: usize = 1 + MAX_NODES + 2 * MAX_BODIES;

/// Where a component connects: a node of the circuit (its index in [`System::nodes`]) or one of
/// the two lines held at a fixed pressure; an index into a [`Pressures`] array, so a law reads
/// any port's pressure without a branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Port(u8);

impl Port {
    /// The tank line, at P_tank.
    pub const TANK: Port = Port(MAX_NODES as u8);
    /// The load line, at P_load (the thesis' fixed load; with rig option `load_line` the load
    /// is a node and nothing connects here).
    pub const LOAD: Port = Port(MAX_NODES as u8 + 1);

    /// Node `i` of the circuit.
    pub const fn node(i: usize) -> Port {
        assert!(i < MAX_NODES);
        Port(i as u8)
    }

    /// The node's index, or `None` for the tank and load lines.
    #[inline(always)]
    pub const fn node_index(self) -> Option<usize> {
        if (self.0 as usize) < MAX_NODES { Some(self.0 as usize) } else { None }
    }

    /// Its index in a [`Pressures`] array (masked to the array's length, which is a power of
    /// two, so indexing needs no bounds check in the hot loop).
    #[inline(always)]
    pub const fn ix(self) -> usize {
        (self.0 as usize) & (PORTS - 1)
    }
}

/// Length of a per-port array: every node, the tank and the load line, rounded up to a power of
/// two (see [`Port::ix`]).
pub const PORTS: usize = (MAX_NODES + 2).next_power_of_two();

/// The pressure at every port, Pa absolute: the nodes' from the state, then P_tank and P_load.
pub type Pressures = [f64; PORTS];

/// What the laws need besides the state: the fixed pressures and the orifice constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Env {
    /// P_tank, Pa absolute.
    pub tank_pressure: f64,
    /// P_load, Pa absolute.
    pub load_pressure: f64,
    /// Cd of every orifice (Table 2.1).
    pub cd: f64,
    /// sqrt(2 / rho).
    pub sqrt_2_rho: f64,
    /// Laminar transition pressure of the orifice laws, Pa: 0 (the thesis' square-root law, and
    /// always for the Euler solver); the adaptive solver sets its regularisation here.
    pub laminar_pressure: f64,
    /// sqrt(laminar_pressure).
    pub sqrt_laminar_pressure: f64,
}

impl Env {
    /// The pressure at every port in state `y` of a circuit with `n_nodes` nodes.
    #[inline(always)]
    pub fn pressures(&self, y: &[f64], n_nodes: usize) -> Pressures {
        let mut p = [0.0; PORTS];
        p[..n_nodes].copy_from_slice(&y[node_slot(0)..node_slot(n_nodes)]);
        p[Port::TANK.ix()] = self.tank_pressure;
        p[Port::LOAD.ix()] = self.load_pressure;
        p
    }

    /// The pressure at `port` measured from the tank line, as the energy ledger reads it
    /// (model-notes: fluid returned to tank carries no energy; at the tank port exactly 0).
    #[inline(always)]
    pub fn gauge(&self, port: Port, p: &Pressures) -> f64 {
        p[port.ix()] - self.tank_pressure
    }
}

/// Slot of node `i`'s pressure.
#[inline(always)]
pub const fn node_slot(i: usize) -> usize {
    SPOOL + 1 + i
}

/// The state slot of a port's pressure, if it is a node.
#[inline(always)]
pub fn port_slot(port: Port) -> Option<usize> {
    port.node_index().map(node_slot)
}

pub use crate::ledger::{LINES, Line};

/// Partial derivatives of one flow with respect to state slots, in the order the law writes
/// them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Partials {
    /// (slot, d flow / d slot) pairs.
    pub terms: [(usize, f64); 4],
    /// How many of `terms` are set.
    pub len: usize,
}

impl Partials {
    /// Add a term (a port that is not a node has no slot and is skipped).
    #[inline(always)]
    pub fn push(&mut self, slot: Option<usize>, d: f64) {
        if let Some(s) = slot {
            self.terms[self.len] = (s, d);
            self.len += 1;
        }
    }

    /// The terms set.
    #[inline(always)]
    pub fn iter(&self) -> impl Iterator<Item = &(usize, f64)> {
        self.terms[..self.len].iter()
    }
}

/// What a restriction declares: its ports, its law and its ledger line.
pub trait Law {
    /// The ports it connects; its flow is positive from the first to the second.
    fn ports(&self) -> (Port, Port);
    /// A copy connecting `from` and `to` instead, for the ports it has (a port it always
    /// connects, such as the tank, stays): the shape that states a restriction's ports hands
    /// its law a copy at those constants (the same ports, [`Thesis`] checked them).
    fn at_ports(&self, _from: Port, _to: Port) -> Self
    where
        Self: Sized + Copy,
    {
        *self
    }
    /// Geometric open area at state `y`, m^2 (not multiplied by Cd; 0 for a restriction without
    /// an opening, such as a leakage gap or the pump).
    fn area(&self, _y: &[f64]) -> f64 {
        0.0
    }
    /// Its flow at port pressures `p` and state `y` with open area `area` (from [`Law::area`]),
    /// m^3/s.
    fn flow(&self, env: &Env, p: &Pressures, y: &[f64], area: f64) -> f64;
    /// The partial derivatives of [`Law::flow`] (the adaptive solver's Jacobian; on a kink, the
    /// branch the state is on). Each type's is `#[inline(always)]`, so that the Jacobian's visit
    /// of a known kind keeps the terms in registers (the default sweep measured faster with it
    /// than without, README, Performance).
    fn partials(&self, env: &Env, p: &Pressures, y: &[f64], area: f64) -> Partials;
    /// [`Law::area`] and then [`Law::flow`] at that area (one dispatch in the hot loop).
    #[inline(always)]
    fn area_and_flow(&self, env: &Env, p: &Pressures, y: &[f64]) -> (f64, f64) {
        let a = self.area(y);
        (a, self.flow(env, p, y, a))
    }
    /// The ledger line its throttling loss goes to: (P_from - P_to) Q, tank-referenced.
    fn line(&self) -> Line;
    /// The line of the load flow it carries, when it ends at the load: the fixed load port, or
    /// the load-line node (rig option `load_line`). Its flow is counted in that line's volume;
    /// its delivered energy (P_load - P_tank) Q is booked to the line only when it ends at the
    /// fixed port, since with the load line the load relief valve delivers
    /// ([`load_line`]: a [`relief::Relief`] booked on [`Line::Load`]).
    fn delivers(&self) -> Option<Line> {
        None
    }
    /// The slot of a body whose position moves an edge of its opening (the lock port), with the
    /// position of the edge: solvers locate the instant the body crosses it as a state event
    /// while the body moves, and metrics date the crossing (the unlock).
    fn edge(&self) -> Option<(usize, f64)> {
        None
    }
}

/// Defines [`Restriction`], the enum of every restriction type, and its dispatch: a new type is
/// one file implementing [`Law`] plus one line here.
macro_rules! restrictions {
    ($($variant:ident($ty:ty) = $doc:literal,)*) => {
        /// A restriction of the circuit: one of the types below (static dispatch in the hot loop).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Restriction {
            $(#[doc = $doc] $variant($ty),)*
        }

        impl Law for Restriction {
            #[inline(always)]
            fn ports(&self) -> (Port, Port) {
                match self { $(Restriction::$variant(r) => r.ports(),)* }
            }
            #[inline(always)]
            fn area(&self, y: &[f64]) -> f64 {
                match self { $(Restriction::$variant(r) => r.area(y),)* }
            }
            #[inline(always)]
            fn flow(&self, env: &Env, p: &Pressures, y: &[f64], area: f64) -> f64 {
                match self { $(Restriction::$variant(r) => r.flow(env, p, y, area),)* }
            }
            #[inline(always)]
            fn area_and_flow(&self, env: &Env, p: &Pressures, y: &[f64]) -> (f64, f64) {
                match self { $(Restriction::$variant(r) => r.area_and_flow(env, p, y),)* }
            }
            #[inline(always)]
            fn partials(&self, env: &Env, p: &Pressures, y: &[f64], area: f64) -> Partials {
                match self { $(Restriction::$variant(r) => r.partials(env, p, y, area),)* }
            }
            #[inline(always)]
            fn line(&self) -> Line {
                match self { $(Restriction::$variant(r) => r.line(),)* }
            }
            #[inline(always)]
            fn delivers(&self) -> Option<Line> {
                match self { $(Restriction::$variant(r) => r.delivers(),)* }
            }
            #[inline(always)]
            fn edge(&self) -> Option<(usize, f64)> {
                match self { $(Restriction::$variant(r) => r.edge(),)* }
            }
        }

        $(impl Variant for $ty {
            #[inline(always)]
            fn of(r: &Restriction) -> Option<&Self> {
                match r {
                    Restriction::$variant(x) => Some(x),
                    #[allow(unreachable_patterns)]
                    _ => None,
                }
            }
        })*
    };
}

/// A restriction type as one variant of [`Restriction`]: the shape that knows a system's kinds
/// unwraps each restriction to its own type, so the hot loop calls its law directly.
pub trait Variant: Law + Sized {
    /// `r`'s own value, if `r` is of this type.
    fn of(r: &Restriction) -> Option<&Self>;
}

/// One computation over each restriction of a system, in list order ([`Shape::each_restriction`]):
/// called with each restriction's own type where the shape knows it, with [`Restriction`]
/// otherwise (the same law either way, so the same bits).
pub trait RestrictionVisitor {
    /// Restriction `i` of the list, `r`.
    fn visit<L: Law>(&mut self, i: usize, r: &L);
}

/// [`RestrictionVisitor::visit`] with restriction `i` as type `T` at the ports of `m` (the kind
/// and ports the shape states, checked when the shape was chosen; the enum path keeps a wrong
/// kind correct, just slower).
#[inline(always)]
fn visit_as<T: Variant + Copy, V: RestrictionVisitor>(v: &mut V, rs: &[Restriction], i: usize, m: Meta) {
    match T::of(&rs[i]) {
        Some(r) => v.visit(i, &r.at_ports(m.from, m.to)),
        None => visit_enum(v, rs, i),
    }
}

/// The enum path of [`visit_as`], out of the hot loop.
#[cold]
#[inline(never)]
fn visit_enum<V: RestrictionVisitor>(v: &mut V, rs: &[Restriction], i: usize) {
    v.visit(i, &rs[i]);
}

restrictions! {
    Pump(pump::Pump) = "The fixed-displacement pump: a flow source from tank.",
    LoadPath(load_path::LoadPath) = "The valve's load port in series with the load-line check valve (Eq 2.16).",
    TankPort(tank_port::TankPort) = "The valve's tank port (Eqs 2.6, 2.14).",
    CheckValve(check_valve::CheckValve) = "A disc check valve (Eqs 2.7, 2.17-2.18).",
    FrontGap(leakage::FrontGap) = "Leakage past the piston's front land (Eq 2.23).",
    LockPort(lock_port::LockPort) = "The lock port through the sleeve holes (Eqs 2.8, 2.19, 4.2).",
    BackGap(leakage::BackGap) = "Leakage past the piston's rear land (Eq 2.24).",
    Relief(relief::Relief) = "A relief valve (on the switched volume, or the rig's load relief valve).",
    AccumulatorInlet(accumulator::Inlet) = "The orifice from the switched volume into an accumulator (Eq 2.3).",
    PumpLeakage(pump_leakage::PumpLeakage) = "The pump's laminar leakage to tank (a rig option).",
}

/// What the hot loop reads of a restriction without dispatching on its type: its ports and its
/// ledger lines (the same values as [`Law::ports`], [`Law::line`], [`Law::delivers`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Meta {
    /// Its first port (flow leaves it).
    pub from: Port,
    /// Its second port (flow enters it).
    pub to: Port,
    /// Its throttling line (the pump's: the ledger's input).
    pub line: Line,
    /// The line of the load flow it carries, if any ([`Law::delivers`]).
    pub delivers: Option<Line>,
}

/// The lengths of a [`System`]'s lists as a hot loop reads them: [`AnyShape`] reads the
/// system's counts, [`ThesisShape`] states them as constants, so that the thesis solver's step loop
/// can be compiled once per circuit shape (no loop bounds to load, fixed trip counts) while
/// still looping over the same lists in the same order (the same operations, the same bits).
pub trait Shape: Copy {
    /// How many restrictions.
    fn restrictions(self, sys: &System) -> usize;
    /// How many nodes.
    fn nodes(self, sys: &System) -> usize;
    /// How many bodies.
    fn bodies(self, sys: &System) -> usize;
    /// The slot of body `i`'s position ([`System::body_slot`]).
    #[inline(always)]
    fn body_slot(self, sys: &System, i: usize) -> usize {
        SPOOL + 1 + self.nodes(sys) + 2 * i
    }
    /// Number of state components ([`System::len`]).
    #[inline(always)]
    fn len(self, sys: &System) -> usize {
        1 + self.nodes(sys) + 2 * self.bodies(sys)
    }
    /// Restriction `i`'s ports and lines ([`System::meta`]; constants where the shape states
    /// them, so the sums over ports and lines stay in registers).
    #[inline(always)]
    fn meta(self, sys: &System, i: usize) -> Meta {
        sys.meta[i]
    }
    /// How body `i` displaces volume ([`Body::displaces`]; its nodes constant where the shape
    /// states them).
    #[inline(always)]
    fn displaces(self, sys: &System, i: usize) -> Option<Displacement> {
        sys.bodies[i].displaces
    }
    /// Visit each restriction in list order (through the enum, unless the shape knows the kinds).
    #[inline(always)]
    fn each_restriction<V: RestrictionVisitor>(self, sys: &System, v: &mut V) {
        for (i, r) in sys.restrictions[..self.restrictions(sys)].iter().enumerate() {
            v.visit(i, r);
        }
    }
}

/// Any system: the counts it holds.
#[derive(Clone, Copy, Debug, Default)]
pub struct AnyShape;

impl Shape for AnyShape {
    #[inline(always)]
    fn restrictions(self, sys: &System) -> usize {
        sys.n_restrictions
    }
    #[inline(always)]
    fn nodes(self, sys: &System) -> usize {
        sys.n_nodes
    }
    #[inline(always)]
    fn bodies(self, sys: &System) -> usize {
        sys.n_bodies
    }
}

/// The thesis circuit's shape, and the shapes that add one component to it: 2 nodes, the
/// locking piston and the two discs, and 8 restrictions of known kinds, in order the pump, the
/// valve's load path and tank port, then the soft switch's tank check valve, front gap, load
/// check valve, lock port and back gap (`presets/baseline.toml`, and the locked, no-switch and
/// check-valve circuits, without rig options); with `PASSIVE`, the passive piston as a fourth
/// body (the passive and dual circuits); with `RELIEF`, the relief valve on the switched volume
/// as a ninth restriction (the relief circuit; no circuit has both, and the hot loops are not
/// compiled for that). The hot loops are compiled for each with constant
/// counts, and its restrictions are visited as their own types (direct calls, no jump on the
/// enum's tag) with their ports, lines and displaced nodes as constants (the crate-internal
/// `with_shape!`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Thesis<const PASSIVE: bool, const RELIEF: bool>;

/// The thesis circuit's own shape ([`Thesis`] without the passive piston or the relief valve).
pub type ThesisShape = Thesis<false, false>;

/// The shape a system was found to have as its components were added ([`System::shape`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnownShape {
    /// [`Thesis<false, false>`].
    Thesis,
    /// [`Thesis<true, false>`].
    Passive,
    /// [`Thesis<false, true>`].
    Relief,
    /// None of them: the hot loops read the system's lists ([`AnyShape`]).
    Other,
}

impl KnownShape {
    /// The shape of `sys`.
    fn of(sys: &System) -> Self {
        if Thesis::<false, false>::has(sys) {
            KnownShape::Thesis
        } else if Thesis::<true, false>::has(sys) {
            KnownShape::Passive
        } else if Thesis::<false, true>::has(sys) {
            KnownShape::Relief
        } else {
            KnownShape::Other
        }
    }
}

/// Lists the thesis shape's restriction kinds once, for [`Thesis`]'s check and for its unrolled
/// visit.
macro_rules! thesis_kinds {
    ($($ty:ty),* $(,)?) => {
        impl<const PASSIVE: bool, const RELIEF: bool> Thesis<PASSIVE, RELIEF> {
            /// How many restrictions the thesis circuit has (one per kind listed).
            const KINDS: usize = [$(stringify!($ty)),*].len();
            /// How many restrictions this shape has.
            const RESTRICTIONS: usize = Self::KINDS + RELIEF as usize;
            /// How many bodies this shape has.
            const BODIES: usize = 3 + PASSIVE as usize;

            /// Whether `sys` has this shape: its counts, its restrictions' kinds, ports and
            /// lines, and the nodes its bodies displace.
            fn has(sys: &System) -> bool {
                let rs = &sys.restrictions;
                let mut kinds = sys.n_restrictions == Self::RESTRICTIONS && sys.n_nodes == 2 && sys.n_bodies == Self::BODIES;
                let mut i = 0;
                $(
                    kinds = kinds && <$ty as Variant>::of(&rs[i]).is_some();
                    i += 1;
                )*
                kinds = kinds && (!RELIEF || <relief::Relief as Variant>::of(&rs[i]).is_some());
                kinds
                    && (0..Self::RESTRICTIONS).all(|i| sys.meta[i] == Self::META[i])
                    && (0..Self::BODIES).all(|i| sys.bodies[i].displaces.map(|x| (x.grows, x.shrinks)) == Self::DISPLACES[i])
            }

            /// Visit the restrictions, each as its own type (unrolled).
            #[inline(always)]
            fn visit_each<V: RestrictionVisitor>(sys: &System, v: &mut V) {
                let rs = &sys.restrictions[..Self::RESTRICTIONS];
                let mut i = 0;
                $(
                    visit_as::<$ty, V>(v, rs, i, Self::META[i]);
                    i += 1;
                )*
                if RELIEF {
                    visit_as::<relief::Relief, V>(v, rs, i, Self::META[i]);
                }
            }
        }
    };
}

thesis_kinds!(
    pump::Pump,
    load_path::LoadPath,
    tank_port::TankPort,
    check_valve::CheckValve,
    leakage::FrontGap,
    check_valve::CheckValve,
    lock_port::LockPort,
    leakage::BackGap,
);

/// The thesis shape's switched volume and back volume.
const SWITCHED: Port = Port::node(0);
const BACK: Port = Port::node(1);

impl<const PASSIVE: bool, const RELIEF: bool> Thesis<PASSIVE, RELIEF> {
    /// The restriction ports and lines, in list order (as the components declare them:
    /// [`Law::ports`], [`Law::line`], [`Law::delivers`]): the thesis circuit's, then the relief
    /// valve's.
    const META: [Meta; 9] = [
        Meta { from: Port::TANK, to: SWITCHED, line: Line::Pump, delivers: None },
        Meta { from: SWITCHED, to: Port::LOAD, line: Line::ValveLoadPath, delivers: Some(Line::Load) },
        Meta { from: SWITCHED, to: Port::TANK, line: Line::ValveTankPort, delivers: None },
        Meta { from: Port::TANK, to: BACK, line: Line::BackCheckValves, delivers: None },
        Meta { from: SWITCHED, to: BACK, line: Line::PistonLeakage, delivers: None },
        Meta { from: BACK, to: Port::LOAD, line: Line::BackCheckValves, delivers: Some(Line::LoadViaBackCv) },
        Meta { from: BACK, to: Port::TANK, line: Line::LockPort, delivers: None },
        Meta { from: BACK, to: Port::TANK, line: Line::PistonLeakage, delivers: None },
        Meta { from: SWITCHED, to: Port::TANK, line: Line::ReliefValve, delivers: None },
    ];

    /// The nodes the bodies displace (grows, shrinks): the locking piston's front faces the
    /// switched volume and its rear the back volume; the discs displace nothing; the passive
    /// piston's front faces the switched volume, its rear the tank.
    const DISPLACES: [Option<(usize, Option<usize>)>; 4] = [Some((0, Some(1))), None, None, Some((0, None))];
}

impl<const PASSIVE: bool, const RELIEF: bool> Shape for Thesis<PASSIVE, RELIEF> {
    #[inline(always)]
    fn meta(self, _: &System, i: usize) -> Meta {
        Self::META[i]
    }
    #[inline(always)]
    fn displaces(self, sys: &System, i: usize) -> Option<Displacement> {
        match (Self::DISPLACES[i], sys.bodies[i].displaces) {
            (Some((grows, shrinks)), Some(d)) => Some(Displacement { area: d.area, grows, shrinks }),
            _ => None,
        }
    }
    #[inline(always)]
    fn restrictions(self, _: &System) -> usize {
        Self::RESTRICTIONS
    }
    #[inline(always)]
    fn nodes(self, _: &System) -> usize {
        2
    }
    #[inline(always)]
    fn bodies(self, _: &System) -> usize {
        Self::BODIES
    }
    #[inline(always)]
    fn each_restriction<V: RestrictionVisitor>(self, sys: &System, v: &mut V) {
        Self::visit_each(sys, v)
    }
}

/// Run `$body` with `$s` bound to the shape of `$sys`: a [`Thesis`] shape when the system has
/// one (loops over its lists get constant trip counts and direct calls), [`AnyShape`] otherwise.
/// All run the same code over the same lists, so the results are the same bits; the one place
/// the hot loops choose their shape.
macro_rules! with_shape {
    ($sys:expr, $s:ident => $body:expr) => {
        match $sys.shape() {
            $crate::components::KnownShape::Thesis => {
                let $s = $crate::components::Thesis::<false, false>;
                $body
            }
            $crate::components::KnownShape::Passive => {
                let $s = $crate::components::Thesis::<true, false>;
                $body
            }
            $crate::components::KnownShape::Relief => {
                let $s = $crate::components::Thesis::<false, true>;
                $body
            }
            $crate::components::KnownShape::Other => {
                let $s = $crate::components::AnyShape;
                $body
            }
        }
    };
}
pub(crate) use with_shape;

/// What a circuit is made of: nodes, bodies and restrictions, each list in the order the
/// layout and every sum follow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct System {
    /// The nodes; node 0 is the switched volume, the node the pump and valve connect.
    pub nodes: [Volume; MAX_NODES],
    /// How many of `nodes` the circuit has.
    pub n_nodes: usize,
    /// The bodies (free or held; an absent body is not in the list).
    pub bodies: [Body; MAX_BODIES],
    /// How many of `bodies` the circuit has.
    pub n_bodies: usize,
    /// The restrictions.
    pub restrictions: [Restriction; MAX_RESTRICTIONS],
    /// How many of `restrictions` the circuit has.
    pub n_restrictions: usize,
    /// Each restriction's ports and lines.
    pub meta: [Meta; MAX_RESTRICTIONS],
    /// The shape the system has, found as each component is added (the hot loops ask on every
    /// call).
    shape: KnownShape,
}

impl System {
    /// An empty system (add components with [`System::add_node`] and the like).
    pub const fn empty() -> Self {
        System {
            nodes: [Volume::PLACEHOLDER; MAX_NODES],
            n_nodes: 0,
            bodies: [Body::PLACEHOLDER; MAX_BODIES],
            n_bodies: 0,
            restrictions: [Restriction::Pump(pump::Pump { to: Port::TANK, flow: 0.0 }); MAX_RESTRICTIONS],
            n_restrictions: 0,
            meta: [Meta { from: Port::TANK, to: Port::TANK, line: Line::Pump, delivers: None }; MAX_RESTRICTIONS],
            shape: KnownShape::Other,
        }
    }

    /// The shape the system has (as found when its last component was added: lists edited
    /// afterwards keep it, and a known shape's hot loops then use its constant ports and lines;
    /// build a system with the `add` methods, as every circuit does).
    #[inline(always)]
    pub fn shape(&self) -> KnownShape {
        self.shape
    }

    /// Add a node; its port.
    pub fn add_node(&mut self, v: Volume) -> Port {
        assert!(self.n_nodes < MAX_NODES, "a circuit has at most {MAX_NODES} nodes");
        assert!(self.n_bodies == 0, "nodes are added before bodies (the layout puts them first)");
        self.nodes[self.n_nodes] = v;
        self.n_nodes += 1;
        self.shape = KnownShape::of(self);
        Port::node(self.n_nodes - 1)
    }

    /// Add a body; the slot of its position (its velocity is the next slot). Bodies are added
    /// after every node, so the layout is the nodes' pressures then the bodies.
    pub fn add_body(&mut self, b: Body) -> usize {
        assert!(self.n_bodies < MAX_BODIES, "a circuit has at most {MAX_BODIES} bodies");
        self.bodies[self.n_bodies] = b;
        self.n_bodies += 1;
        self.shape = KnownShape::of(self);
        self.body_slot(self.n_bodies - 1)
    }

    /// Add a restriction.
    pub fn add(&mut self, r: Restriction) {
        assert!(self.n_restrictions < MAX_RESTRICTIONS, "a circuit has at most {MAX_RESTRICTIONS} restrictions");
        self.restrictions[self.n_restrictions] = r;
        let (from, to) = r.ports();
        self.meta[self.n_restrictions] = Meta { from, to, line: r.line(), delivers: r.delivers() };
        self.n_restrictions += 1;
        self.shape = KnownShape::of(self);
    }

    /// The position slot of body `i` (velocity: the next slot).
    #[inline(always)]
    pub fn body_slot(&self, i: usize) -> usize {
        SPOOL + 1 + self.n_nodes + 2 * i
    }

    /// The nodes.
    #[inline(always)]
    pub fn nodes(&self) -> &[Volume] {
        &self.nodes[..self.n_nodes]
    }

    /// The bodies.
    #[inline(always)]
    pub fn bodies(&self) -> &[Body] {
        &self.bodies[..self.n_bodies]
    }

    /// The restrictions.
    #[inline(always)]
    pub fn restrictions(&self) -> &[Restriction] {
        &self.restrictions[..self.n_restrictions]
    }

    /// The restrictions' ports and lines, in list order.
    #[inline(always)]
    pub fn meta(&self) -> &[Meta] {
        &self.meta[..self.n_restrictions]
    }

    /// Number of state components: the spool, the nodes' pressures, the bodies' positions and
    /// velocities.
    #[inline(always)]
    pub fn len(&self) -> usize {
        1 + self.n_nodes + 2 * self.n_bodies
    }

    /// Whether the system has no node (never, for a built circuit).
    pub fn is_empty(&self) -> bool {
        self.n_nodes == 0
    }

    /// The bodies with their position slots.
    #[inline(always)]
    pub fn bodies_with_slots(&self) -> impl Iterator<Item = (usize, &Body)> {
        self.bodies().iter().enumerate().map(|(i, b)| (self.body_slot(i), b))
    }

    /// The body whose position slot is `slot`, with its index.
    pub fn body_at(&self, slot: usize) -> Option<(usize, &Body)> {
        self.bodies_with_slots().enumerate().find(|(_, (ix, _))| *ix == slot).map(|(i, (_, b))| (i, b))
    }

    /// The edge of a restriction that body slot `slot` moves (the lock port's unlock point).
    pub fn edge_of(&self, slot: usize) -> Option<f64> {
        self.restrictions().iter().find_map(|r| r.edge().filter(|(s, _)| *s == slot).map(|(_, x)| x))
    }
}
