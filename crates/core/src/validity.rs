//! Validity checks on the last period of a finished run: a figure that fails one is flagged,
//! never passed off as a trusted result. Each check, its threshold and the reason for it are in
//! docs/simulate.md.

use crate::metrics::PeriodReport;
use crate::model::Model;
use crate::params::{DEFAULT_ATOL, DEFAULT_RTOL};
use crate::steady::SteadyState;

pub use crate::math::exceeds;

/// Largest closure error of the energy ledger, as a fraction of the pump energy, that a valid
/// report may have. The thesis Euler solver at 1 us closes within 1e-4 on every preset and the
/// adaptive solver at its default tolerance within 1e-5 (docs/simulate.md), so 1e-3 leaves a
/// tenfold margin while a result whose energies do not add up is caught.
pub const LEDGER_CLOSURE_LIMIT: f64 = 1e-3;

/// Largest change of stored energy over the reported period, as a fraction of the pump energy:
/// at cyclic steady state it is zero, and 1 % would move the efficiency by up to a point.
pub const STORED_ENERGY_LIMIT: f64 = 1e-2;

/// Largest estimated error of the thesis Euler solver's efficiency and flow duty (the
/// step check, [`Check::EulerStep`]): five times the accuracy bar of 0.1 point
/// (docs/solver.md), so the ordinary O(dt) error of the presets passes and the unstable
/// stiff runs (errors of several points) do not.
pub const EULER_STEP_LIMIT: f64 = 5e-3;

/// Most warnings one report carries (one per check).
pub const MAX_WARNINGS: usize = 12;

/// A validity check (docs/simulate.md describes each).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Check {
    /// The run stopped at the period cap before cyclic steady state.
    NotSteady,
    /// The stored energy changed over the reported period by more than [`STORED_ENERGY_LIMIT`].
    StoredEnergy,
    /// The energy ledger does not close within [`LEDGER_CLOSURE_LIMIT`].
    LedgerClosure,
    /// An efficiency (Eq 4.1, absolute or with back flow) is outside [0, 1].
    EfficiencyBounds,
    /// A flow duty is outside [0, 1].
    FlowDutyBounds,
    /// The pump did no positive work over the period (tank-referenced, Eq 4.1's denominator):
    /// the efficiency is undefined, whatever its figure.
    PumpEnergy,
    /// A peak pressure exceeds the components' rating (`pressure_rating_mpa`, gauge).
    PressureRating,
    /// The thesis Euler solver's estimated step error (a rerun at twice its step) exceeds
    /// [`EULER_STEP_LIMIT`]: the step is too long for this case (stiffness or instability).
    EulerStep,
    /// A figure of the report is not a finite number.
    NonFinite,
    /// The adaptive solver ran at a tolerance looser than its default, the loosest verified to
    /// meet the accuracy bar on every preset and Fig 4.13 point (docs/solver.md).
    LooseTolerance,
}

impl Check {
    /// Short name (kebab case), as in JSON and sweep tables.
    pub fn name(&self) -> &'static str {
        match self {
            Check::NotSteady => "not-steady",
            Check::StoredEnergy => "stored-energy",
            Check::LedgerClosure => "ledger-closure",
            Check::EfficiencyBounds => "efficiency-bounds",
            Check::FlowDutyBounds => "flow-duty-bounds",
            Check::PumpEnergy => "pump-energy",
            Check::PressureRating => "pressure-rating",
            Check::EulerStep => "euler-step",
            Check::NonFinite => "non-finite",
            Check::LooseTolerance => "loose-tolerance",
        }
    }

    /// What the failed check means, in words.
    pub fn describe(&self) -> &'static str {
        match self {
            Check::NotSteady => {
                "no cyclic steady state within max_periods: the last period is still changing (value: \
                 the steady-state criterion that failed, over its tolerance)"
            }
            Check::StoredEnergy => "stored energy changed over the period (fraction of pump energy)",
            Check::LedgerClosure => "energy ledger does not close (closure error over pump energy)",
            Check::EfficiencyBounds => "an efficiency is outside the physical bounds [0, 1]",
            Check::FlowDutyBounds => "a flow duty is outside the physical bounds [0, 1]",
            Check::PumpEnergy => {
                "the pump did no positive work over the period (J, tank-referenced): the efficiency of Eq 4.1 \
                 is undefined"
            }
            Check::PressureRating => "peak pressure above the components' rating (gauge, Pa)",
            Check::EulerStep => {
                "Euler result moves when the step is doubled (estimated error of efficiency or flow duty): \
                 use a smaller time_step_s or solver = \"adaptive\""
            }
            Check::NonFinite => "a reported figure is not finite",
            Check::LooseTolerance => {
                "adaptive solver tolerance (rtol or atol) looser than the default verified against the \
                 accuracy bar (docs/solver.md): the result is not checked"
            }
        }
    }
}

/// One failed check: what was measured and the limit it broke.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Warning {
    /// The check.
    pub check: Check,
    /// The measured value (see [`Check::describe`] for its unit).
    pub value: f64,
    /// The limit it broke.
    pub limit: f64,
}

#[cfg(feature = "serde")]
impl serde::Serialize for Warning {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Warning", 4)?;
        st.serialize_field("check", &self.check)?;
        st.serialize_field("value", &self.value)?;
        st.serialize_field("limit", &self.limit)?;
        st.serialize_field("text", self.check.describe())?;
        st.end()
    }
}

/// The failed checks of one report, in the order of [`Check`] (a fixed-size list, so reports stay
/// `Copy` and `no_std`). Serialises as a JSON list of `{check, value, limit, text}`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Warnings {
    items: [Option<Warning>; MAX_WARNINGS],
}

impl Default for Warnings {
    fn default() -> Self {
        Warnings { items: [None; MAX_WARNINGS] }
    }
}

impl Warnings {
    /// Add a failed check (a check already present keeps its first value).
    pub fn push(&mut self, w: Warning) {
        if self.iter().any(|x| x.check == w.check) {
            return;
        }
        if let Some(slot) = self.items.iter_mut().find(|s| s.is_none()) {
            *slot = Some(w);
        }
    }

    /// The failed checks.
    pub fn iter(&self) -> impl Iterator<Item = &Warning> {
        self.items.iter().flatten()
    }

    /// Whether no check failed.
    pub fn is_empty(&self) -> bool {
        self.items[0].is_none()
    }

    /// Number of failed checks.
    pub fn len(&self) -> usize {
        self.iter().count()
    }

    /// Whether `check` failed.
    pub fn has(&self, check: Check) -> bool {
        self.iter().any(|w| w.check == check)
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for Warnings {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut seq = s.serialize_seq(Some(self.len()))?;
        for w in self.iter() {
            seq.serialize_element(w)?;
        }
        seq.end()
    }
}

/// What a solver adds to the checks of [`assess`]: the thesis Euler solver's step
/// estimate, or the tolerances the adaptive solver's error control ran at.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolverEvidence {
    /// The adaptive solver's (rtol, atol).
    pub adaptive_tolerances: Option<(f64, f64)>,
    /// Estimated error of the efficiency and flow duty from a rerun of the last period at twice
    /// the step (the larger of the two); infinite if the rerun itself failed.
    pub euler_step_error: Option<f64>,
}

/// Smallest tolerance of the bounds checks, as a fraction: a few hundred ulps of 1, the round-off
/// of energies summed over a period's steps when nothing (or everything) is delivered.
pub const BOUNDS_ROUND_OFF: f64 = 256.0 * f64::EPSILON;

/// The tolerance of the efficiency and flow-duty bounds for report `r`: the ledger's own closure
/// error (a figure cannot be resolved more finely than the energies it is made of add up), at
/// least [`BOUNDS_ROUND_OFF`] and at most [`LEDGER_CLOSURE_LIMIT`] (past that the ledger check
/// fails anyway).
pub fn bounds_tolerance(r: &PeriodReport) -> f64 {
    let closure = libm::fabs(r.closure_error_fraction);
    if closure.is_finite() { closure.clamp(BOUNDS_ROUND_OFF, LEDGER_CLOSURE_LIMIT) } else { BOUNDS_ROUND_OFF }
}

/// Report an efficiency or flow duty that is outside [0, 1] by no more than
/// [`bounds_tolerance`] as the bound itself: `-1.2e-14` of a circuit that delivers nothing is a
/// round-off of 0, not a broken energy balance, and must not make the report invalid.
pub fn snap_to_bounds(r: &mut PeriodReport) {
    let tol = bounds_tolerance(r);
    for v in [
        &mut r.efficiency,
        &mut r.efficiency_absolute,
        &mut r.efficiency_with_back_flow,
        &mut r.flow_duty,
        &mut r.flow_duty_with_back_flow,
    ] {
        if *v < 0.0 && *v >= -tol {
            *v = 0.0;
        } else if *v > 1.0 && *v <= 1.0 + tol {
            *v = 1.0;
        }
    }
}

/// Run every check on the last period of a finished run: its figures `r` (passed through
/// [`snap_to_bounds`]), the steady-state test `steady` the run ended on and what the solver
/// adds (`evidence`).
pub fn assess(model: &Model, r: &PeriodReport, steady: &SteadyState, evidence: &SolverEvidence) -> Warnings {
    let mut w = Warnings::default();
    let mut flag = |check, value: f64, limit: f64| w.push(Warning { check, value, limit });
    let figures = [
        r.efficiency,
        r.efficiency_absolute,
        r.efficiency_with_back_flow,
        r.flow_duty,
        r.flow_duty_with_back_flow,
        r.control_valve_duty,
        r.energy_pump_j,
        r.closure_error_fraction,
        r.peak_switch_pressure_pa,
        r.peak_back_pressure_pa,
    ];
    if let Some(bad) = figures.iter().find(|v| !v.is_finite()) {
        flag(Check::NonFinite, *bad, 0.0);
    }
    if !steady.holds() {
        let s = steady;
        let worst = [s.state, s.stored_energy, s.efficiency, s.flow_duty]
            .into_iter()
            .filter(|c| !c.held)
            .map(|c| if c.limit > 0.0 { c.value / c.limit } else { f64::INFINITY })
            .fold(0.0, f64::max);
        flag(Check::NotSteady, worst, 1.0);
    }
    let stored = if r.ledger.pump_j != 0.0 { libm::fabs(r.ledger.stored_change_j / r.ledger.pump_j) } else { 0.0 };
    if exceeds(stored, STORED_ENERGY_LIMIT) {
        flag(Check::StoredEnergy, stored, STORED_ENERGY_LIMIT);
    }
    let closure = libm::fabs(r.closure_error_fraction);
    if exceeds(closure, LEDGER_CLOSURE_LIMIT) {
        flag(Check::LedgerClosure, closure, LEDGER_CLOSURE_LIMIT);
    }
    for e in [r.efficiency, r.efficiency_absolute, r.efficiency_with_back_flow] {
        if !(0.0..=1.0).contains(&e) {
            flag(Check::EfficiencyBounds, e, if e < 0.0 { 0.0 } else { 1.0 });
        }
    }
    // a ratio over a pump energy that is not positive is no efficiency (a switched volume held
    // below tank pressure made it negative, and the efficiency -0.0 passed the bounds)
    if !matches!(r.ledger.pump_j.partial_cmp(&0.0), Some(core::cmp::Ordering::Greater)) {
        flag(Check::PumpEnergy, r.ledger.pump_j, 0.0);
    }
    for d in [r.flow_duty, r.flow_duty_with_back_flow] {
        if !(0.0..=1.0).contains(&d) {
            flag(Check::FlowDutyBounds, d, if d < 0.0 { 0.0 } else { 1.0 });
        }
    }
    let rating = model.case.params.pressure_rating;
    let p0 = model.case.params.atmospheric_pressure;
    let peak = f64::max(r.peak_switch_pressure_pa, r.peak_back_pressure_pa) - p0;
    if exceeds(peak, rating) {
        flag(Check::PressureRating, peak, rating);
    }
    if let Some((rtol, atol)) = evidence.adaptive_tolerances {
        if rtol > DEFAULT_RTOL {
            flag(Check::LooseTolerance, rtol, DEFAULT_RTOL);
        } else if atol > DEFAULT_ATOL {
            flag(Check::LooseTolerance, atol, DEFAULT_ATOL);
        }
    }
    if let Some(e) = evidence.euler_step_error
        && exceeds(e, EULER_STEP_LIMIT)
    {
        flag(Check::EulerStep, e, EULER_STEP_LIMIT);
    }
    w
}
