//! Errors of the model layer.

use crate::state::NamedState;

/// Everything that can go wrong in the core.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its documented range.
    #[error(
        "{key} = {value} is out of range: allowed {min} {} {key} {} {max} {unit}",
        if *.min_exclusive { "<" } else { "<=" },
        if *.max_exclusive { "<" } else { "<=" }
    )]
    InvalidParam {
        /// Preset key of the parameter.
        key: &'static str,
        /// Offending value, in the key's unit.
        value: f64,
        /// Smallest allowed value, key units.
        min: f64,
        /// Whether `min` itself is excluded (`0 < pump_flow_lpm`).
        min_exclusive: bool,
        /// Largest allowed value, key units.
        max: f64,
        /// Whether `max` itself is excluded (`locked_displacement_mm < unlock distance`).
        max_exclusive: bool,
        /// Unit of the key.
        unit: &'static str,
    },
    /// Parameters are each valid but do not fit together.
    #[error("inconsistent parameters: {what}")]
    Inconsistent {
        /// What relation is broken.
        what: &'static str,
    },
    /// The state became NaN or infinite.
    #[error("numerical blow-up at t = {t:.6} s: state is not finite ({state})")]
    NonFinite {
        /// Simulated time, s.
        t: f64,
        /// The state at that time.
        state: NamedState,
    },
    /// A pressure ran past the sane bound `pressure_limit_mpa`.
    #[error("numerical blow-up at t = {t:.6} s: pressure beyond {limit:.3e} Pa ({state})")]
    Runaway {
        /// Simulated time, s.
        t: f64,
        /// The bound that was crossed, Pa.
        limit: f64,
        /// The state at that time.
        state: NamedState,
    },
    /// The adaptive solver could not keep its step above the minimum.
    #[error("step size too small at t = {t:.6} s ({state})")]
    StepTooSmall {
        /// Simulated time, s.
        t: f64,
        /// The state at that time.
        state: NamedState,
    },
    /// The observer asked the run to stop ([`crate::simulate::Observer::stop_requested`], e.g.
    /// on Ctrl-C); no result.
    #[error("interrupted at t = {t:.6} s")]
    Interrupted {
        /// Simulated time when the run stopped, s.
        t: f64,
    },
}
