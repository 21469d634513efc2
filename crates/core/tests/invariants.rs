//! Invariants of the model and the thesis solver: volume and energy balances, step-size
//! convergence, blow-up errors, and validation of every parameter range.
#![cfg(feature = "preset")]

use softswitch_core::circuit::Presence;
use softswitch_core::components::{SPOOL, node_slot};
use softswitch_core::params::{Kind, PARAM_SPECS};
use softswitch_core::simulate::{Clock, Observer, Sample, simulate, simulate_with};
use softswitch_core::solver::euler;
use softswitch_core::{Case, Error, Model, Solver, preset};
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
    assert_eq!(model.system().n_nodes, 2);
    for n in 0..150_000u64 {
        let out = euler::step(&model, clock.phase(n), dt, &y);
        let next = out.next;
        let mut at = y;
        at.y[SPOOL] = next.y[SPOOL];
        let flows = model.eval(&at).flows;
        let q = model.net_inflows(&flows, &next);
        let v = model.volumes(&next);
        let b = model.bulk_moduli(&y);
        assert!(!out.clamped, "baseline does not cavitate");
        for i in 0..2 {
            inflow[i] += q[i] * dt;
            stored[i] += v[i] / b[i] * (next.y[node_slot(i)] - y.y[node_slot(i)]);
            scale[i] += (q[i] * dt).abs();
        }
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
            assert!(state.state.y[node_slot(0)] > c.params.pressure_limit);
            let msg = simulate(&c).unwrap_err().to_string();
            assert!(msg.contains("t = ") && msg.contains("p_switch") && msg.contains("x_piston"), "{msg}");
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

/// The ledger closes within 0.1 % of pump energy for every simulated architecture, with both
/// solvers: on the five architecture presets (passive, dual, check-valve, relief, accumulator:
/// the new terms relief_valve_j, accumulator_inlet_j, the passive piston's friction, stops and
/// stored energy and the gas's stored energy active) and on the baseline with each circuit set
/// as `--set circuit=...` would (the accumulator there at Fig 3.13's precharge, below the load
/// pressure: it swallows the pump flow, efficiency about 0, tests/accumulator.rs).
#[test]
fn energy_ledger_closes_for_every_architecture_and_solver() {
    let mut runs: Vec<(String, Case)> = ["passive", "dual", "check-valve", "relief", "twin", "accumulator"]
        .into_iter()
        .map(|n| (n.to_string(), case(&format!("{n}.toml"))))
        .collect();
    for circuit in softswitch_core::Circuit::ALL {
        let mut c = case("baseline.toml");
        preset::apply_overrides(&mut c, &[format!("circuit={}", circuit.name())]).unwrap();
        runs.push((format!("baseline circuit={}", circuit.name()), c));
    }
    for (name, c) in runs {
        for solver in [Solver::Euler, Solver::Adaptive] {
            let mut c = c;
            if solver == Solver::Adaptive {
                c.settings = softswitch_core::Settings::fast();
            }
            let r = simulate(&c).unwrap().report;
            let l = r.ledger;
            eprintln!("{name} {solver:?}: closure {:+.3e} of pump energy", r.closure_error_fraction);
            assert!(l.pump_j > 0.0, "{name} {solver:?}");
            assert!(
                r.closure_error_fraction.abs() < 1e-3,
                "{name} {solver:?}: closure {:e} of pump energy",
                r.closure_error_fraction
            );
            assert!(l.relief_valve_j >= 0.0 && l.viscous_friction_j >= 0.0 && l.piston_stops_j >= 0.0);
            assert_eq!(
                l.relief_valve_j > 0.0,
                c.circuit == softswitch_core::Circuit::Relief,
                "{name} {solver:?}: relief {}",
                l.relief_valve_j
            );
            assert_eq!(
                l.accumulator_inlet_j > 0.0,
                c.circuit == softswitch_core::Circuit::Accumulator,
                "{name} {solver:?}: accumulator inlet {}",
                l.accumulator_inlet_j
            );
            let swallowed = name == "baseline circuit=accumulator";
            assert!((r.efficiency > 0.0 || swallowed) && r.efficiency < 1.0, "{name} {solver:?}: {}", r.efficiency);
            assert!(r.steady_state_reached, "{name} {solver:?}");
        }
    }
}

/// Records the largest |x| and |v| of the passive piston at every Euler step.
struct PassiveSlots(f64);

impl Observer for PassiveSlots {
    fn observe(&mut self, s: &Sample) {
        if let Some(i) = s.model.c.roles.passive {
            let ix = s.model.system().body_slot(i);
            self.0 = self.0.max(s.state.y[ix].abs()).max(s.state.y[ix + 1].abs());
        }
    }
}

/// The Euler step's loop over the bodies (section 2.3 order, every body of the system): where
/// the passive chamber is absent it is not in the system (no slots: the state is two shorter);
/// where it is present but its spring pressure is the 100 MPa maximum, it never leaves its seat
/// (the stop clamps it back to 0 each step), and `dual` is then bit for bit `soft-switch`: the
/// component adds nothing when inactive.
#[test]
fn an_inactive_passive_chamber_adds_nothing_to_the_euler_step() {
    for circuit in softswitch_core::Circuit::ALL {
        let mut c = case("baseline.toml");
        c.circuit = circuit;
        c.settings.max_periods = 2;
        let out = simulate(&c).unwrap();
        let model = Model::new(&c).unwrap();
        let has = circuit.components().passive_piston != Presence::Absent;
        assert_eq!(model.c.roles.passive.is_some(), has, "{}", circuit.name());
        // the accumulator adds a node (one pressure) to the layout, a second switch a node and
        // three bodies, the passive chamber one body
        let comps = circuit.components();
        let extra = comps.accumulator as usize + 7 * comps.second_switch as usize;
        assert_eq!(out.final_state.len, if has { 11 } else { 9 } + extra, "{}", circuit.name());
        assert_eq!(out.final_state.len, model.len(), "{}", circuit.name());
    }
    let mut soft = case("baseline.toml");
    soft.circuit = softswitch_core::Circuit::SoftSwitch;
    let mut dual = case("dual.toml");
    preset::apply_overrides(&mut dual, &["passive_spring_pressure_mpa=100".to_string()]).unwrap();
    assert_eq!(dual.circuit, softswitch_core::Circuit::Dual);
    let mut obs = PassiveSlots(0.0);
    let d = simulate_with(&dual, &mut obs).unwrap().report;
    let s = simulate(&soft).unwrap().report;
    assert_eq!(obs.0, 0.0, "the passive piston left its seat");
    assert_eq!(d.efficiency.to_bits(), s.efficiency.to_bits(), "dual {} vs soft-switch {}", d.efficiency, s.efficiency);
    assert_eq!(d.flow_duty.to_bits(), s.flow_duty.to_bits());
    assert_eq!(d.ledger, s.ledger);
    assert_eq!(d.periods_simulated, s.periods_simulated);
    // and the chamber does act at the preset's own spring pressure
    let acting = simulate(&case("dual.toml")).unwrap().report;
    assert!(acting.max_passive_displacement_m > 0.0 && acting.efficiency != s.efficiency);
}

/// The switched-volume pressure at which the load path passes the whole pump flow with the load
/// port fully open (spool at the load end of its stroke, Eq 2.5): the level the switched volume
/// holds while the load port is open, found by bisection on the model's own flows (Eq 2.16).
fn load_open_plateau(model: &Model) -> f64 {
    let mut y = model.initial_state();
    y.y[SPOOL] = 0.0;
    let p = &model.case.params;
    let (mut lo, mut hi) = (p.tank_pressure, 10.0 * (p.load_pressure + p.load_line_crack));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        y.y[node_slot(0)] = mid;
        let q = model.eval(&y).flows[model.c.roles.load_path];
        if q > p.pump_flow {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// The new components on their presets do what their sizing says (docs/model.md, circuit
/// architectures), against `none` at the same point (adaptive solver):
/// - relief: the switched pressure never rises past cracking plus the pump flow over the gain
///   (there the relief valve alone takes all the pump flow, so dP_switch/dt < 0, Eq 2.12), and
///   the valve is shut at the load-open level;
/// - passive: the spring pressure is above the load-open level (seated while the load port is
///   open), the chamber moves on the transition spike, and does not reach its stop;
/// - check-valve and each of the three cut the peak of `none` (Fig 4.13's spike).
#[test]
fn each_component_does_what_it_is_sized_for() {
    let run = |name: &str, circuit: Option<softswitch_core::Circuit>| {
        let mut c = case(name);
        if let Some(k) = circuit {
            c.circuit = k;
        }
        c.settings = softswitch_core::Settings::fast();
        (Model::new(&c).unwrap(), simulate(&c).unwrap().report)
    };
    let (_, none) = run("baseline.toml", Some(softswitch_core::Circuit::NoSoftSwitch));
    for name in ["passive.toml", "dual.toml", "check-valve.toml", "relief.toml"] {
        let (_, r) = run(name, None);
        assert!(
            r.peak_switch_pressure_pa < 0.5 * none.peak_switch_pressure_pa,
            "{name}: peak {} against none's {}",
            r.peak_switch_pressure_pa,
            none.peak_switch_pressure_pa
        );
    }
    let (m, r) = run("relief.toml", None);
    let p = &m.case.params;
    let bound = p.tank_pressure + p.relief.crack_pressure + p.pump_flow / p.relief.gain;
    assert!(r.peak_switch_pressure_pa <= bound, "relief: peak {} above {bound}", r.peak_switch_pressure_pa);
    assert!(load_open_plateau(&m) < p.tank_pressure + p.relief.crack_pressure, "relief open at the load-open level");
    assert!(r.ledger.relief_valve_j > 0.0);
    let (m, r) = run("passive.toml", None);
    let seat = m.case.params.tank_pressure + m.case.params.passive.spring_pressure;
    assert!(load_open_plateau(&m) < seat, "passive: off its seat at the load-open level");
    assert!(r.max_passive_displacement_m > 0.0 && !r.passive_hits_stop, "passive: {}", r.max_passive_displacement_m);
}

/// The twin circuit is a second instance of the soft switch's components (no component of its
/// own): three nodes (the switched volume and a back volume per switch), two locking pistons
/// with two discs each, and the soft switch's five restrictions twice; its layout follows the
/// lists. Its second switch is sized by its own keys, and the report judges both switches.
#[test]
fn twin_is_two_instances_of_the_soft_switch() {
    use softswitch_core::components::body::Kind;
    let c = case("twin.toml");
    let model = Model::new(&c).unwrap();
    let sys = model.system();
    assert_eq!(sys.n_nodes, 3);
    let kinds: Vec<Kind> = sys.bodies().iter().map(|b| b.kind).collect();
    assert_eq!(kinds, [Kind::LockingPiston, Kind::Disc, Kind::Disc, Kind::LockingPiston, Kind::Disc, Kind::Disc]);
    assert_eq!(sys.n_restrictions, 3 + 2 * 5);
    assert_eq!(model.len(), 1 + 3 + 2 * 6);
    // the second piston carries the switch2_* sizing, the first its own
    let (first, second) = (&sys.bodies[0], &sys.bodies[3]);
    assert_eq!(first.dynamics.preload_over_mass * first.mass, c.params.preload);
    assert!((second.dynamics.preload_over_mass * second.mass - c.params.switch2.preload).abs() < 1e-12);
    assert_ne!(c.params.preload, c.params.switch2.preload);
    // each back volume is its own node, and each lock port edge its own piston's unlock point
    assert_eq!(second.rear, softswitch_core::components::Port::node(2));
    let x2 = sys.body_slot(3);
    assert_eq!(sys.edge_of(x2), Some(c.params.switch2.over(&c.params).unlock_distance()));
    let r = simulate(&c).unwrap().report;
    let s2 = r.second_switch.expect("the twin reports its second switch");
    assert!(r.closure_error_fraction.abs() < 1e-3);
    assert!(s2.max_displacement_m > 0.0, "the second switch moves: {s2:?}");
    // a circuit with one switch has no second report
    assert!(simulate(&case("optimized.toml")).unwrap().report.second_switch.is_none());
}

/// The rig options (docs/model.md "Rig options") at the values of its table, each alone and all
/// together, on the baseline and the piston-locked control case, with both solvers: the ledger
/// still closes within 0.1 % of pump energy (the hose walls' compliance is in each node's V / M,
/// the stored-energy term), and the pump leakage's line is booked exactly when it is on.
#[test]
fn energy_ledger_closes_with_the_rig_options_on() {
    let hose = ["hose_volume_cm3=40", "hose_wall_modulus_gpa=0.5"];
    let pump = ["pump_outlet_volume_cm3=10", "pump_leakage_lpm_mpa=0.05"];
    let all = [hose[0], hose[1], pump[0], pump[1]];
    let options: [&[&str]; 3] = [&hose, &pump, &all];
    for name in ["baseline.toml", "control.toml"] {
        for set in options {
            for solver in [Solver::Euler, Solver::Adaptive] {
                let mut c = case(name);
                preset::apply_overrides(&mut c, &set.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap();
                if solver == Solver::Adaptive {
                    c.settings = softswitch_core::Settings::fast();
                }
                let r = simulate(&c).unwrap().report;
                let l = r.ledger;
                let what = format!("{name} {set:?} {solver:?}");
                eprintln!("{what}: closure {:+.3e} of pump energy", r.closure_error_fraction);
                assert!(r.closure_error_fraction.abs() < 1e-3, "{what}: closure {:e}", r.closure_error_fraction);
                assert_eq!(l.pump_leakage_j > 0.0, c.params.rig.pump_leakage > 0.0, "{what}: {l:?}");
                assert!(r.efficiency > 0.0 && r.efficiency < 1.0, "{what}: {}", r.efficiency);
                assert!(r.steady_state_reached, "{what}");
            }
        }
    }
}

/// Every rig option at 0 (absent or set so) is the thesis model: the same system of components,
/// so every preset's arithmetic is unchanged (the goldens check the bits); and each option, on,
/// changes what it says it does and nothing else.
#[test]
fn rig_options_off_are_the_thesis_model() {
    use softswitch_core::components::volume::Compliance;
    use softswitch_core::components::{Law, Line};
    let base = case("baseline.toml");
    let mut zero = base;
    let off = ["hose_volume_cm3=0", "hose_wall_modulus_gpa=0", "pump_outlet_volume_cm3=0", "pump_leakage_lpm_mpa=0"];
    preset::apply_overrides(&mut zero, &off.map(String::from)).unwrap();
    let (a, b) = (Model::new(&base).unwrap(), Model::new(&zero).unwrap());
    assert_eq!(a.c.system, b.c.system);
    let mut on = base;
    let set =
        ["hose_volume_cm3=40", "hose_wall_modulus_gpa=0.5", "pump_outlet_volume_cm3=10", "pump_leakage_lpm_mpa=0.05"];
    preset::apply_overrides(&mut on, &set.map(String::from)).unwrap();
    let m = Model::new(&on).unwrap();
    let (s0, s1) = (&a.c.system, &m.c.system);
    let node = s1.nodes()[0];
    assert_eq!(node.base, s0.nodes()[0].base + 40e-6 + 10e-6);
    match node.law {
        Compliance::Walled(c) => assert!((c - 40e-6 / 0.5e9).abs() <= 1e-12 * c, "{c}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(s1.n_restrictions, s0.n_restrictions + 1);
    assert_eq!(s1.restrictions()[s1.n_restrictions - 1].line(), Line::PumpLeakage);
    assert_eq!(&s1.nodes()[1..], &s0.nodes()[1..]);
    // the walls' compliance adds to the oil's: C = V / beta_e + C_w at any pressure
    for p in [0.2e6, 2e6, 10e6] {
        let oil = node.bulk.at(p);
        let c = node.base / node.modulus(p);
        let expected = node.base / oil + 40e-6 / 0.5e9;
        assert!((c - expected).abs() <= 1e-12 * expected, "{p}: {c} against {expected}");
    }
    // an out-of-range key names itself and its range
    let mut bad = base;
    let err = preset::apply_overrides(&mut bad, &["pump_leakage_lpm_mpa=-1".to_string()]).unwrap_err().to_string();
    assert!(err.contains("pump_leakage_lpm_mpa") && err.contains("100"), "{err}");
}
