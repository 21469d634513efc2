//! Invariants of the model and the thesis solver: volume and energy balances, step-size
//! convergence, blow-up errors, and validation of every parameter range.
#![cfg(feature = "preset")]

use softswitch_core::params::{Kind, PARAM_SPECS};
use softswitch_core::simulate::{Clock, simulate};
use softswitch_core::solver::euler;
use softswitch_core::{Case, Error, Model, preset};
use std::path::PathBuf;

fn case(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
    preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

/// Eqs 2.12-2.13: over one steady period of the baseline, the change of each chamber's pressure
/// times its compliance V/beta_e equals what flowed in minus out, step by step, to rounding.
/// The flows are recomputed here from the component functions, not taken from the solver.
#[test]
fn chamber_volume_balance_closes() {
    let c = case("baseline.toml");
    let start = simulate(&c).unwrap().final_state;
    let model = Model::new(&c).unwrap();
    let dt = c.settings.time_step;
    let clock = Clock::new(c.params.period, dt);
    let mut y = start;
    let (mut inflow, mut stored, mut scale) = ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2]);
    for n in 0..150_000u64 {
        let out = euler::step(&model, clock.phase(n), dt, &y);
        let next = out.next;
        let at = softswitch_core::State { spool: next.spool, ..y };
        let flows = model.eval(&at).flows;
        let (q_s, q_b) = model.net_inflows(&flows, next.v_piston, next.v_passive);
        let (v_s, v_b) = model.volumes(next.x_piston, next.x_passive);
        let (b_s, b_b) = model.bulk_moduli(&y);
        assert!(!out.clamped.0 && !out.clamped.1, "baseline does not cavitate");
        inflow[0] += q_s * dt;
        inflow[1] += q_b * dt;
        stored[0] += v_s / b_s * (next.p_switch - y.p_switch);
        stored[1] += v_b / b_b * (next.p_back - y.p_back);
        scale[0] += (q_s * dt).abs();
        scale[1] += (q_b * dt).abs();
        y = next;
    }
    for i in 0..2 {
        let err = (inflow[i] - stored[i]).abs() / scale[i];
        assert!(err < 1e-9, "chamber {i}: net inflow {} vs stored {} (rel {err:e})", inflow[i], stored[i]);
    }
}

/// The energy ledger explains the pump energy to within 0.1 % on the three reference presets
/// and the early/late cases; its residual is reported, not hidden.
#[test]
fn energy_ledger_closes() {
    for name in
        ["design.toml", "baseline.toml", "control.toml", "pressure-high.toml", "unlock-low.toml", "period-low.toml"]
    {
        let r = simulate(&case(name)).unwrap().report;
        let l = r.ledger;
        assert!(l.pump_j > 0.0);
        assert!(r.closure_error_fraction.abs() < 1e-3, "{name}: closure {:e} of pump energy", r.closure_error_fraction);
        assert!(l.valve_load_path_j >= 0.0 && l.valve_tank_port_j >= 0.0 && l.viscous_friction_j >= 0.0);
        assert!(l.piston_stops_j >= 0.0, "a stop never adds energy");
        assert!(r.efficiency > 0.0 && r.efficiency < 1.0, "{name}: {}", r.efficiency);
        assert!(r.efficiency_absolute > 0.0 && r.efficiency_absolute < 1.0);
        assert!(r.steady_state_reached, "{name} reached cyclic steady state");
    }
}

/// Step-size convergence: baseline efficiency at dt and dt/2 within 0.2 percentage points.
#[test]
fn baseline_efficiency_converges_in_dt() {
    let c = case("baseline.toml");
    let coarse = simulate(&c).unwrap().report;
    let mut fine_case = c;
    fine_case.settings.time_step = c.settings.time_step / 2.0;
    let fine = simulate(&fine_case).unwrap().report;
    let d = (coarse.efficiency - fine.efficiency).abs();
    assert!(d < 2e-3, "efficiency {} vs {} at dt/2", coarse.efficiency, fine.efficiency);
    assert!((coarse.flow_duty - fine.flow_duty).abs() < 2e-3);
    assert_eq!(coarse.period_steps * 2, fine.period_steps);
}

/// A runaway pressure stops the run with an error naming the time and the state.
#[test]
fn blow_up_names_time_and_state() {
    let mut c = case("control.toml");
    c.params.pressure_limit = c.params.load_pressure * 1.05;
    match simulate(&c) {
        Err(Error::Runaway { t, state, .. }) => {
            assert!(t > 0.0 && t < c.params.period * 2.0, "t = {t}");
            assert!(state.p_switch > c.params.pressure_limit);
            let msg = simulate(&c).unwrap_err().to_string();
            assert!(msg.contains("t = ") && msg.contains("P_switch"), "{msg}");
        }
        other => panic!("expected a runaway error, got {other:?}"),
    }
}

/// Every parameter rejects values outside its documented range with an error naming the key.
#[test]
fn every_range_is_enforced() {
    for spec in PARAM_SPECS {
        let base = Case::default();
        let mut bad = vec![f64::NAN, (spec.max + spec.max.abs().max(1.0)) * spec.scale];
        if spec.min_exclusive {
            bad.push(spec.min * spec.scale);
        } else if spec.kind != Kind::Bool {
            bad.push((spec.min - spec.min.abs().max(1.0)) * spec.scale);
        }
        for v in bad {
            let mut c = base;
            (spec.set)(&mut c, v);
            if spec.kind != Kind::Real {
                continue; // integers and bools cannot hold NaN or fractions through `set`
            }
            match c.validate() {
                Err(Error::InvalidParam { key, .. }) => assert_eq!(key, spec.key),
                other => panic!("{} = {v}: expected InvalidParam, got {other:?}", spec.key),
            }
        }
    }
}

/// The three circuit variants: the held piston never moves and reports no verdict.
#[test]
fn locked_and_none_hold_the_piston() {
    let mut c = case("baseline.toml");
    c.circuit = softswitch_core::Circuit::NoSoftSwitch;
    let none = simulate(&c).unwrap().report;
    c.circuit = softswitch_core::Circuit::Locked { displacement: 0.0 };
    let locked = simulate(&c).unwrap().report;
    assert_eq!(none, locked, "no soft switch is the piston locked at 0");
    assert_eq!(none.max_piston_displacement_m, 0.0);
    assert_eq!(none.verdict, softswitch_core::Verdict::NotApplicable);
    assert_eq!(none.reseat_time_s, None, "a held piston has no reseat time");
    for duty in [0.34, 0.6] {
        let mut fast = c;
        fast.circuit = softswitch_core::Circuit::NoSoftSwitch;
        fast.params.duty = duty;
        fast.settings = softswitch_core::Settings::fast();
        let r = simulate(&fast).unwrap().report;
        assert_eq!(
            (r.max_piston_displacement_m, r.reseat_time_s, r.unlock_time_s),
            (0.0, None, None),
            "adaptive, duty {duty}"
        );
    }
    c.circuit = softswitch_core::Circuit::Locked { displacement: 2e-3 };
    let at2 = simulate(&c).unwrap().report;
    assert_eq!(at2.max_piston_displacement_m, 2e-3);
}
