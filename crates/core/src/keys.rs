//! The table of every numeric preset key, [`PARAM_SPECS`], and what reads the whole table: key
//! lookup ([`spec`]) and validation ([`Params::validate`], [`Case::validate`]). Preset loading,
//! `--set`, sweeps, the FMU and the web sliders read it.
//!
//! Each component declares its own rows where it is defined (a `param_specs!` table of
//! [`ParamSpec`]s, naming only [`crate::params`]); this module sits above them and puts every
//! table end to end with the operating point's, the numerics' and the run settings'.

use crate::error::Error;
use crate::params::{self, Case, Circuit, Group, ParamSpec, Params, Settings};

/// Every table of numeric preset keys, in the order of [`PARAM_SPECS`]: each component's
/// rows where its file declares them, and each table after every earlier one, so the FMU's
/// value references (its `PARAM_VR_BASE` + index) of the earlier keys stay where importers
/// expect them.
const PARAM_TABLES: &[&[ParamSpec]] = &[
    params::OPERATING,
    crate::valve::PARAMS,
    crate::components::load_path::PARAMS,
    crate::fluid::PARAMS,
    crate::components::volume::PARAMS,
    crate::components::locking_piston::BODY_PARAMS,
    crate::components::leakage::GAP_PARAMS,
    crate::components::locking_piston::SPRING_PARAMS,
    crate::components::leakage::LAND_PARAMS,
    crate::components::lock_port::PARAMS,
    crate::components::check_valve::PARAMS,
    crate::components::passive::PARAMS,
    crate::components::relief::PARAMS,
    params::NUMERICS,
    params::RUN,
    crate::components::locking_piston::SECOND_SWITCH_PARAMS,
    crate::components::accumulator::PARAMS,
    crate::components::volume::HOSE_PARAMS,
    crate::components::pump::PARAMS,
    crate::components::pump_leakage::PARAMS,
    crate::instrument::PARAMS,
    crate::components::check_valve::FLOW_FORCE_PARAMS,
    crate::components::load_line::PARAMS,
    crate::valve::SPOOL_DRIVE_PARAMS,
];

/// How many keys the tables hold.
const PARAM_COUNT: usize = count(PARAM_TABLES);

/// The tables end to end.
static PARAM_ARRAY: [ParamSpec; PARAM_COUNT] = concat(PARAM_TABLES);

/// The table of every numeric preset key: the components' and the run's tables end to end
/// (`PARAM_TABLES`, in that order).
pub static PARAM_SPECS: &[ParamSpec] = &PARAM_ARRAY;

/// The number of rows of `tables`.
const fn count(tables: &[&[ParamSpec]]) -> usize {
    let (mut n, mut i) = (0, 0);
    while i < tables.len() {
        n += tables[i].len();
        i += 1;
    }
    n
}

/// `tables` end to end, in their order (`N` is their [`count`]).
const fn concat<const N: usize>(tables: &[&[ParamSpec]]) -> [ParamSpec; N] {
    let mut out = [tables[0][0]; N];
    let (mut k, mut i) = (0, 0);
    while i < tables.len() {
        let mut j = 0;
        while j < tables[i].len() {
            out[k] = tables[i][j];
            k += 1;
            j += 1;
        }
        i += 1;
    }
    assert!(k == N, "the tables hold another number of keys");
    out
}

/// Find the spec of a preset key.
pub fn spec(key: &str) -> Option<&'static ParamSpec> {
    PARAM_SPECS.iter().find(|s| s.key == key)
}

impl Params {
    /// Check every value against its range, then the relations between values.
    pub fn validate(&self) -> Result<(), Error> {
        let case = Case { params: *self, circuit: Circuit::SoftSwitch, settings: Settings::default() };
        for spec in PARAM_SPECS.iter().filter(|s| s.group != Group::Run) {
            spec.check((spec.get)(&case))?;
        }
        if self.tank_pressure >= self.load_pressure {
            return Err(Error::Inconsistent { what: "tank_pressure_kpa must be below load_pressure_mpa" });
        }
        if self.pressure_floor >= self.tank_pressure {
            return Err(Error::Inconsistent { what: "pressure_floor_kpa must be below tank_pressure_kpa" });
        }
        if self.pressure_limit <= self.load_pressure {
            return Err(Error::Inconsistent { what: "pressure_limit_mpa must be above load_pressure_mpa" });
        }
        Ok(())
    }
}

impl Case {
    /// Validate parameters, settings and the circuit variant together.
    pub fn validate(&self) -> Result<(), Error> {
        self.params.validate()?;
        for spec in PARAM_SPECS.iter().filter(|s| s.group == Group::Run) {
            spec.check((spec.get)(self))?;
        }
        if self.settings.time_step * 100.0 > self.params.period {
            return Err(Error::Inconsistent { what: "time_step_s must be at most 1/100 of period_s" });
        }
        if let Circuit::Locked { displacement } = self.circuit {
            if !(displacement >= 0.0 && displacement < self.params.unlock_distance()) {
                return Err(Error::InvalidParam {
                    key: "locked_displacement_mm",
                    value: displacement * 1e3,
                    min: 0.0,
                    min_exclusive: false,
                    max: self.params.unlock_distance() * 1e3,
                    max_exclusive: true,
                    unit: "mm (the unlock distance)",
                });
            }
        }
        Ok(())
    }
}
