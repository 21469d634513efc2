//! Cyclic steady state, judged on the state itself, on the stored energy and on the reported
//! figures (docs/simulate.md): a run whose pressures keep climbing while its efficiency sits
//! still is not steady.

use crate::metrics::PeriodReport;
use crate::model::Model;
use crate::params::Settings;
use crate::state::{State, StateComponent};

/// One steady-state criterion: the measured change over the last period and its tolerance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Criterion {
    /// The measured change.
    pub value: f64,
    /// The tolerance it is held to.
    pub limit: f64,
    /// Whether it held (value < limit).
    pub held: bool,
}

impl Criterion {
    fn new(value: f64, limit: f64) -> Self {
        Criterion { value, limit, held: value < limit }
    }
}

/// The steady-state test of the reported period: steady when every criterion held.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SteadyState {
    /// Largest change of a state component over the period, over its nominal scale
    /// ([`Model::nominal_scales`]), against `steady_state_tolerance`.
    pub state: Criterion,
    /// The component that changed most.
    pub state_component: StateComponent,
    /// Change of stored energy over the period over the pump energy, against
    /// `steady_energy_tolerance`.
    pub stored_energy: Criterion,
    /// Change of efficiency since the previous period, against `steady_tolerance`.
    pub efficiency: Criterion,
    /// Change of flow duty since the previous period, against `steady_tolerance`.
    pub flow_duty: Criterion,
}

impl SteadyState {
    /// Whether every criterion held.
    pub fn holds(&self) -> bool {
        self.state.held && self.stored_energy.held && self.efficiency.held && self.flow_duty.held
    }
}

/// Judge the period that ran from state `start` to state `end` and measured `report`, with
/// `previous` the period before it (None for the first period, which is never steady).
pub fn judge(
    model: &Model,
    settings: &Settings,
    start: &State,
    end: &State,
    report: &PeriodReport,
    previous: Option<&PeriodReport>,
) -> SteadyState {
    let scales = model.nominal_scales();
    let names = model.state_names();
    let mut worst = (0.0, StateComponent::default());
    for ((k, (x0, x1)), s) in names.into_iter().zip(start.as_slice().iter().zip(end.as_slice())).zip(scales) {
        let d = libm::fabs(x1 - x0) / s;
        // a NaN change is the worst there is
        if crate::math::exceeds(d, worst.0) {
            worst = (d, k);
        }
    }
    let l = &report.ledger;
    let stored = if l.pump_j != 0.0 {
        libm::fabs(l.stored_change_j / l.pump_j)
    } else if l.stored_change_j == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let change = |f: fn(&PeriodReport) -> f64| previous.map_or(f64::INFINITY, |p| libm::fabs(f(report) - f(p)));
    SteadyState {
        state: Criterion::new(worst.0, settings.steady_state_tolerance),
        state_component: worst.1,
        stored_energy: Criterion::new(stored, settings.steady_energy_tolerance),
        efficiency: Criterion::new(change(|r| r.efficiency), settings.steady_tolerance),
        flow_duty: Criterion::new(change(|r| r.flow_duty), settings.steady_tolerance),
    }
}
