//! A converged reference for accuracy checks, and the accuracy bar of issue 6 that the adaptive
//! solver is held to.
//!
//! The reference is the thesis Euler solver at a fine step, [`REFERENCE_TIME_STEP`] = 1e-7 s
//! ([`euler_fine`]). Richardson extrapolation of Euler at 1e-6 and 5e-7 s ([`richardson`]:
//! Euler is first order, so R = 2 F(dt/2) - F(dt) removes the leading error term) is cheaper
//! and agrees on most cases, but not where a figure is not yet in Euler's asymptotic range at
//! those steps: at the Fig 4.13 duty 0.47 the piston bounces at the lock port edge and Euler's
//! efficiency goes 62.64 / 62.67 / 62.56 / 62.52 / 62.51 % at 1e-6 / 5e-7 / 2.5e-7 / 1e-7 /
//! 5e-8 s, so the extrapolation (62.70 %) is off by 0.2 point while Euler at 1e-7 s is within
//! 0.01 point of 5e-8 s.

use crate::error::Error;
use crate::metrics::{PeriodReport, Verdict};
use crate::params::{Case, Solver};
use crate::simulate::{NoObserver, Observer, simulate, simulate_euler_checked};

/// The figures the accuracy bar is about.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// Efficiency (Eq 4.1, tank-referenced), fraction.
    pub efficiency: f64,
    /// Flow duty, fraction.
    pub flow_duty: f64,
    /// Control valve duty, fraction.
    pub control_valve_duty: f64,
    /// Peak switched-volume pressure, Pa.
    pub peak_switch_pa: f64,
    /// Peak back-volume pressure, Pa.
    pub peak_back_pa: f64,
    /// Unlock phase, s.
    pub unlock_s: Option<f64>,
    /// Reseat phase, s.
    pub reseat_s: Option<f64>,
    /// Proper-operation verdict.
    pub verdict: Verdict,
    /// Ledger closure error over pump energy.
    pub closure: f64,
}

impl Figures {
    /// The figures of a report.
    pub fn of(r: &PeriodReport) -> Self {
        Figures {
            efficiency: r.efficiency,
            flow_duty: r.flow_duty,
            control_valve_duty: r.control_valve_duty,
            peak_switch_pa: r.peak_switch_pressure_pa,
            peak_back_pa: r.peak_back_pressure_pa,
            unlock_s: r.unlock_time_s,
            reseat_s: r.reseat_time_s,
            verdict: r.verdict,
            closure: r.closure_error_fraction,
        }
    }
}

/// Euler time step of the converged reference, s.
pub const REFERENCE_TIME_STEP: f64 = 1e-7;

/// The figures of the thesis Euler solver at step `dt` (the reference: `dt` =
/// [`REFERENCE_TIME_STEP`]).
pub fn euler_fine(case: &Case, dt: f64) -> Result<Figures, Error> {
    euler_fine_with(case, dt, &mut NoObserver)
}

/// [`euler_fine`] shown to `obs`, whose `stop_requested` can end the (long) run early with
/// [`Error::Interrupted`].
pub fn euler_fine_with<O: Observer>(case: &Case, dt: f64, obs: &mut O) -> Result<Figures, Error> {
    let mut c = *case;
    c.settings.solver = Solver::Euler;
    c.settings.time_step = dt;
    simulate_euler_checked(&c, obs, false).map(|o| Figures::of(&o.report.period))
}

/// Richardson extrapolation 2 F(dt/2) - F(dt) of the Euler figures (verdict of the finer run).
pub fn richardson(case: &Case, dt: f64) -> Result<Figures, Error> {
    let run = |dt: f64| {
        let mut c = *case;
        c.settings.solver = Solver::Euler;
        c.settings.time_step = dt;
        simulate(&c).map(|o| Figures::of(&o.report.period))
    };
    let coarse = run(dt)?;
    let fine = run(0.5 * dt)?;
    let x = |a: f64, b: f64| 2.0 * b - a;
    let xo = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(x(a, b)),
        _ => b,
    };
    Ok(Figures {
        efficiency: x(coarse.efficiency, fine.efficiency),
        flow_duty: x(coarse.flow_duty, fine.flow_duty),
        control_valve_duty: x(coarse.control_valve_duty, fine.control_valve_duty),
        peak_switch_pa: x(coarse.peak_switch_pa, fine.peak_switch_pa),
        peak_back_pa: x(coarse.peak_back_pa, fine.peak_back_pa),
        unlock_s: xo(coarse.unlock_s, fine.unlock_s),
        reseat_s: xo(coarse.reseat_s, fine.reseat_s),
        verdict: fine.verdict,
        closure: fine.closure,
    })
}

/// Deviations of some figures from a reference, in the units of the accuracy bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deviation {
    /// Efficiency difference, percentage points.
    pub efficiency_pp: f64,
    /// Flow duty difference, percentage points.
    pub flow_duty_pp: f64,
    /// Control valve duty difference, percentage points.
    pub control_valve_duty_pp: f64,
    /// Largest relative difference of the two peak pressures, percent.
    pub peak_pct: f64,
    /// Largest difference of unlock and reseat times, ms (infinite if one has it, the other not).
    pub times_ms: f64,
    /// Whether the verdicts agree.
    pub same_verdict: bool,
}

/// The accuracy bar of issue 6: efficiency and flow duty within 0.1 percentage point, peak
/// pressures within 1 %, unlock and reseat times within 0.1 ms, the same verdict.
pub const BAR_PP: f64 = 0.1;
/// Peak pressure part of the bar, percent.
pub const BAR_PEAK_PCT: f64 = 1.0;
/// Unlock and reseat part of the bar, ms.
pub const BAR_TIMES_MS: f64 = 0.1;

impl Deviation {
    /// Deviation of `f` from `reference`.
    pub fn of(f: &Figures, reference: &Figures) -> Self {
        let abs = libm::fabs;
        let rel = |a: f64, b: f64| 100.0 * abs(a - b) / abs(b);
        let dt = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => 1e3 * abs(a - b),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        };
        let max = |a: f64, b: f64| if a > b { a } else { b };
        Deviation {
            efficiency_pp: 100.0 * abs(f.efficiency - reference.efficiency),
            flow_duty_pp: 100.0 * abs(f.flow_duty - reference.flow_duty),
            control_valve_duty_pp: 100.0 * abs(f.control_valve_duty - reference.control_valve_duty),
            peak_pct: max(rel(f.peak_switch_pa, reference.peak_switch_pa), rel(f.peak_back_pa, reference.peak_back_pa)),
            times_ms: max(dt(f.unlock_s, reference.unlock_s), dt(f.reseat_s, reference.reseat_s)),
            same_verdict: f.verdict == reference.verdict,
        }
    }

    /// Whether the deviation is inside the accuracy bar.
    pub fn within_bar(&self) -> bool {
        self.within(1.0)
    }

    /// Whether the deviation is inside `fraction` of the accuracy bar (and the verdicts agree);
    /// e.g. a third of it for a reference's own convergence.
    pub fn within(&self, fraction: f64) -> bool {
        self.efficiency_pp <= fraction * BAR_PP
            && self.flow_duty_pp <= fraction * BAR_PP
            && self.control_valve_duty_pp <= fraction * BAR_PP
            && self.peak_pct <= fraction * BAR_PEAK_PCT
            && self.times_ms <= fraction * BAR_TIMES_MS
            && self.same_verdict
    }
}
