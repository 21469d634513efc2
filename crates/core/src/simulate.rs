//! Entry points: run a case period after period to cyclic steady state with the solver its
//! settings choose, the thesis Euler solver (default, [`crate::solver::euler`]) or the adaptive
//! solver ([`crate::solver::adaptive`]). The period driver they share is [`crate::periodic`].

use crate::error::Error;
use crate::params::{Case, Solver};
pub use crate::periodic::{NoObserver, Observer, Outcome, Sample};
pub use crate::solver::euler::Clock;
use crate::solver::{adaptive, euler};

/// Simulate a case to cyclic steady state with the solver of `case.settings.solver`.
pub fn simulate(case: &Case) -> Result<Outcome, Error> {
    simulate_with(case, &mut NoObserver)
}

/// Simulate a case to cyclic steady state with the solver of `case.settings.solver`, showing
/// every step to `obs` (the adaptive solver shows its variable steps).
pub fn simulate_with<O: Observer>(case: &Case, obs: &mut O) -> Result<Outcome, Error> {
    match case.settings.solver {
        Solver::Euler => simulate_euler(case, obs),
        Solver::Adaptive => adaptive::simulate_with(case, &adaptive::Options::from_case(case), obs),
    }
}

/// Simulate a case to cyclic steady state with the thesis solver (whatever the settings say),
/// with the step check (a rerun at twice the step) of [`crate::validity::Check::EulerStep`].
pub fn simulate_euler<O: Observer>(case: &Case, obs: &mut O) -> Result<Outcome, Error> {
    euler::simulate_with(case, obs, true)
}

/// [`simulate_euler`], with the step check only if `step_check`: the converged reference (Euler
/// at 0.1 us) leaves it out, being checked against a run at half its step instead.
pub fn simulate_euler_checked<O: Observer>(case: &Case, obs: &mut O, step_check: bool) -> Result<Outcome, Error> {
    euler::simulate_with(case, obs, step_check)
}
