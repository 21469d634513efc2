//! Solvers that step a [`crate::model::Model`] and count their work.

pub mod adaptive;
pub mod euler;
pub mod reference;
pub mod rosenbrock;

/// Work counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolveStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (adaptive solvers; includes trial steps shortened to reach an event).
    pub rejected: u64,
    /// Right-hand-side evaluations (areas + flows + rates).
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jacobians: u64,
    /// LU factorisations.
    pub lu_factorizations: u64,
    /// Located state events and time boundaries reached (adaptive solvers).
    pub events: u64,
    /// Steps of validity reruns, not part of the result (the thesis solver's step-halving check).
    pub check_steps: u64,
}
