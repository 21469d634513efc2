//! Solvers that step a [`crate::model::Model`] and count their work.

pub mod adaptive;
pub mod euler;
pub mod reference;
pub mod rosenbrock;

pub use crate::periodic::SolveStats;
