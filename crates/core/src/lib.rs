//! # softswitch-core
//!
//! The lumped model of a "virtually variable" displacement pump: a fixed pump switched between
//! load and tank by a high-speed 3-way valve under PWM, with a spring-loaded lock-release soft
//! switch piston that absorbs the pump flow while the valve transitions to tank.
//!
//! The model follows the thesis' Chapter 2 (Eqs 2.1-2.35) with the updates of section 4.2
//! (Eqs 4.2, 4.3), read with the project's model notes. Each function that implements an
//! equation names it in its first doc line, so `grep "Eq 2.16"` finds it.
//!
//! - Components declare themselves, one file each ([`components`]): nodes, restrictions and
//!   bodies with their ports, laws, Jacobian terms, events and ledger lines; a circuit
//!   ([`circuit`]) is a list of their instances built from the parameters.
//! - [`model::Model`] loops over the list for areas, flows, the right-hand side and its Jacobian.
//! - [`solver::euler`] is the thesis' explicit Euler scheme; [`simulate`] runs it period after
//!   period to cyclic steady state; [`metrics`] measures one period ([`PeriodReport`]), [`steady`]
//!   and [`validity`] judge it, and [`report::RunReport`] holds the figures with the judgements.
//!
//! ```
//! use softswitch_core::{Case, simulate::simulate};
//! let mut case = Case::default(); // the design model, soft switch active
//! case.settings.max_periods = 2;  // keep the doctest short
//! let outcome = simulate(&case).unwrap();
//! assert!(outcome.report.period.efficiency > 0.0 && outcome.report.period.efficiency < 1.0);
//! ```
//!
//! The crate is `no_std` without the default `std` feature; all transcendental math goes through
//! `libm` so results are bit-identical on every target.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

pub mod circuit;
pub mod components;
pub mod error;
pub mod fluid;
pub mod instrument;
pub mod jacobian;
pub mod keys;
pub mod ledger;
mod math;
pub mod metrics;
pub mod model;
pub mod orifice;
pub mod params;
pub mod periodic;
#[cfg(feature = "preset")]
pub mod preset;
pub mod report;
pub mod simulate;
pub mod solver;
pub mod state;
pub mod steady;
#[cfg(feature = "std")]
pub mod trace;
pub mod validity;
pub mod valve;

pub use error::Error;
pub use metrics::{Ledger, PeriodReport, Verdict};
pub use model::Model;
pub use params::{Case, CheckValveParams, Circuit, Params, Settings, Solver};
pub use report::RunReport;
pub use state::State;
