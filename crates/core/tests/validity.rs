//! Random valid inputs: every run ends with a valid report, a clear error, or a report flagged
//! not valid; never an unflagged efficiency outside [0, 1], an unflagged ledger that does not
//! close, a panic or a hang (docs/simulate.md, "Validity checks").
//!
//! The suite runs 200 cases; `SOFTSWITCH_PROPTEST_CASES=5000 cargo test --release -p
//! softswitch-core --test validity` runs thousands.

use proptest::prelude::*;
use softswitch_core::keys::PARAM_SPECS;
use softswitch_core::metrics::unlock_relative;
use softswitch_core::params::{Group, Kind, ParamSpec};
use softswitch_core::simulate::simulate;
use softswitch_core::validity::{Check, LEDGER_CLOSURE_LIMIT};
use softswitch_core::valve::Schedule;
use softswitch_core::{Case, Circuit, Error, Solver};

/// The keys a case draws from: every real-valued key inside its range, except the run settings
/// that only buy accuracy with time (step, tolerances, period cap) and would make a case slow.
fn drawable() -> Vec<&'static ParamSpec> {
    PARAM_SPECS
        .iter()
        .filter(|s| s.kind == Kind::Real && !(s.group == Group::Run && s.key != "steady_tolerance"))
        .collect()
}

/// A value of `spec` from `u` in [0, 1]: log-uniform over the range where it spans more than two
/// decades above a positive floor (a millionth of the maximum when the minimum is 0), else uniform.
/// The drawable keys of the components a circuit adds to `none` (the passive chamber's, the
/// relief valve's, the accumulator's), empty for the others.
fn own_keys(circuit: Circuit) -> Vec<&'static ParamSpec> {
    let k = circuit.components();
    drawable()
        .into_iter()
        .filter(|s| {
            (s.group == Group::Passive && k.passive_piston.is_free())
                || (s.group == Group::Relief && k.relief_valve)
                || (s.group == Group::Accumulator && k.accumulator)
        })
        .collect()
}

#[test]
fn the_new_components_keys_are_drawn() {
    let keys: Vec<&str> = drawable().iter().map(|s| s.key).collect();
    let new: Vec<&str> = PARAM_SPECS
        .iter()
        .map(|s| s.key)
        .filter(|k| k.starts_with("passive_") || k.starts_with("relief_") || k.starts_with("accumulator_"))
        .collect();
    assert_eq!(new.len(), 13, "{new:?}");
    for k in &new {
        assert!(keys.contains(k), "{k} is not drawn");
    }
    assert_eq!(own_keys(Circuit::Passive).len(), 6);
    assert_eq!(own_keys(Circuit::Dual).len(), 6);
    assert_eq!(own_keys(Circuit::Relief).len(), 2);
    assert_eq!(own_keys(Circuit::Accumulator).len(), 5);
    assert!(own_keys(Circuit::CheckValve).is_empty() && own_keys(Circuit::SoftSwitch).is_empty());
}

fn value_of(spec: &ParamSpec, u: f64) -> f64 {
    let lo = if spec.min > 0.0 { spec.min } else { spec.max * 1e-6 };
    let v = if spec.max / lo > 100.0 { lo * (spec.max / lo).powf(u) } else { spec.min + u * (spec.max - spec.min) };
    v.clamp(spec.min, spec.max)
}

fn cases() -> u32 {
    std::env::var("SOFTSWITCH_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(200)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), timeout: 60_000, ..ProptestConfig::default() })]

    /// One to three keys of the design model set anywhere in their ranges, either solver, any
    /// circuit of [`Circuit::ALL`]; a circuit with a passive chamber, a relief valve or an
    /// accumulator also gets one key of that component drawn (passive_*, relief_*,
    /// accumulator_*), so its own keys meet it; a few
    /// periods (runs cut at the cap must be flagged not steady).
    #[test]
    fn random_valid_inputs_are_valid_flagged_or_refused(
        picks in proptest::collection::vec((0usize..1000, 0.0f64..=1.0), 1..=3),
        own in (0usize..1000, 0.0f64..=1.0),
        euler in proptest::bool::weighted(0.25),
        circuit in 0usize..Circuit::ALL.len(),
    ) {
        let keys = drawable();
        let mut c = Case { circuit: Circuit::ALL[circuit], ..Case::default() };
        let mut set = vec![format!("circuit={}", c.circuit.name())];
        let own_keys = own_keys(c.circuit);
        let own_pick = (!own_keys.is_empty()).then(|| (own_keys[own.0 % own_keys.len()], own.1));
        for (spec, u) in picks.iter().map(|(k, u)| (keys[k % keys.len()], *u)).chain(own_pick) {
            let v = value_of(spec, u);
            (spec.set)(&mut c, v * spec.scale);
            set.push(format!("{}={v}", spec.key));
        }
        c.settings.max_periods = 6;
        // the thesis solver's cost grows with the period (a step of 1 us): keep its cases short
        c.settings.solver = if euler && c.params.period <= 0.3 { Solver::Euler } else { Solver::Adaptive };
        match simulate(&c) {
            Err(e) => {
                let text = e.to_string();
                prop_assert!(!text.is_empty());
                if matches!(e, Error::NonFinite { .. } | Error::Runaway { .. } | Error::StepTooSmall { .. }) {
                    prop_assert!(text.contains("t = ") && text.contains("p_switch"), "{text}");
                }
            }
            Ok(o) => {
                let r = o.report;
                prop_assert_eq!(r.valid, r.warnings.is_empty());
                if r.valid {
                    // what a valid report promises, checked from the figures themselves
                    for e in [r.period.efficiency, r.period.efficiency_absolute, r.period.efficiency_with_back_flow, r.period.flow_duty] {
                        prop_assert!((0.0..=1.0).contains(&e), "{set:?}: {e}");
                    }
                    prop_assert!(r.period.closure_error_fraction.abs() <= LEDGER_CLOSURE_LIMIT, "{set:?}");
                    prop_assert!(r.steady_state_reached && r.steady_state.holds(), "{set:?}");
                    prop_assert!(r.period.ledger.load_j <= r.period.ledger.pump_j, "{set:?}");
                    prop_assert!(r.period.volume_load_m3 <= r.period.volume_pump_m3 * (1.0 + 1e-9), "{set:?}");
                    prop_assert!(o.final_state.is_finite());
                } else if !r.steady_state_reached {
                    prop_assert!(r.warnings.has(Check::NotSteady), "{set:?}");
                }
            }
        }
    }
}

#[test]
fn unlock_time_is_relative_to_its_own_command_cycle() {
    // Updated Model delays: l_d = 44 ms, t_d = 7 ms; T = 0.3 s, duty 0.9: release at 0.277 s
    let s = Schedule { period: 0.3, t_off: 0.27, load_delay: 0.044, tank_delay: 0.007 };
    // more than half a period early: negative, not shifted by a period
    assert!((unlock_relative(&s, 0.104) - (0.104 - 0.277)).abs() < 1e-12);
    // during the load delay the spool still moves toward tank from the previous cycle: late
    assert!((unlock_relative(&s, 0.01) - (0.01 + 0.3 - 0.277)).abs() < 1e-12);
    // command duty near 1: the hold carries over into the next period (release at 0.302 s)
    let c = Schedule { period: 0.3, t_off: 0.295, load_delay: 0.0, tank_delay: 0.007 };
    assert!(unlock_relative(&c, 0.001) < 0.0, "unlock during the carried-over hold is early");
    assert!((unlock_relative(&c, 0.001) - (0.001 + 0.3 - 0.302)).abs() < 1e-12);
    assert!(unlock_relative(&c, 0.2) < 0.0);
}

#[test]
fn a_period_without_positive_pump_work_is_not_valid() {
    // found by the property test above once the bounds allowed round-off: the switched volume
    // held below tank pressure, pump energy -0.95 J, efficiency -0.0 inside the bounds
    let mut c = Case { circuit: Circuit::Dual, ..Case::default() };
    for (key, v) in [("air_switch_pct", 0.00005), ("passive_stroke_mm", 0.287704877538988)] {
        let s = softswitch_core::keys::spec(key).unwrap();
        (s.set)(&mut c, v * s.scale);
    }
    c.settings.max_periods = 6;
    c.settings.solver = Solver::Adaptive;
    let r = simulate(&c).unwrap().report;
    assert!(r.period.ledger.pump_j <= 0.0, "the case still has no positive pump work: {}", r.period.ledger.pump_j);
    assert!(!r.valid && r.warnings.has(Check::PumpEnergy), "{:?}", r.warnings);
}
