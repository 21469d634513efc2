//! User-facing parameters (SI) of the circuit, and the rows that name, scale and bound them.
//!
//! Every numeric parameter has a [`ParamSpec`]: its preset key (thesis units in the name, e.g.
//! `load_pressure_mpa`), the factor to SI, the allowed range in the key's units, and its source.
//! Each component declares its own rows in its file; this module, the operating point's, the
//! numerics' and the run settings'. [`crate::keys`] puts them end to end in the one table
//! ([`crate::keys::PARAM_SPECS`]) that preset loading, `--set`, validation, sweeps and the web
//! sliders all read.

use crate::error::Error;

/// Parameters of one check valve disc (Eqs 2.7, 2.17-2.18, 2.29-2.35), SI.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CheckValveParams {
    /// Effective disc diameter d_ch for the open area pi*d*x, m (Table 2.1).
    pub diameter: f64,
    /// Disc face area A_d, m^2 (Table 2.4).
    pub face_area: f64,
    /// Disc surface area exposed to the body A_surf, m^2 (Table 2.4).
    pub surface_area: f64,
    /// Disc mass, kg (Table 2.4).
    pub mass: f64,
    /// Disc/body clearance for viscous friction, m (Table 2.4).
    pub clearance: f64,
    /// Cracking pressure, Pa (Tables 2.3, 2.4).
    pub crack_pressure: f64,
    /// Spring rate, N/m (Table 2.4).
    pub spring_rate: f64,
    /// Maximum disc lift, m (Table 2.4).
    pub max_lift: f64,
}

/// Parameters of the passive soft switch chamber ([`crate::components::passive`]), SI.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PassiveParams {
    /// Piston diameter, m.
    pub diameter: f64,
    /// Piston mass, kg.
    pub mass: f64,
    /// Spring pressure: the switched-over-tank pressure at which the piston leaves its seat,
    /// F_pre / A, Pa.
    pub spring_pressure: f64,
    /// Spring rate, N/m.
    pub spring_rate: f64,
    /// Stroke to the stop, m.
    pub stroke: f64,
    /// Viscous friction coefficient c (force = c v), N s/m.
    pub friction: f64,
}

impl PassiveParams {
    /// Piston face area pi d^2 / 4, m^2.
    pub fn area(&self) -> f64 {
        0.25 * core::f64::consts::PI * self.diameter * self.diameter
    }
}

/// Parameters of the relief valve on the switched volume ([`crate::components::relief`]), SI.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReliefParams {
    /// Cracking pressure, switched over tank, Pa.
    pub crack_pressure: f64,
    /// Pressure-flow gain past cracking, m^3/(s Pa).
    pub gain: f64,
}

/// What a second locking soft switch (circuit `twin`) sizes on its own, SI; the rest of it (bore,
/// mass, lands, groove, sleeve hole count, internal port, check valves) is the first switch's
/// part, and its back volume has the first's entrained air.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SwitchParams {
    /// Spring preload F_s, N.
    pub preload: f64,
    /// Spring rate k_s, N/m.
    pub spring_rate: f64,
    /// Piston/sleeve radial clearance c_p, m.
    pub piston_gap: f64,
    /// Sleeve shim x_s, m.
    pub sleeve_shim: f64,
    /// Travel to the sleeve hole edge without shim l_pre,r, m.
    pub lock_open_travel: f64,
    /// Maximum piston displacement x_p,max, m.
    pub max_displacement: f64,
    /// Dead volume behind the piston V_dead, m^3.
    pub dead_volume: f64,
    /// Diameter of the sleeve tank-port holes, m.
    pub sleeve_hole_diameter: f64,
}

impl SwitchParams {
    /// The parameters of the first switch with this switch's own sizing: what builds it.
    pub fn over(&self, first: &Params) -> Params {
        Params {
            preload: self.preload,
            spring_rate: self.spring_rate,
            piston_gap: self.piston_gap,
            sleeve_shim: self.sleeve_shim,
            lock_open_travel: self.lock_open_travel,
            max_displacement: self.max_displacement,
            dead_volume: self.dead_volume,
            sleeve_hole_diameter: self.sleeve_hole_diameter,
            ..*first
        }
    }
}

/// Default second switch: the design model's first switch (Tables 2.2-2.4), so a `twin` preset
/// that sets no `switch2_*` key carries two design-model switches. Presets size it themselves
/// (presets/twin.toml).
pub const DEFAULT_SWITCH2: SwitchParams = SwitchParams {
    preload: 22.2,
    spring_rate: 5.0e3,
    piston_gap: 12.7e-6,
    sleeve_shim: 0.0,
    lock_open_travel: 2.54e-3,
    max_displacement: 12.7e-3,
    dead_volume: 1.87e-6,
    sleeve_hole_diameter: 5.08e-3,
};

#[cfg(feature = "serde")]
fn default_switch2() -> SwitchParams {
    DEFAULT_SWITCH2
}

/// Parameters of the gas-charged accumulator on the switched volume
/// ([`crate::components::accumulator`]), SI.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccumulatorParams {
    /// Gas precharge pressure P0 over atmospheric (as a charging gauge reads it), Pa.
    pub precharge: f64,
    /// Gas volume at the precharge V0, m^3.
    pub volume: f64,
    /// Polytropic exponent n of the gas.
    pub exponent: f64,
    /// Geometric area of the inlet from the switched volume (times the generic Cd), m^2.
    pub inlet_area: f64,
    /// Oil volume of the accumulator's port, between the inlet and the diaphragm: the node's
    /// compliance below the precharge, m^3.
    pub port_volume: f64,
}

/// Optional rig physics the thesis model leaves out (issue 24, docs/model.md "Rig options"), SI.
/// Every field 0 (the default) is off, and so is the instrument model unless `instrument.enabled`:
/// the model is then exactly the thesis', bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RigParams {
    /// Oil volume of the hoses and fittings on the switched volume, added to V_switch, m^3.
    pub hose_volume: f64,
    /// Effective bulk modulus of the hose walls, Pa (their compliance V_hose / beta_wall adds to
    /// the oil's); 0: rigid walls.
    pub hose_wall_modulus: f64,
    /// Oil volume of the pump's outlet (valve plate kidneys, outlet passage), added to V_switch,
    /// m^3.
    pub pump_outlet_volume: f64,
    /// Laminar leakage coefficient of the pump, from its outlet to tank (case drain), m^3/(s Pa);
    /// 0: no leakage.
    pub pump_leakage: f64,
    /// Flow (Bernoulli) force coefficient K_f = 2 cos(theta) of both check-valve discs behind
    /// the piston, dimensionless: the jet force K_f Cd A(x) (dP - P_crack) closes each disc
    /// ([`crate::components::body::FlowForce`]); 0: no flow force.
    #[cfg_attr(feature = "serde", serde(default))]
    pub check_valve_flow_force: f64,
    /// Flow (Bernoulli) force coefficient K_f = 2 cos(theta) of the 3-way valve's ports,
    /// dimensionless: with K_f > 0 the spool is driven, not prescribed ([`crate::valve::SpoolDrive`],
    /// docs/model.md "Driven spool and spool flow forces"); 0: the prescribed spool of Eq 4.3.
    #[cfg_attr(feature = "serde", serde(default))]
    pub spool_flow_force: f64,
    /// Drive force of the driven spool toward tank (the solenoid), N.
    #[cfg_attr(feature = "serde", serde(default = "default_spool_drive_force"))]
    pub spool_drive_force_tank: f64,
    /// Drive force of the driven spool toward load (the return spring), N.
    #[cfg_attr(feature = "serde", serde(default = "default_spool_drive_force"))]
    pub spool_drive_force_load: f64,
    /// The rig's instruments ([`crate::instrument`]): a post-processor of each period's signals
    /// that adds the as-measured figures to the report; off by default.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "InstrumentParams::is_default"))]
    pub instrument: InstrumentParams,
    /// The rig's load line ([`crate::components::load_line`]): a node with the load-line
    /// accumulator's gas, drained by the load relief valve; off by default (the load is then
    /// the thesis' fixed-pressure port).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "LoadLineParams::is_default"))]
    pub load_line: LoadLineParams,
}

/// The rig's load line (thesis section 3.3.1, Fig 3.13; docs/model.md "Rig load line"), SI: the
/// line oil and the 1.0 L diaphragm accumulator (F) after the check valve (E), drained through
/// the gear meter (R) by the proportional relief valve (G) that makes the load.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LoadLineParams {
    /// Whether the load is the load line (a node) instead of the fixed-pressure port.
    pub enabled: bool,
    /// Oil volume of the line from the valve's load port to the relief valve, m^3.
    pub volume: f64,
    /// Gas precharge of the load-line accumulator over atmospheric, Pa.
    pub precharge: f64,
    /// Gas volume of the accumulator at its precharge, m^3 (0: no gas, the line's oil alone).
    pub gas_volume: f64,
    /// Polytropic exponent n of the gas.
    pub exponent: f64,
    /// Pressure-flow gain K of the load relief valve past its cracking pressure (the case's load
    /// pressure), m^3/(s Pa).
    pub relief_gain: f64,
}

/// Default load line, off: Fig 3.13 / Table 3.2's accumulator (1.0 L at 4.27 MPa); the rest our
/// choice (docs/model.md "Rig load line"): 100 cm^3 of line oil (about 1.3 m of 10 mm bore hose
/// from the valve manifold through the check valve and the gear meter to the relief valve; the
/// thesis gives no length, and next to the gas its compliance is 0.1 %), adiabatic gas (n = 1.4,
/// as `accumulator_exponent`: the pulses last milliseconds), and a relief gain of 50 L/min/MPa
/// (Table 3.2 gives the rig's proportional relief valve, 8 L/min and 12 MPa, but no
/// characteristic; a proportional relief's small override: the 3.8 L/min pump flow 0.08 MPa past
/// its setting).
pub const DEFAULT_LOAD_LINE: LoadLineParams = LoadLineParams {
    enabled: false,
    volume: 100e-6,
    precharge: 4.27e6,
    gas_volume: 1.0e-3,
    exponent: 1.4,
    relief_gain: 50.0e-3 / 60.0 / 1e6,
};

impl Default for LoadLineParams {
    fn default() -> Self {
        DEFAULT_LOAD_LINE
    }
}

impl LoadLineParams {
    /// Whether every value is its default (then the JSON of the parameters leaves the table out).
    pub fn is_default(&self) -> bool {
        *self == DEFAULT_LOAD_LINE
    }
}

/// Parameters of the instrument model ([`crate::instrument`]), SI (preset keys in docs/model.md).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct InstrumentParams {
    /// Whether the report carries the as-measured figures ([`crate::instrument::AsMeasured`]).
    pub enabled: bool,
    /// Acquisition rate f_s, Hz (thesis Appendix, the DAQ code: 10 kHz).
    pub sample_rate: f64,
    /// Bandwidth f_c of the pressure transducers (first-order lag), Hz.
    pub transducer_bandwidth: f64,
    /// Resolution of a pressure reading (quantisation step), Pa; 0: none.
    pub transducer_resolution: f64,
    /// Calibration gain error of the switched-volume transducer (N), fraction (0.01 reads 1 % high).
    pub switch_transducer_gain_error: f64,
    /// Calibration gain error of the load transducer (P), fraction.
    pub load_transducer_gain_error: f64,
    /// Time constant of the gear meter's response (its gears' inertia), s; 0: none.
    pub gear_meter_time_constant: f64,
    /// Flow below which the gear meter reads 0, m^3/s.
    pub gear_meter_min_flow: f64,
    /// Time constant of the Coriolis meter's response (its damping), s; 0: none.
    pub coriolis_time_constant: f64,
}

/// Default instruments, off (docs/model.md gives each value's source): 10 kHz sampling (the
/// thesis' DAQ code); the rest our choice, the thesis giving no figure: transducers of 1 kHz
/// bandwidth read to 10 kPa with no gain error, a gear meter of 10 ms time constant blind below
/// 1 % of its 7.57 L/min range (Table 3.2), a Coriolis meter damped at 100 ms.
pub const DEFAULT_INSTRUMENT: InstrumentParams = InstrumentParams {
    enabled: false,
    sample_rate: 10e3,
    transducer_bandwidth: 1e3,
    transducer_resolution: 10e3,
    switch_transducer_gain_error: 0.0,
    load_transducer_gain_error: 0.0,
    gear_meter_time_constant: 10e-3,
    gear_meter_min_flow: 0.0757e-3 / 60.0,
    coriolis_time_constant: 100e-3,
};

impl Default for InstrumentParams {
    fn default() -> Self {
        DEFAULT_INSTRUMENT
    }
}

impl InstrumentParams {
    /// Whether every value is its default (then the JSON of the parameters leaves the table out).
    pub fn is_default(&self) -> bool {
        *self == DEFAULT_INSTRUMENT
    }
}

/// Default drive force of the driven spool in either direction, N: our choice, the thesis
/// gives none (section 3.3.1 names a solenoid valve that springs to load; section 4.2 gives
/// only its delays and travel times). 50 N is the order of a small direct-acting solenoid's
/// force (tens of N); one value for both directions, since nothing measured separates them.
pub const DEFAULT_SPOOL_DRIVE_FORCE: f64 = 50.0;

#[cfg(feature = "serde")]
fn default_spool_drive_force() -> f64 {
    DEFAULT_SPOOL_DRIVE_FORCE
}

impl Default for RigParams {
    fn default() -> Self {
        RigParams {
            hose_volume: 0.0,
            hose_wall_modulus: 0.0,
            pump_outlet_volume: 0.0,
            pump_leakage: 0.0,
            check_valve_flow_force: 0.0,
            spool_flow_force: 0.0,
            spool_drive_force_tank: DEFAULT_SPOOL_DRIVE_FORCE,
            spool_drive_force_load: DEFAULT_SPOOL_DRIVE_FORCE,
            instrument: InstrumentParams::default(),
            load_line: LoadLineParams::default(),
        }
    }
}

impl RigParams {
    /// Whether every option is off (the thesis model; its JSON then leaves the table out).
    pub fn is_off(&self) -> bool {
        *self == RigParams::default()
    }

    /// The compliance of the hose walls V_hose / beta_wall, m^3/Pa (0 with rigid walls).
    pub fn wall_compliance(&self) -> f64 {
        if self.hose_wall_modulus > 0.0 { self.hose_volume / self.hose_wall_modulus } else { 0.0 }
    }
}

/// Every physical parameter of the circuit model, SI units (Tables 2.1-2.4 and 4.4).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Params {
    /// Switching period T, s (Table 2.1).
    pub period: f64,
    /// Command duty ratio (fraction of the period the load command is on), 0..1 (Table 2.1).
    pub duty: f64,
    /// Axial length of the load port x_l, m (Table 2.1).
    pub load_port_height: f64,
    /// Axial length of the tank port x_t, m (Table 2.1).
    pub tank_port_height: f64,
    /// Overlap between tank and load ports x_tt, m (Table 2.1).
    pub port_overlap: f64,
    /// Central angle theta of the fully open tank port segment, rad (Table 2.1).
    pub tank_port_angle: f64,
    /// Effective base b_l of the rectangular load port, m (Table 2.1).
    pub load_port_base: f64,
    /// Effective radius r_t of the circular tank port, m (Table 2.1).
    pub tank_port_radius: f64,
    /// Full-stroke transition time toward load tt_l, s (Table 2.1).
    pub load_transition: f64,
    /// Full-stroke transition time toward tank tt_t, s (Table 2.1).
    pub tank_transition: f64,
    /// Delay l_d from the load command to spool motion, s (Table 4.4, Eq 4.3).
    pub load_delay: f64,
    /// Delay t_d from the tank command to spool motion, s (Table 4.4, Eq 4.3).
    pub tank_delay: f64,
    /// Lumped Cd*A of the load-line check valve, m^2 (Tables 2.3, 4.4).
    pub load_line_cda: f64,
    /// Cracking pressure of the load-line check valve P_ll, Pa (Tables 2.3, 4.4).
    pub load_line_crack: f64,
    /// Generic discharge coefficient Cd of every orifice (Table 2.3).
    pub discharge_coefficient: f64,
    /// Oil density rho, kg/m^3 (Table 2.3).
    pub density: f64,
    /// Dynamic viscosity mu, Pa s (Tables 2.4, 4.4).
    pub viscosity: f64,
    /// Tangent bulk modulus of air-free oil beta, Pa (Table 2.2).
    pub bulk_modulus: f64,
    /// Ratio of specific heats of air gamma (Table 2.2).
    pub gamma: f64,
    /// Atmospheric pressure P0 (reference of Eq 2.10), Pa absolute (Table 2.2).
    pub atmospheric_pressure: f64,
    /// Entrained air volume fraction in the switched volume R_switch (Tables 2.2, 4.4).
    pub air_switch: f64,
    /// Entrained air volume fraction behind the piston R_back (Tables 2.2, 4.4).
    pub air_back: f64,
    /// Load pressure P_load (held by the accumulator), Pa absolute (Tables 2.3, 4.4).
    pub load_pressure: f64,
    /// Tank (return line) pressure P_tank, Pa absolute (Tables 2.3, 4.4).
    pub tank_pressure: f64,
    /// Pump flow Q_pump, m^3/s (Table 2.2).
    pub pump_flow: f64,
    /// Switched volume V_switch (pump to valve and piston face), m^3 (Table 2.2).
    pub switch_volume: f64,
    /// Dead volume behind the piston V_dead, m^3 (Table 2.2; printed as cm^2, a volume).
    pub dead_volume: f64,
    /// Piston diameter d_p, m (Table 2.3).
    pub piston_diameter: f64,
    /// Piston face area A_p, m^2 (Table 2.4).
    pub piston_area: f64,
    /// Piston surface area facing the sleeve A_p,surf, m^2 (Table 2.4).
    pub piston_surface: f64,
    /// Piston mass m_p, kg (Table 2.4).
    pub piston_mass: f64,
    /// Piston/sleeve radial clearance c_p, m (Tables 2.3, 2.4, 4.4); leakage uses h_p = c_p/2.
    pub piston_gap: f64,
    /// Spring preload F_s, N (Tables 2.4, 4.1, 4.4).
    pub preload: f64,
    /// Spring rate k_s, N/m (Tables 2.4, 4.4).
    pub spring_rate: f64,
    /// Maximum piston displacement x_p,max, m (Table 2.4).
    pub max_displacement: f64,
    /// Length of the piston land before the groove x_pre,p, m (Table 2.3).
    pub front_land: f64,
    /// Length of the piston land after the groove x_post,p, m (Table 2.3).
    pub rear_land: f64,
    /// Axial width w of the piston groove, m (Table 2.3, printed as "A_lock").
    pub groove_width: f64,
    /// Piston travel l_pre,r to the edge of the sleeve holes with no shim, m (Table 2.3).
    pub lock_open_travel: f64,
    /// Sleeve shim x_s, m (Tables 2.3, 4.4); unlock distance is x_s + l_pre,r.
    pub sleeve_shim: f64,
    /// Diameter of the sleeve tank-port holes d_s,in, m (Tables 2.1, 4.4).
    pub sleeve_hole_diameter: f64,
    /// Number of sleeve tank-port holes n_s,in (Table 2.1).
    pub sleeve_hole_count: u32,
    /// Area of the internal piston port to tank A_t,in, m^2 (section 4.2: six 2.54 mm holes less 45.7 %).
    pub internal_port_area: f64,
    /// Whether the lock flow passes the internal port in series with the lock port (Eq 4.2) or
    /// the lock port alone (Eq 2.19, design model).
    pub lock_port_series: bool,
    /// Check valve from the back volume to the load line (Tables 2.1, 2.4).
    pub load_cv: CheckValveParams,
    /// Check valve from tank into the back volume (Tables 2.1, 2.4).
    pub tank_cv: CheckValveParams,
    /// Floor on every leakage length, m. Our regularisation (model-notes), not the thesis'.
    pub min_leak_length: f64,
    /// Pressure floor (cavitation clamp and bulk-modulus guard), Pa absolute (model-notes).
    pub pressure_floor: f64,
    /// Pressure above which a run is stopped as a numerical blow-up, Pa.
    pub pressure_limit: f64,
    /// Pressure rating of the switched and back volumes' components, Pa gauge: a peak above it
    /// flags the report (Table 3.2: the 3-way valve and the pressure transducers, 20.7 MPa).
    #[cfg_attr(feature = "serde", serde(default = "default_pressure_rating"))]
    pub pressure_rating: f64,
    /// The passive soft switch chamber (circuits `passive` and `dual`).
    #[cfg_attr(feature = "serde", serde(default = "default_passive"))]
    pub passive: PassiveParams,
    /// The relief valve (circuit `relief`).
    #[cfg_attr(feature = "serde", serde(default = "default_relief"))]
    pub relief: ReliefParams,
    /// The second locking soft switch (circuit `twin`).
    #[cfg_attr(feature = "serde", serde(default = "default_switch2"))]
    pub switch2: SwitchParams,
    /// The gas-charged accumulator (circuit `accumulator`).
    #[cfg_attr(feature = "serde", serde(default = "default_accumulator"))]
    pub accumulator: AccumulatorParams,
    /// Optional rig physics: hose compliance, pump outlet volume and leakage (all off by default).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "RigParams::is_off"))]
    pub rig: RigParams,
}

/// Default pressure rating, Pa gauge (Table 3.2: 3-way valve SV08-30 and transducers, 20.7 MPa).
pub const DEFAULT_PRESSURE_RATING: f64 = 20.7e6;

#[cfg(feature = "serde")]
fn default_pressure_rating() -> f64 {
    DEFAULT_PRESSURE_RATING
}

/// Default passive chamber: the locking piston's bore and mass (Tables 2.3, 2.4), so the two
/// soft switches share one part; spring pressure 7.5 MPa (above the design model's 6.89 MPa load,
/// Table 2.3, so the chamber stays seated while the load port is open); 2 MPa more over a 6.35 mm
/// stroke (0.80 cm^3, about 13 ms of the design pump flow: a 12-22 ms valve transition); friction
/// 2.5 N s/m, the locking piston's mu A_surf / c_p (Table 2.4). Our sizing, docs/model.md.
pub const DEFAULT_PASSIVE: PassiveParams = PassiveParams {
    diameter: 12.7e-3,
    mass: 17.0e-3,
    spring_pressure: 7.5e6,
    spring_rate: 2.0e6 * (0.25 * core::f64::consts::PI * 12.7e-3 * 12.7e-3) / 6.35e-3,
    stroke: 6.35e-3,
    friction: 2.5,
};

/// Default relief valve: cracking 2 MPa above the design model's load pressure (6.89 MPa, Table
/// 2.3), gain 4 L/min per MPa (a small direct-acting valve passes the design pump flow of 3.8
/// L/min about 1 MPa past cracking). Our sizing, docs/model.md.
pub const DEFAULT_RELIEF: ReliefParams = ReliefParams { crack_pressure: 8.9e6 - 101e3, gain: 4e-3 / 60.0 / 1e6 };

/// Default accumulator: the rig's (section 3.3.1, Fig 3.13, Table 3.2: a 1.0 L diaphragm
/// accumulator pre-charged to 4.27 MPa), with n = 1.4 (nitrogen compressed adiabatically: a
/// transition spike lasts milliseconds, a litre of gas exchanges heat with its shell over
/// seconds), an inlet of 5 mm^2 (a 2.5 mm bore: the whole baseline pump flow passes it at about
/// 0.3 MPa) and 1 cm^3 of oil in its port. Our sizing beyond Fig 3.13, docs/model.md.
pub const DEFAULT_ACCUMULATOR: AccumulatorParams =
    AccumulatorParams { precharge: 4.27e6, volume: 1.0e-3, exponent: 1.4, inlet_area: 5.0e-6, port_volume: 1.0e-6 };

#[cfg(feature = "serde")]
fn default_accumulator() -> AccumulatorParams {
    DEFAULT_ACCUMULATOR
}

#[cfg(feature = "serde")]
fn default_passive() -> PassiveParams {
    DEFAULT_PASSIVE
}

#[cfg(feature = "serde")]
fn default_relief() -> ReliefParams {
    DEFAULT_RELIEF
}

/// Which variant of the circuit is simulated (preset key `circuit`); what each is made of and
/// how it is built: [`crate::circuit`].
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
    /// Two locking soft switches on the switched volume, each with its own back volume and
    /// check valves; the second sized by the `switch2_*` keys (the optimiser's finding of a
    /// second switch for high flows, docs/optimize.md).
    Twin,
    /// PWM without soft switch, a gas-charged accumulator on the switched volume absorbing the
    /// transition spikes (the rig's accumulator of Fig 3.13, moved from the load line).
    Accumulator,
}

/// Which solver steps the model (preset key `solver`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Solver {
    /// The thesis' explicit Euler at the fixed step `time_step` (section 2.3): exact thesis mode.
    #[default]
    Euler,
    /// The adaptive Rosenbrock solver with events ([`crate::solver::adaptive`]), controlled by
    /// `rtol` and `atol`.
    Adaptive,
}

impl Solver {
    /// Short name used in presets and `--set solver=...`.
    pub fn name(&self) -> &'static str {
        match self {
            Solver::Euler => "euler",
            Solver::Adaptive => "adaptive",
        }
    }

    /// Parse a name given by [`Solver::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "euler" => Some(Solver::Euler),
            "adaptive" => Some(Solver::Adaptive),
            _ => None,
        }
    }
}

/// Settings of a run: solver choice and step or tolerances, and the cyclic-steady-state criterion.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Settings {
    /// Euler time step, s (Table 2.1: 1e-6). Used by [`Solver::Euler`] only.
    pub time_step: f64,
    /// Most periods simulated before giving up on cyclic steady state.
    pub max_periods: u32,
    /// Change in efficiency and flow duty between consecutive periods that counts as steady.
    pub steady_tolerance: f64,
    /// Largest change of any state component over one period, as a fraction of its nominal
    /// scale, that counts as steady ([`crate::steady`]).
    #[cfg_attr(feature = "serde", serde(default = "default_steady_state_tolerance"))]
    pub steady_state_tolerance: f64,
    /// Largest change of stored energy over one period, as a fraction of the pump energy, that
    /// counts as steady ([`crate::steady`]).
    #[cfg_attr(feature = "serde", serde(default = "default_steady_energy_tolerance"))]
    pub steady_energy_tolerance: f64,
    /// Which solver runs the case.
    #[cfg_attr(feature = "serde", serde(default))]
    pub solver: Solver,
    /// Relative tolerance of the adaptive solver's local error test (fraction).
    #[cfg_attr(feature = "serde", serde(default = "default_rtol"))]
    pub rtol: f64,
    /// Absolute tolerance of the adaptive solver, as a fraction of each state component's
    /// nominal scale (pressures: load pressure; positions: their travel; velocities: travel per
    /// millisecond), so one dimensionless number serves every component.
    #[cfg_attr(feature = "serde", serde(default = "default_atol"))]
    pub atol: f64,
}

/// Default state tolerance of the steady-state test (docs/simulate.md: what it costs in periods).
pub const DEFAULT_STEADY_STATE_TOLERANCE: f64 = 1e-4;
/// Default stored-energy tolerance of the steady-state test (docs/simulate.md).
pub const DEFAULT_STEADY_ENERGY_TOLERANCE: f64 = 1e-3;

#[cfg(feature = "serde")]
fn default_steady_state_tolerance() -> f64 {
    DEFAULT_STEADY_STATE_TOLERANCE
}

#[cfg(feature = "serde")]
fn default_steady_energy_tolerance() -> f64 {
    DEFAULT_STEADY_ENERGY_TOLERANCE
}

/// Default relative tolerance of the adaptive solver (meets the accuracy bar on every preset and
/// Fig 4.13 point, docs/solver.md).
pub const DEFAULT_RTOL: f64 = 3e-5;
/// Default absolute tolerance of the adaptive solver (fraction of nominal scales).
pub const DEFAULT_ATOL: f64 = 3e-6;

#[cfg(feature = "serde")]
fn default_rtol() -> f64 {
    DEFAULT_RTOL
}

#[cfg(feature = "serde")]
fn default_atol() -> f64 {
    DEFAULT_ATOL
}

impl Settings {
    /// The fast setting for sweeps and the browser explorer: the adaptive solver at its default
    /// tolerances (checked against converged Euler on every preset, docs/solver.md). Golden
    /// traces and exact thesis mode stay on [`Settings::default`] (Euler, 1e-6 s).
    pub fn fast() -> Self {
        Settings { solver: Solver::Adaptive, ..Settings::default() }
    }
}

/// A complete simulation case: parameters, circuit variant and run settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Case {
    /// Physical parameters.
    pub params: Params,
    /// Circuit variant.
    pub circuit: Circuit,
    /// Run settings.
    pub settings: Settings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            time_step: 1e-6,
            max_periods: 60,
            steady_tolerance: 1e-4,
            steady_state_tolerance: DEFAULT_STEADY_STATE_TOLERANCE,
            steady_energy_tolerance: DEFAULT_STEADY_ENERGY_TOLERANCE,
            solver: Solver::Euler,
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
        }
    }
}

impl Default for Case {
    fn default() -> Self {
        Case { params: Params::design(), circuit: Circuit::SoftSwitch, settings: Settings::default() }
    }
}

impl Params {
    /// The design model: Tables 2.1-2.4 with Table 4.4's "Design Model" column.
    pub fn design() -> Self {
        const MM: f64 = 1e-3;
        const UM: f64 = 1e-6;
        const MM2: f64 = 1e-6;
        Params {
            period: 0.15,
            duty: 0.6,
            load_port_height: 660.0 * UM,
            tank_port_height: 787.0 * UM,
            port_overlap: 127.0 * UM,
            tank_port_angle: 2.36,
            load_port_base: 16.0 * MM,
            tank_port_radius: 3.47 * MM,
            load_transition: 12e-3,
            tank_transition: 22e-3,
            load_delay: 0.0,
            tank_delay: 0.0,
            load_line_cda: 7.375 * MM2,
            load_line_crack: 103e3,
            discharge_coefficient: 0.6,
            density: 876.0,
            viscosity: 0.0404,
            bulk_modulus: 1.9e9,
            gamma: 1.4,
            atmospheric_pressure: 101e3,
            air_switch: 0.02,
            air_back: 0.02,
            load_pressure: 6.89e6,
            tank_pressure: 101e3,
            pump_flow: 3.786e-3 / 60.0,
            switch_volume: 30e-6,
            dead_volume: 1.87e-6,
            piston_diameter: 12.7 * MM,
            piston_area: 127.0 * MM2,
            piston_surface: 790.0 * MM2,
            piston_mass: 17.0e-3,
            piston_gap: 12.7 * UM,
            preload: 22.2,
            spring_rate: 5.0e3,
            max_displacement: 12.7 * MM,
            front_land: 7.62 * MM,
            rear_land: 15.2 * MM,
            groove_width: 5.08 * MM,
            lock_open_travel: 2.54 * MM,
            sleeve_shim: 0.0,
            sleeve_hole_diameter: 5.08 * MM,
            sleeve_hole_count: 6,
            internal_port_area: 16.5 * MM2,
            lock_port_series: false,
            load_cv: CheckValveParams {
                diameter: 3.09 * MM,
                face_area: 26.1 * MM2,
                surface_area: 13.8 * MM2,
                mass: 155e-6,
                clearance: 1.44 * MM,
                crack_pressure: 103e3,
                spring_rate: 225.0,
                max_lift: 1.02 * MM,
            },
            tank_cv: CheckValveParams {
                diameter: 5.47 * MM,
                face_area: 48.7 * MM2,
                surface_area: 32.7 * MM2,
                mass: 502e-6,
                clearance: 1.71 * MM,
                crack_pressure: 20.7e3,
                spring_rate: 170.0,
                max_lift: 1.52 * MM,
            },
            min_leak_length: 10.0 * UM,
            pressure_floor: 1e3,
            pressure_limit: 1e9,
            pressure_rating: DEFAULT_PRESSURE_RATING,
            passive: DEFAULT_PASSIVE,
            relief: DEFAULT_RELIEF,
            switch2: DEFAULT_SWITCH2,
            accumulator: DEFAULT_ACCUMULATOR,
            rig: RigParams::default(),
        }
    }

    /// Full spool stroke x_max = x_t + x_l + x_tt (Eq 2.1).
    pub fn spool_stroke(&self) -> f64 {
        self.tank_port_height + self.load_port_height + self.port_overlap
    }

    /// Piston travel at which the groove starts to open the sleeve holes, x_unlock = x_s + l_pre,r.
    pub fn unlock_distance(&self) -> f64 {
        self.sleeve_shim + self.lock_open_travel
    }

    /// Travel l_pre,l at which the groove's far edge reaches the holes: l_pre,r + w (model-notes).
    pub fn lock_close_travel(&self) -> f64 {
        self.lock_open_travel + self.groove_width
    }
}

/// Which part of a [`Case`] a parameter belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Operating point: period, duty, pressures, flow.
    Operating,
    /// 3-way valve and load line.
    Valve,
    /// Oil and entrained air.
    Fluid,
    /// Soft switch piston, spring and sleeve.
    Piston,
    /// Check valves behind the piston.
    CheckValve,
    /// The passive soft switch chamber (circuits `passive`, `dual`).
    Passive,
    /// The relief valve (circuit `relief`).
    Relief,
    /// The second locking soft switch (circuit `twin`).
    Switch2,
    /// The gas-charged accumulator (circuit `accumulator`).
    Accumulator,
    /// The instrument model (rig option `instrument`): a post-processor, not the dynamics.
    Instrument,
    /// The rig's load line (rig option `load_line`): every circuit can have it.
    LoadLine,
    /// Numerical regularisation and guards.
    Numerics,
    /// Run settings (solver, step or tolerances, steady-state criterion).
    Run,
}

/// What kind of value a preset key takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Real,
    /// A whole number.
    Integer,
    /// `true` or `false`, and nothing else: a number (0 and 1 included) is refused in a preset,
    /// `--set`, a sweep's `set` and a sweep axis. Stored as 1.0 / 0.0 through `get`/`set`.
    Bool,
}

/// One numeric parameter: its preset key, unit, scale to SI, range and accessors.
#[derive(Clone, Copy)]
pub struct ParamSpec {
    /// Preset key, with the unit in its name (e.g. `load_pressure_mpa`).
    pub key: &'static str,
    /// Unit of the preset key (e.g. "MPa").
    pub unit: &'static str,
    /// Multiply a preset value by this to get SI.
    pub scale: f64,
    /// Smallest allowed value, in the key's unit.
    pub min: f64,
    /// Largest allowed value, in the key's unit.
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub min_exclusive: bool,
    /// Kind of value.
    pub kind: Kind,
    /// Which group it belongs to.
    pub group: Group,
    /// One-line description with the thesis source.
    pub doc: &'static str,
    /// Read the value, SI.
    pub get: fn(&Case) -> f64,
    /// Write the value, SI.
    pub set: fn(&mut Case, f64),
}

impl core::fmt::Debug for ParamSpec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ParamSpec").field("key", &self.key).field("unit", &self.unit).finish()
    }
}

impl ParamSpec {
    /// Check a value in the key's units (as a preset, `--set` or a sweep axis gives it) against
    /// the range. Exact at both ends: `gap_um = 1000` passes `gap_um <= 1000` whatever 1000 um
    /// is in SI.
    pub fn check_value(&self, v: f64) -> Result<(), Error> {
        let above_min = if self.min_exclusive { v > self.min } else { v >= self.min };
        let of_kind = match self.kind {
            Kind::Real => true,
            Kind::Integer => v == libm::round(v),
            Kind::Bool => v == 0.0 || v == 1.0,
        };
        if v.is_finite() && above_min && v <= self.max && of_kind { Ok(()) } else { Err(self.invalid(v)) }
    }

    /// Check an SI value against the range. The bounds are converted to SI by the same product
    /// (`bound * scale`) that converts a preset value, so a value that passed [`Self::check_value`]
    /// at a bound passes here too (rounding is monotone), and a bound is never refused.
    pub fn check(&self, si_value: f64) -> Result<(), Error> {
        let (lo, hi) = (self.min * self.scale, self.max * self.scale);
        let above_min = if self.min_exclusive { si_value > lo } else { si_value >= lo };
        let v = si_value / self.scale;
        let of_kind = match self.kind {
            Kind::Real => true,
            Kind::Integer => v == libm::round(v),
            Kind::Bool => v == 0.0 || v == 1.0,
        };
        if si_value.is_finite() && above_min && si_value <= hi && of_kind { Ok(()) } else { Err(self.invalid(v)) }
    }

    fn invalid(&self, v: f64) -> Error {
        Error::InvalidParam {
            key: self.key,
            value: v,
            min: self.min,
            min_exclusive: self.min_exclusive,
            max: self.max,
            max_exclusive: false,
            unit: if self.kind == Kind::Integer { "(whole number)" } else { self.unit },
        }
    }

    /// The allowed range as text, e.g. `0 < load_pressure_mpa <= 100 MPa`.
    #[cfg(feature = "std")]
    pub fn allowed(&self) -> std::string::String {
        if self.kind == Kind::Bool {
            return std::format!("{} = true or false", self.key);
        }
        let op = if self.min_exclusive { "<" } else { "<=" };
        std::format!("{} {op} {} <= {} {}", self.min, self.key, self.max, self.unit)
    }
}

/// A table of numeric preset keys, one row each: key, unit, scale to SI, range (min, max,
/// whether min is excluded), kind, group, the field it reads and writes, and its description.
/// Each component's file declares its own (`crate::params::param_specs! { /// doc; pub NAME; rows }`),
/// and `PARAM_TABLES` in [`crate::keys`] names it, in the order of the key table.
macro_rules! param_specs {
    ($(#[$meta:meta])* $vis:vis $name:ident;
     $( $key:literal, $unit:literal, $scale:expr, $min:expr, $max:expr, $excl:expr, $kind:ident, $group:ident,
        |$c:ident| $field:expr, $doc:literal; )*) => {
        $(#[$meta])*
        $vis const $name: &[$crate::params::ParamSpec] = &[
            $( $crate::params::ParamSpec {
                key: $key, unit: $unit, scale: $scale, min: $min, max: $max, min_exclusive: $excl,
                kind: $crate::params::Kind::$kind, group: $crate::params::Group::$group, doc: $doc,
                get: |$c: &$crate::params::Case| $crate::params::param_specs!(@get $kind, $field),
                set: |$c: &mut $crate::params::Case, v: f64| $crate::params::param_specs!(@set $kind, $field, v),
            }, )*
        ];
    };
    (@get Real, $field:expr) => { $field };
    (@get Integer, $field:expr) => { $field as f64 };
    (@get Bool, $field:expr) => { if $field { 1.0 } else { 0.0 } };
    (@set Real, $field:expr, $v:ident) => { $field = $v };
    (@set Integer, $field:expr, $v:ident) => { $field = $v as _ };
    (@set Bool, $field:expr, $v:ident) => { $field = $v != 0.0 };
}
pub(crate) use param_specs;

param_specs! {
    /// The operating point: period, duty, load and tank pressures, pump flow (Tables 2.1-2.3).
    pub OPERATING;
    "period_s", "s", 1.0, 0.0, 10.0, true, Real, Operating, |c| c.params.period, "Switching period T (Table 2.1)";
    "duty", "(fraction)", 1.0, 0.0, 1.0, false, Real, Operating, |c| c.params.duty, "Command duty ratio (Table 2.1)";
    "load_pressure_mpa", "MPa", 1e6, 0.0, 100.0, true, Real, Operating, |c| c.params.load_pressure, "Load pressure, absolute (Tables 2.3, 4.4)";
    "tank_pressure_kpa", "kPa", 1e3, 0.0, 10000.0, true, Real, Operating, |c| c.params.tank_pressure, "Tank (return line) pressure, absolute (Tables 2.3, 4.4)";
    "pump_flow_lpm", "L/min", 1e-3 / 60.0, 0.0, 1000.0, true, Real, Operating, |c| c.params.pump_flow, "Pump flow (Table 2.2)";
}

param_specs! {
    /// Numerical guards and the components' pressure rating.
    pub NUMERICS;
    "min_leak_length_um", "um", 1e-6, 0.0, 10000.0, true, Real, Numerics, |c| c.params.min_leak_length, "Floor on leakage lengths (our regularisation, model-notes)";
    "pressure_floor_kpa", "kPa", 1e3, 0.0, 100.0, true, Real, Numerics, |c| c.params.pressure_floor, "Cavitation clamp and bulk-modulus guard, absolute (model-notes)";
    "pressure_limit_mpa", "MPa", 1e6, 1.0, 10000.0, false, Real, Numerics, |c| c.params.pressure_limit, "Pressure that stops a run as a blow-up";
    "pressure_rating_mpa", "MPa", 1e6, 0.0, 1000.0, true, Real, Numerics, |c| c.params.pressure_rating, "Rating of the switched and back volumes' components, gauge; a higher peak flags the report (Table 3.2: 20.7 MPa)";
}

param_specs! {
    /// Run settings: the solvers' steps and tolerances, the steady-state test.
    pub RUN;
    "time_step_s", "s", 1.0, 1e-8, 1e-4, false, Real, Run, |c| c.settings.time_step, "Euler time step (Table 2.1)";
    "max_periods", "(count)", 1.0, 2.0, 1000.0, false, Integer, Run, |c| c.settings.max_periods, "Cap on periods run toward cyclic steady state";
    "steady_tolerance", "(fraction)", 1.0, 1e-9, 0.1, false, Real, Run, |c| c.settings.steady_tolerance, "Period-to-period change in efficiency and flow duty that counts as steady";
    "steady_state_tolerance", "(fraction of scale)", 1.0, 1e-9, 0.1, false, Real, Run, |c| c.settings.steady_state_tolerance, "Change of any state component over one period, fraction of its nominal scale, that counts as steady (our choice, docs/simulate.md)";
    "steady_energy_tolerance", "(fraction)", 1.0, 1e-9, 0.1, false, Real, Run, |c| c.settings.steady_energy_tolerance, "Change of stored energy over one period, fraction of the pump energy, that counts as steady (our choice, docs/simulate.md)";
    "rtol", "(fraction)", 1.0, 1e-8, 1e-3, false, Real, Run, |c| c.settings.rtol, "Relative tolerance of the adaptive solver (solver = \"adaptive\")";
    "atol", "(fraction of scale)", 1.0, 1e-9, 1e-4, false, Real, Run, |c| c.settings.atol, "Absolute tolerance of the adaptive solver, fraction of each component's nominal scale";
}
