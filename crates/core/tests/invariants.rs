//! Invariants of the model and the thesis solver: volume and energy balances, step-size
//! convergence, blow-up errors, and validation of every parameter range.
#![cfg(feature = "preset")]

use softswitch_core::components::body::Presence;
use softswitch_core::components::{SPOOL, node_slot};
use softswitch_core::keys::PARAM_SPECS;
use softswitch_core::params::Kind;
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
        let l = r.period.ledger;
        assert!(l.pump_j > 0.0);
        assert!(
            r.period.closure_error_fraction.abs() < 1e-3,
            "{name}: closure {:e} of pump energy",
            r.period.closure_error_fraction
        );
        assert!(l.valve_load_path_j >= 0.0 && l.valve_tank_port_j >= 0.0 && l.viscous_friction_j >= 0.0);
        assert!(l.piston_stops_j >= 0.0, "a stop never adds energy");
        assert!(r.period.efficiency > 0.0 && r.period.efficiency < 1.0, "{name}: {}", r.period.efficiency);
        assert!(r.period.efficiency_absolute > 0.0 && r.period.efficiency_absolute < 1.0);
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
    let d = (coarse.period.efficiency - fine.period.efficiency).abs();
    assert!(d < 2e-3, "efficiency {} vs {} at dt/2", coarse.period.efficiency, fine.period.efficiency);
    assert!((coarse.period.flow_duty - fine.period.flow_duty).abs() < 2e-3);
    assert_eq!(coarse.period.period_steps * 2, fine.period.period_steps);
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

/// The key table, made of every component file's own rows: each key appears once, and each
/// row's accessors read and write its own field only (setting a key changes no other key's
/// value), so no row moved into a component file lost or borrowed a field.
#[test]
fn every_key_is_once_in_the_table_and_writes_its_own_field() {
    let keys: std::collections::BTreeSet<&str> = PARAM_SPECS.iter().map(|s| s.key).collect();
    assert_eq!(keys.len(), PARAM_SPECS.len(), "a key appears twice");
    let base = Case::default();
    for p in PARAM_SPECS {
        let now = (p.get)(&base);
        let v = match p.kind {
            Kind::Bool => 1.0 - now,
            Kind::Integer => now + 1.0,
            Kind::Real => now * 1.5 + 1e-9,
        };
        let mut c = base;
        (p.set)(&mut c, v);
        assert_eq!((p.get)(&c), v, "{} reads back another value", p.key);
        let moved: Vec<&str> =
            PARAM_SPECS.iter().filter(|q| (q.get)(&c).to_bits() != (q.get)(&base).to_bits()).map(|q| q.key).collect();
        assert_eq!(moved, [p.key], "setting {} moved {moved:?}", p.key);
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
    assert_eq!(none.period.max_piston_displacement_m, 0.0);
    assert_eq!(none.period.verdict, softswitch_core::Verdict::NotApplicable);
    assert_eq!(none.period.reseat_time_s, None, "a held piston has no reseat time");
    for duty in [0.34, 0.6] {
        let mut fast = c;
        fast.circuit = softswitch_core::Circuit::NoSoftSwitch;
        fast.params.duty = duty;
        fast.settings = softswitch_core::Settings::fast();
        let r = simulate(&fast).unwrap().report;
        assert_eq!(
            (r.period.max_piston_displacement_m, r.period.reseat_time_s, r.period.unlock_time_s),
            (0.0, None, None),
            "adaptive, duty {duty}"
        );
    }
    c.circuit = softswitch_core::Circuit::Locked { displacement: 2e-3 };
    let at2 = simulate(&c).unwrap().report;
    assert_eq!(at2.period.max_piston_displacement_m, 2e-3);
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
            let l = r.period.ledger;
            eprintln!("{name} {solver:?}: closure {:+.3e} of pump energy", r.period.closure_error_fraction);
            assert!(l.pump_j > 0.0, "{name} {solver:?}");
            assert!(
                r.period.closure_error_fraction.abs() < 1e-3,
                "{name} {solver:?}: closure {:e} of pump energy",
                r.period.closure_error_fraction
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
            assert!(
                (r.period.efficiency > 0.0 || swallowed) && r.period.efficiency < 1.0,
                "{name} {solver:?}: {}",
                r.period.efficiency
            );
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
    assert_eq!(
        d.period.efficiency.to_bits(),
        s.period.efficiency.to_bits(),
        "dual {} vs soft-switch {}",
        d.period.efficiency,
        s.period.efficiency
    );
    assert_eq!(d.period.flow_duty.to_bits(), s.period.flow_duty.to_bits());
    assert_eq!(d.period.ledger, s.period.ledger);
    assert_eq!(d.periods_simulated, s.periods_simulated);
    // and the chamber does act at the preset's own spring pressure
    let acting = simulate(&case("dual.toml")).unwrap().report;
    assert!(acting.period.max_passive_displacement_m > 0.0 && acting.period.efficiency != s.period.efficiency);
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
            r.period.peak_switch_pressure_pa < 0.5 * none.period.peak_switch_pressure_pa,
            "{name}: peak {} against none's {}",
            r.period.peak_switch_pressure_pa,
            none.period.peak_switch_pressure_pa
        );
    }
    let (m, r) = run("relief.toml", None);
    let p = &m.case.params;
    let bound = p.tank_pressure + p.relief.crack_pressure + p.pump_flow / p.relief.gain;
    assert!(
        r.period.peak_switch_pressure_pa <= bound,
        "relief: peak {} above {bound}",
        r.period.peak_switch_pressure_pa
    );
    assert!(load_open_plateau(&m) < p.tank_pressure + p.relief.crack_pressure, "relief open at the load-open level");
    assert!(r.period.ledger.relief_valve_j > 0.0);
    let (m, r) = run("passive.toml", None);
    let seat = m.case.params.tank_pressure + m.case.params.passive.spring_pressure;
    assert!(load_open_plateau(&m) < seat, "passive: off its seat at the load-open level");
    assert!(
        r.period.max_passive_displacement_m > 0.0 && !r.period.passive_hits_stop,
        "passive: {}",
        r.period.max_passive_displacement_m
    );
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
    let s2 = r.period.second_switch.expect("the twin reports its second switch");
    assert!(r.period.closure_error_fraction.abs() < 1e-3);
    assert!(s2.max_displacement_m > 0.0, "the second switch moves: {s2:?}");
    // a circuit with one switch has no second report
    assert!(simulate(&case("optimized.toml")).unwrap().report.period.second_switch.is_none());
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
                let l = r.period.ledger;
                let what = format!("{name} {set:?} {solver:?}");
                eprintln!("{what}: closure {:+.3e} of pump energy", r.period.closure_error_fraction);
                assert!(
                    r.period.closure_error_fraction.abs() < 1e-3,
                    "{what}: closure {:e}",
                    r.period.closure_error_fraction
                );
                assert_eq!(l.pump_leakage_j > 0.0, c.params.rig.pump_leakage > 0.0, "{what}: {l:?}");
                assert!(r.period.efficiency > 0.0 && r.period.efficiency < 1.0, "{what}: {}", r.period.efficiency);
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
    let off = [
        "hose_volume_cm3=0",
        "hose_wall_modulus_gpa=0",
        "pump_outlet_volume_cm3=0",
        "pump_leakage_lpm_mpa=0",
        "check_valve_flow_force_coefficient=0",
        "load_line=false",
        "spool_flow_force_coefficient=0",
    ];
    preset::apply_overrides(&mut zero, &off.map(String::from)).unwrap();
    let (a, b) = (Model::new(&base).unwrap(), Model::new(&zero).unwrap());
    assert_eq!(a.c.system, b.c.system);
    assert_eq!(a.c.roles, b.c.roles);
    assert_eq!(a.initial_state(), b.initial_state());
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

/// The discs' flow force (docs/model.md "Flow forces on the check-valve discs"), K_f = 0.72: the
/// same system as the thesis' but for the two discs, which carry the force with gain
/// K_f Cd pi d / m and their own cracking pressure; both discs of `twin`'s second switch too.
#[test]
fn disc_flow_force_is_on_the_discs_alone() {
    use softswitch_core::components::body::Kind as BodyKind;
    for name in ["baseline.toml", "twin.toml"] {
        let base = case(name);
        let mut on = base;
        preset::apply_overrides(&mut on, &["check_valve_flow_force_coefficient=0.72".to_string()]).unwrap();
        let (a, b) = (Model::new(&base).unwrap(), Model::new(&on).unwrap());
        let (s0, s1) = (a.system(), b.system());
        assert_eq!(s0.nodes(), s1.nodes());
        assert_eq!(s0.restrictions(), s1.restrictions());
        let mut discs = 0;
        for (b0, b1) in s0.bodies().iter().zip(s1.bodies()) {
            assert_eq!(b0.flow_force, None);
            let mut stripped = *b1;
            stripped.flow_force = None;
            assert_eq!(*b0, stripped, "{name}: {}", b0.name);
            if b1.kind == BodyKind::Disc {
                discs += 1;
                let cv = if b1.key.starts_with("load") { on.params.load_cv } else { on.params.tank_cv };
                let f = b1.flow_force.unwrap_or_else(|| panic!("{name}: {} has no flow force", b1.name));
                let gain = 0.72 * on.params.discharge_coefficient * core::f64::consts::PI * cv.diameter / cv.mass;
                assert!((f.gain_over_mass - gain).abs() <= 1e-12 * gain, "{name}: {}", b1.name);
                assert_eq!(f.crack, cv.crack_pressure);
            } else {
                assert_eq!(b1.flow_force, None, "{name}: {}", b1.name);
            }
        }
        assert_eq!(discs, if name == "twin.toml" { 4 } else { 2 }, "{name}");
    }
    let mut bad = case("baseline.toml");
    let err = preset::apply_overrides(&mut bad, &["check_valve_flow_force_coefficient=2.5".to_string()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("check_valve_flow_force_coefficient") && err.contains('2'), "{err}");
}

/// With the flow force on, each disc opens less at the same pressure drop. Held at a constant
/// drop above cracking, the force balance is a lightly damped linear oscillator about
/// x* = (dP - P_crack) A_d / (k + K_f Cd pi d (dP - P_crack)), below the thesis'
/// (dP - P_crack) A_d / k: at x* the model's acceleration is zero, and released from its seat the
/// disc, stepped with the model's own force balance and stops, swings up to just under 2 x*.
/// At a drop well past full lift both sit on the stop; a seated disc feels no flow force.
#[test]
fn disc_flow_force_lowers_the_lift_at_a_given_pressure_drop() {
    use softswitch_core::components::body::apply_stops;
    use softswitch_core::components::{PORTS, Port};
    let base = case("baseline.toml");
    let thesis = Model::new(&base).unwrap();
    // (largest lift within 10 ms of release from the seat, x*) at K_f and dP - P_crack
    let lift_at = |k_f: f64, disc: usize, over_crack: f64| -> (f64, f64) {
        let mut c = base;
        preset::apply_overrides(&mut c, &[format!("check_valve_flow_force_coefficient={k_f}")]).unwrap();
        let m = Model::new(&c).unwrap();
        let body = m.system().bodies[disc];
        let cv = if body.key.starts_with("load") { c.params.load_cv } else { c.params.tank_cv };
        let mut p = [0.0; PORTS];
        // the back volume (node 1) against the load or the tank line
        let (front, rear) = (body.front.ix(), body.rear.ix());
        p[rear] = if body.rear == Port::LOAD { c.params.load_pressure } else { 1e6 };
        p[front] = p[rear] + cv.crack_pressure + over_crack;
        let seated = body.acceleration(&p, 0.0, 0.0);
        assert_eq!(seated, thesis.system().bodies[disc].acceleration(&p, 0.0, 0.0), "no flow force on the seat");
        let g = k_f * c.params.discharge_coefficient * core::f64::consts::PI * cv.diameter;
        let x_star = over_crack * cv.face_area / (cv.spring_rate + g * over_crack);
        if x_star < body.travel {
            let a = body.acceleration(&p, x_star, 0.0);
            assert!(a.abs() <= 1e-9 * seated.abs(), "{}: acceleration {a} at x*, {seated} on the seat", body.name);
        }
        let (mut x, mut v, mut max, dt) = (0.0f64, 0.0, 0.0f64, 1e-7);
        for _ in 0..100_000 {
            v += body.acceleration(&p, x, v) * dt;
            (x, v, _) = apply_stops(x + v * dt, v, body.travel);
            max = max.max(x);
        }
        (max, x_star)
    };
    let (_, load_disc) = thesis.c.roles.load_cv.unwrap();
    let (_, tank_disc) = thesis.c.roles.tank_cv.unwrap();
    for disc in [load_disc, tank_disc] {
        let b = thesis.system().bodies[disc];
        // 1.5 kPa over cracking: both discs swing to mid-lift
        let lifts = [0.0, 0.72, 2.0].map(|k_f| lift_at(k_f, disc, 1.5e3));
        eprintln!("{}: largest lift at 1.5 kPa over cracking (K_f 0 / 0.72 / 2): {lifts:?}", b.name);
        for (max, x_star) in lifts {
            assert!(max < b.travel, "{}: {max}", b.name);
            assert!(
                max <= 2.0 * x_star * (1.0 + 1e-6) && max >= 1.95 * x_star,
                "{}: {max} against x* {x_star}",
                b.name
            );
        }
        assert!(lifts[1].0 < 0.99 * lifts[0].0 && lifts[2].0 < 0.99 * lifts[1].0, "{}: {lifts:?}", b.name);
        // 1 MPa over cracking: on the stop with or without
        assert_eq!(lift_at(0.0, disc, 1e6).0, b.travel, "{}", b.name);
        assert_eq!(lift_at(2.0, disc, 1e6).0, b.travel, "{}", b.name);
    }
}

/// The flow force is internal to the valve, between the jet and the disc: the discs displace no
/// volume and their mechanics are outside the ledger (as the thesis' energy analysis leaves
/// them), so the ledger closes as before, with both solvers, on the baseline, the locked
/// control case and `twin`; the option does change the soft switch runs (the discs' lifts feed
/// the check valves' flows) and leaves the locked case's bits alone (its discs stay seated).
#[test]
fn energy_ledger_closes_with_the_disc_flow_force_on() {
    for name in ["baseline.toml", "control.toml", "twin.toml"] {
        for solver in [Solver::Euler, Solver::Adaptive] {
            let mut off = case(name);
            if solver == Solver::Adaptive {
                off.settings = softswitch_core::Settings::fast();
            }
            let r0 = simulate(&off).unwrap().report;
            for k_f in ["0.72", "2"] {
                let mut c = off;
                preset::apply_overrides(&mut c, &[format!("check_valve_flow_force_coefficient={k_f}")]).unwrap();
                let r = simulate(&c).unwrap().report;
                let what = format!("{name} K_f={k_f} {solver:?}");
                eprintln!(
                    "{what}: closure {:+.3e}, efficiency {:.5} (off {:.5}), peak {:.4e} Pa (off {:.4e})",
                    r.period.closure_error_fraction,
                    r.period.efficiency,
                    r0.period.efficiency,
                    r.period.peak_switch_pressure_pa,
                    r0.period.peak_switch_pressure_pa
                );
                assert!(
                    r.period.closure_error_fraction.abs() < 1e-3,
                    "{what}: closure {:e}",
                    r.period.closure_error_fraction
                );
                assert!(r.period.efficiency > 0.0 && r.period.efficiency < 1.0, "{what}: {}", r.period.efficiency);
                assert!(r.steady_state_reached, "{what}");
                if name == "control.toml" {
                    // the piston locked at 0 seals the back volume: the discs never leave their
                    // seats, where the flow force is exactly zero, so the run keeps its bits
                    assert_eq!(r.period.efficiency.to_bits(), r0.period.efficiency.to_bits(), "{what}");
                    assert_eq!(
                        r.period.peak_switch_pressure_pa.to_bits(),
                        r0.period.peak_switch_pressure_pa.to_bits(),
                        "{what}"
                    );
                } else {
                    assert_ne!(
                        r.period.efficiency.to_bits(),
                        r0.period.efficiency.to_bits(),
                        "{what}: the option changed nothing"
                    );
                }
            }
        }
    }
}

/// Rig option `load_line` (docs/model.md "Rig load line"): off (the default, or its keys set to
/// other values while it is off) the system is the thesis' fixed load port, bit for bit; on, it
/// adds one node (line oil plus the accumulator's gas) after every other, moves every
/// restriction and disc that ended at the load port onto it, and adds the load relief valve to
/// tank, whose line is the delivered `Load` line; out-of-range keys name themselves.
#[test]
fn the_load_line_is_one_node_and_one_relief_valve_and_off_is_the_thesis_model() {
    use softswitch_core::components::volume::Compliance;
    use softswitch_core::components::{Law, Line, Port, Restriction};
    for name in ["baseline.toml", "control.toml", "twin.toml", "check-valve.toml", "accumulator.toml"] {
        let base = case(name);
        let mut sized = base;
        // its sizing keys alone change nothing while it is off
        let sizing = [
            "load_line_volume_cm3=250",
            "load_accumulator_precharge_mpa=3",
            "load_accumulator_volume_l=2",
            "load_accumulator_exponent=1",
            "load_relief_gain_lpm_mpa=5",
        ];
        preset::apply_overrides(&mut sized, &sizing.map(String::from)).unwrap();
        let (a, b) = (Model::new(&base).unwrap(), Model::new(&sized).unwrap());
        assert_eq!(a.c.system, b.c.system, "{name}");
        assert_eq!(a.c.roles.load_line, None);
        let mut on = base;
        preset::apply_overrides(&mut on, &["load_line=true".to_string()]).unwrap();
        let m = Model::new(&on).unwrap();
        let (s0, s1) = (&a.c.system, &m.c.system);
        assert_eq!(s1.n_nodes, s0.n_nodes + 1, "{name}");
        assert_eq!(&s1.nodes()[..s0.n_nodes], s0.nodes(), "{name}: the other nodes are unchanged");
        let n = m.c.roles.load_line.expect("a load-line node");
        assert_eq!(n, s0.n_nodes, "{name}: the load line is the last node");
        let node = s1.nodes()[n];
        assert_eq!((node.key, node.base), ("load_line", 100e-6));
        let p = &on.params;
        match node.law {
            Compliance::GasCharged(g) => {
                assert_eq!(g.precharge, p.atmospheric_pressure + 4.27e6);
                assert_eq!(g.volume, 1.0e-3);
            }
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(m.initial_state().y[node_slot(n)], p.load_pressure, "{name}: starts at the load pressure");
        let ll = Port::node(n);
        // nothing ends at the fixed load port any more; what did ends at the node
        assert_eq!(s1.n_restrictions, s0.n_restrictions + 1, "{name}");
        for (r0, r1) in s0.restrictions().iter().zip(s1.restrictions()) {
            let ((f0, t0), (f1, t1)) = (r0.ports(), r1.ports());
            assert_eq!(f0, f1, "{name}");
            assert_eq!(t1, if t0 == Port::LOAD { ll } else { t0 }, "{name}");
            assert_eq!(r0.delivers(), r1.delivers(), "{name}: the same load volumes are counted");
        }
        for (b0, b1) in s0.bodies().iter().zip(s1.bodies()) {
            assert_eq!(b1.rear, if b0.rear == Port::LOAD { ll } else { b0.rear }, "{name}: {}", b0.name);
        }
        let relief = s1.restrictions()[m.c.roles.load_relief.expect("a load relief valve")];
        assert_eq!(relief.ports(), (ll, Port::TANK));
        assert_eq!(relief.line(), Line::Load);
        match relief {
            Restriction::Relief(r) => {
                assert_eq!(r.crack, p.load_pressure - p.tank_pressure, "{name}: cracks at the load pressure");
                assert!((r.gain - 50e-3 / 60.0 / 1e6).abs() < 1e-9 * r.gain);
            }
            other => panic!("{name}: {other:?}"),
        }
        // no gas: the line's oil alone
        let mut oil = on;
        preset::apply_overrides(&mut oil, &["load_accumulator_volume_l=0".to_string()]).unwrap();
        assert_eq!(Model::new(&oil).unwrap().c.system.nodes()[n].law, Compliance::Oil);
    }
    // out-of-range values name the key and its range; a bool takes only true or false
    for (set, key, range) in [
        ("load_relief_gain_lpm_mpa=0", "load_relief_gain_lpm_mpa", "100000"),
        ("load_relief_gain_lpm_mpa=-5", "load_relief_gain_lpm_mpa", "100000"),
        ("load_line_volume_cm3=0", "load_line_volume_cm3", "100000"),
        ("load_accumulator_precharge_mpa=101", "load_accumulator_precharge_mpa", "100"),
        ("load_accumulator_volume_l=-1", "load_accumulator_volume_l", "1000"),
        ("load_accumulator_exponent=3", "load_accumulator_exponent", "2"),
        ("load_line=1", "load_line", "true"),
    ] {
        let mut c = case("baseline.toml");
        let err = preset::apply_overrides(&mut c, &[set.to_string()]).unwrap_err().to_string();
        assert!(err.contains(key) && err.contains(range), "{set}: {err}");
    }
}

/// The ledger with the load line on closes within 0.1 % of the pump energy on both solvers and
/// every kind of circuit that ends at the load (the valve path with a free, locked or second
/// soft switch, the check-valve circuit, the accumulator circuit with four nodes): the relief
/// valve's (P_L - P_tank) Q is the delivered line, the restrictions into the line book only
/// their throttling (the back check valve's delivered line is 0), and the line's stored energy
/// is in `stored_change_j`.
#[test]
fn energy_ledger_closes_with_the_load_line_on() {
    for name in ["baseline.toml", "control.toml", "twin.toml", "check-valve.toml", "accumulator.toml"] {
        for solver in [Solver::Euler, Solver::Adaptive] {
            let mut c = case(name);
            if solver == Solver::Adaptive {
                c.settings = softswitch_core::Settings::fast();
            }
            let off = simulate(&c).unwrap().report;
            preset::apply_overrides(&mut c, &["load_line=true".to_string()]).unwrap();
            let r = simulate(&c).unwrap().report;
            let l = r.period.ledger;
            let what = format!("{name} {solver:?}");
            let ll = r.period.load_line.expect("the load line's figures");
            eprintln!(
                "{what}: closure {:+.3e}, efficiency {:.5} (off {:.5}), mean P_L {:.5} MPa, ripple {:.2} kPa, periods {} (off {})",
                r.period.closure_error_fraction,
                r.period.efficiency,
                off.period.efficiency,
                ll.mean_pressure_pa * 1e-6,
                ll.ripple_pa * 1e-3,
                r.periods_simulated,
                off.periods_simulated
            );
            assert!(
                r.period.closure_error_fraction.abs() < 1e-3,
                "{what}: closure {:e}",
                r.period.closure_error_fraction
            );
            assert_eq!(l.load_via_back_cv_j, 0.0, "{what}");
            assert!(l.load_j > 0.0 && l.valve_load_path_j > 0.0, "{what}: {l:?}");
            assert_eq!(r.period.efficiency, l.load_j / l.pump_j, "{what}");
            assert!(r.period.efficiency > 0.0 && r.period.efficiency < 1.0, "{what}: {}", r.period.efficiency);
            assert!(r.steady_state_reached, "{what}");
            assert!(off.period.load_line.is_none(), "{what}");
        }
    }
}

/// The load line's physics on the baseline: the relief valve's law is linear and it stays open
/// all period, so the line's mean pressure is the load pressure plus the mean relief flow over
/// K (the override); the relief valve passes, over a steady period, what the valve and the back
/// check valve fed the line; and the accumulator's gas holds the ripple well below what the
/// line's oil alone lets through. With the instruments on and ideal, the gear meter reads the
/// relief valve's volume.
#[test]
fn the_load_line_sits_at_the_load_pressure_plus_the_override_and_the_gas_smooths_it() {
    let mut c = case("baseline.toml");
    preset::apply_overrides(&mut c, &["load_line=true".to_string()]).unwrap();
    let r = simulate(&c).unwrap().report;
    let ll = r.period.load_line.unwrap();
    let p = &c.params;
    let k = p.rig.load_line.relief_gain;
    let mean_q = ll.volume_relief_m3 / p.period;
    let override_pa = mean_q / k;
    assert!(ll.min_pressure_pa > p.load_pressure, "the relief valve stays open: {ll:?}");
    let expected = p.load_pressure + override_pa;
    assert!(
        (ll.mean_pressure_pa - expected).abs() < 1e-3 * override_pa,
        "mean P_L {} against P_load + Q/K = {expected} (override {override_pa} Pa)",
        ll.mean_pressure_pa
    );
    // the override is the few tens of kPa of a stiff relief valve
    assert!(override_pa > 5e3 && override_pa < 100e3, "{override_pa}");
    // mass balance over the steady period: in through the valve and the back check valve, out
    // through the relief valve (the line's stored volume returns to where it was)
    let fed = r.period.volume_load_m3 + r.period.volume_back_to_load_m3;
    assert!((ll.volume_relief_m3 - fed).abs() < 1e-3 * fed, "relief {} against fed {fed}", ll.volume_relief_m3);
    // no gas: the line's oil alone follows each pulse
    let mut oil = c;
    preset::apply_overrides(&mut oil, &["load_accumulator_volume_l=0".to_string()]).unwrap();
    let ro = simulate(&oil).unwrap().report.period.load_line.unwrap();
    eprintln!("ripple with 1 L of gas {:.2} kPa, oil alone {:.2} kPa", ll.ripple_pa * 1e-3, ro.ripple_pa * 1e-3);
    assert!(ll.ripple_pa < 0.5 * ro.ripple_pa, "gas {} against oil alone {}", ll.ripple_pa, ro.ripple_pa);
    // the gear meter (ideal) reads the relief valve's volume, downstream of the accumulator
    let mut inst = c;
    let ideal = [
        "instrument=true",
        "gear_meter_time_constant_ms=0",
        "gear_meter_min_flow_lpm=0",
        "transducer_resolution_mpa=0",
        "transducer_bandwidth_hz=1e7",
        "coriolis_time_constant_ms=0",
    ];
    preset::apply_overrides(&mut inst, &ideal.map(String::from)).unwrap();
    let ri = simulate(&inst).unwrap().report;
    let m = ri.period.as_measured.unwrap();
    let lli = ri.period.load_line.unwrap();
    assert!(
        (m.volume_load_m3 - lli.volume_relief_m3).abs() < 1e-2 * lli.volume_relief_m3,
        "gear meter {} against the relief valve's {}",
        m.volume_load_m3,
        lli.volume_relief_m3
    );
    assert!(
        (m.efficiency - ri.period.efficiency).abs() < 5e-3,
        "as measured {} against {}",
        m.efficiency,
        ri.period.efficiency
    );
}

/// The driven spool (docs/model.md "Driven spool and spool flow forces") is massless and its
/// motion is imposed by its actuator, so the flow force's work goes to the actuator, not the
/// fluid: the hydraulic ledger keeps its lines and still closes against the pump, on the
/// soft switch, the locked control case and `twin`, at a drive of tens of newtons and at one the
/// flow force overwhelms for part of the period (5 N on the control case), with the thesis Euler
/// solver and with the adaptive solver (which steps the spool as a state).
#[test]
fn energy_ledger_closes_with_the_driven_spool() {
    for (name, drive) in [("baseline.toml", "20"), ("control.toml", "20"), ("control.toml", "5"), ("twin.toml", "50")] {
        for solver in [Solver::Euler, Solver::Adaptive] {
            let mut off = case(name);
            off.settings.solver = solver;
            let r0 = simulate(&off).unwrap().report;
            let mut c = off;
            let sets = [
                "spool_flow_force_coefficient=0.72".to_string(),
                format!("spool_drive_force_tank_n={drive}"),
                format!("spool_drive_force_load_n={drive}"),
            ];
            preset::apply_overrides(&mut c, &sets).unwrap();
            let r = simulate(&c).unwrap_or_else(|e| panic!("{name} {solver:?}: {e}")).report;
            let what = format!("{name} at {drive} N, {solver:?}");
            eprintln!(
                "{what}: closure {:+.3e} (off {:+.3e}), efficiency {:.5} (off {:.5}), stall {:e} s",
                r.period.closure_error_fraction,
                r0.period.closure_error_fraction,
                r.period.efficiency,
                r0.period.efficiency,
                r.period.spool.map_or(0.0, |s| s.stall_time_s)
            );
            assert!(
                r.period.closure_error_fraction.abs() < 1e-3,
                "{what}: closure {:e}",
                r.period.closure_error_fraction
            );
            assert!(r.period.spool.is_some(), "{what}");
            assert_ne!(
                r.period.efficiency.to_bits(),
                r0.period.efficiency.to_bits(),
                "{what}: the option changed nothing"
            );
        }
    }
}
