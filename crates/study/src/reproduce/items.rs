//! The compute step of each reproduce item: load the presets, run them, and return the typed
//! results the item's writer turns into files (SI units throughout; the writers convert).

use anyhow::anyhow;
use softswitch_core::Case;
use softswitch_core::metrics::{CycleReport, internal_port_loss};

use super::{Inputs, Run, Used, plain, traced};
use crate::StudyError;

fn one<T>(mut v: Vec<T>) -> Result<T, StudyError> {
    v.pop().ok_or_else(|| anyhow!("no run").into())
}

/// Fig 2.6: the design model at 60 % command duty, traced over two periods.
pub struct Fig26 {
    /// Presets used.
    pub used: Used,
    /// The case run (the design preset at 60 % duty).
    pub case: Case,
    /// The run, traced over its last two periods.
    pub run: Run,
    /// Start time of the first traced period, s.
    pub t0: f64,
    /// Largest geometric load port area over the trace, m^2.
    pub max_area_load: f64,
    /// Largest geometric tank port area over the trace, m^2.
    pub max_area_tank: f64,
}

/// Compute Fig 2.6.
pub fn fig_2_6(inputs: &Inputs) -> Result<Fig26, StudyError> {
    let mut used = Used::default();
    let p = used.load(inputs, "design")?;
    let mut case = p.case;
    case.params.duty = 0.6;
    let run = one(traced(&[case], 2)?)?;
    let first = run.rows.first().ok_or_else(|| anyhow!("empty trace"))?;
    let t0 = first.t - first.phase;
    let max_area_load = run.rows.iter().map(|r| r.area_load).fold(0.0, f64::max);
    let max_area_tank = run.rows.iter().map(|r| r.area_tank).fold(0.0, f64::max);
    Ok(Fig26 { used, case, run, t0, max_area_load, max_area_tank })
}

/// One preset run as it is, traced over its last period (Figs 2.9, 4.1, 4.2).
pub struct Profile {
    /// Presets used.
    pub used: Used,
    /// The preset's name.
    pub name: String,
    /// The case run.
    pub case: Case,
    /// The run.
    pub run: Run,
}

/// Compute a profile of preset `name` (Fig 2.9: `design`; Fig 4.1: `control`; Fig 4.2: `baseline`).
pub fn profile(inputs: &Inputs, name: &str) -> Result<Profile, StudyError> {
    let mut used = Used::default();
    let p = used.load(inputs, name)?;
    let case = p.case;
    let run = one(traced(&[case], 1)?)?;
    Ok(Profile { used, name: p.name, case, run })
}

/// Fig 3.7: the energy lost in the internal piston ports per cycle against their area.
pub struct Fig37 {
    /// Presets used.
    pub used: Used,
    /// The case run (the design preset at 60 % duty).
    pub case: Case,
    /// Its report.
    pub report: CycleReport,
    /// The designed internal port area (six 2.54 mm holes), m^2.
    pub designed_area: f64,
    /// The loss at the designed area, J per cycle.
    pub loss_designed: f64,
    /// The loss at the spring-blocked area (the case's `internal_port_area`), J per cycle.
    pub loss_blocked: f64,
    /// (area, mm^2; loss, J per cycle) from 10 to 100 mm^2 in 1 mm^2 steps.
    pub curve: Vec<(f64, f64)>,
}

/// Compute Fig 3.7.
pub fn fig_3_7(inputs: &Inputs) -> Result<Fig37, StudyError> {
    let mut used = Used::default();
    let p = used.load(inputs, "design")?;
    let mut case = p.case;
    case.params.duty = 0.6;
    let report = one(plain(&[case])?)?.report;
    let (rho, cd) = (case.params.density, case.params.discharge_coefficient);
    let hole = 2.54e-3;
    let designed_area = 6.0 * std::f64::consts::PI / 4.0 * hole * hole;
    let loss = |a: f64| internal_port_loss(&report, rho, cd, a);
    let mut curve = Vec::new();
    let mut a_mm2 = 10.0;
    while a_mm2 <= 100.0 + 1e-9 {
        curve.push((a_mm2, loss(a_mm2 / 1e6)));
        a_mm2 += 1.0;
    }
    let loss_designed = loss(designed_area);
    let loss_blocked = loss(case.params.internal_port_area);
    Ok(Fig37 { used, case, report, designed_area, loss_designed, loss_blocked, curve })
}
