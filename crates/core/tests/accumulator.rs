//! The gas-charged accumulator (circuit `accumulator`, components/accumulator.rs): its ledger
//! closes, it does what presets/accumulator.toml sizes it for, and with the precharge at its
//! maximum it never takes oil and the circuit is very nearly `none` (the port's 1 cm^3 of oil
//! behind its inlet is all that differs).
#![cfg(feature = "preset")]

use softswitch_core::components::accumulator::LIFT_BAND;
use softswitch_core::components::node_slot;
use softswitch_core::keys::spec;
use softswitch_core::simulate::{Observer, Sample, simulate, simulate_with};
use softswitch_core::{Case, Circuit, Settings, Solver, preset};
use std::path::PathBuf;

fn case(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
    preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

fn with_solver(mut c: Case, solver: Solver) -> Case {
    if solver == Solver::Adaptive {
        c.settings = Settings::fast();
    } else {
        c.settings.solver = Solver::Euler;
    }
    c
}

/// The largest oil volume the gas yielded at any observed state, m^3, and the largest
/// accumulator pressure, Pa.
#[derive(Default)]
struct GasYield {
    volume: f64,
    pressure: f64,
}

impl Observer for GasYield {
    fn observe(&mut self, s: &Sample) {
        let sys = s.model.system();
        let n = s.model.c.roles.accumulator.expect("an accumulator");
        let p = s.state.y[node_slot(n)];
        if let softswitch_core::components::volume::Compliance::GasCharged(g) = sys.nodes()[n].law {
            self.volume = self.volume.max(g.fluid(p).0);
        }
        self.pressure = self.pressure.max(p);
    }
}

/// The ledger closes within 0.1 % of the pump energy (closure_error_fraction) on the preset with
/// both solvers, the inlet's throttling on its own line and the gas's stored energy in the
/// stored-change term (which a steady period returns to near zero).
#[test]
fn the_ledger_closes_on_the_accumulator_preset_with_both_solvers() {
    for solver in [Solver::Euler, Solver::Adaptive] {
        let c = with_solver(case("accumulator.toml"), solver);
        let r = simulate(&c).unwrap().report;
        let l = r.period.ledger;
        eprintln!(
            "{solver:?}: closure {:+.3e}, stored change {:+.3e} of pump, inlet {:.4} J",
            r.period.closure_error_fraction,
            l.stored_change_j / l.pump_j,
            l.accumulator_inlet_j
        );
        assert!(r.valid && r.steady_state_reached, "{solver:?}: {:?}", r.warnings);
        assert!(
            r.period.closure_error_fraction.abs() < 1e-3,
            "{solver:?}: closure {:e}",
            r.period.closure_error_fraction
        );
        assert!(l.accumulator_inlet_j > 0.0 && l.relief_valve_j == 0.0, "{solver:?}: {l:?}");
        assert!((l.stored_change_j / l.pump_j).abs() < 1e-3, "{solver:?}: stored change {}", l.stored_change_j);
    }
}

/// The preset's sizing: the gas yields oil in the spikes, at a pressure held near its precharge,
/// the spike stays well below `none`'s, and more reaches the load than without it.
#[test]
fn the_preset_accumulator_takes_the_spike() {
    let c = with_solver(case("accumulator.toml"), Solver::Adaptive);
    let mut obs = GasYield::default();
    let r = simulate_with(&c, &mut obs).unwrap().report;
    let none = simulate(&Case { circuit: Circuit::NoSoftSwitch, ..c }).unwrap().report;
    let p0 = c.params.atmospheric_pressure + c.params.accumulator.precharge;
    eprintln!(
        "gas yield {:.3} cm^3, peak P_acc {:.3} MPa (P0 {:.3}), peak P_switch {:.3} vs none {:.3} MPa, efficiency {:.4} vs {:.4}",
        obs.volume * 1e6,
        obs.pressure * 1e-6,
        p0 * 1e-6,
        r.period.peak_switch_pressure_pa * 1e-6,
        none.period.peak_switch_pressure_pa * 1e-6,
        r.period.efficiency,
        none.period.efficiency
    );
    assert!(obs.volume > 0.1e-6, "the gas barely yielded: {} m^3", obs.volume);
    // a litre of gas takes the spike's fraction of a cm^3 with its pressure held at the
    // precharge: within a few lift-off bands of it
    let w = LIFT_BAND * p0;
    assert!((obs.pressure - p0).abs() < 4.0 * w, "peak P_acc {} against P0 {p0} (band {w})", obs.pressure);
    assert!(r.period.peak_switch_pressure_pa < 0.5 * none.period.peak_switch_pressure_pa);
    assert!(
        r.period.efficiency > none.period.efficiency + 0.03,
        "{} vs none {}",
        r.period.efficiency,
        none.period.efficiency
    );
}

/// With the precharge at the top of its range (100 MPa, far above any spike) the gas never
/// yields (its volume is exactly 0 at every state, 50 lift-off bands below the precharge) and
/// the accumulator is its port's oil behind the inlet: the circuit gives very nearly `none`'s
/// results (not exactly: that 1 cm^3 of oil adds a few percent to the 30 cm^3 switched volume's
/// compliance through the inlet); with the port's oil at its smallest useful volume it is closer.
#[test]
fn at_the_maximum_precharge_the_accumulator_never_takes_oil_and_is_nearly_none() {
    let max = spec("accumulator_precharge_mpa").unwrap().max * 1e6;
    for solver in [Solver::Euler, Solver::Adaptive] {
        let mut c = with_solver(case("accumulator.toml"), solver);
        c.params.accumulator.precharge = max;
        let mut obs = GasYield::default();
        let r = simulate_with(&c, &mut obs).unwrap().report;
        let none = simulate(&Case { circuit: Circuit::NoSoftSwitch, ..c }).unwrap().report;
        let d_eff = r.period.efficiency - none.period.efficiency;
        let d_duty = r.period.flow_duty - none.period.flow_duty;
        let d_peak = r.period.peak_switch_pressure_pa / none.period.peak_switch_pressure_pa - 1.0;
        eprintln!(
            "{solver:?}: gas yield {} m^3, efficiency {:+.3e}, flow duty {:+.3e}, peak {:+.3e} (relative) against none, inlet {:.3e} J",
            obs.volume, d_eff, d_duty, d_peak, r.period.ledger.accumulator_inlet_j
        );
        assert_eq!(obs.volume, 0.0, "{solver:?}: the gas yielded");
        assert!(r.valid, "{solver:?}: {:?}", r.warnings);
        assert!(d_eff.abs() < 5e-3 && d_duty.abs() < 2e-3, "{solver:?}: efficiency {d_eff:+e}, flow duty {d_duty:+e}");
        assert!(d_peak.abs() < 0.05, "{solver:?}: peak {d_peak:+e}");
    }
}

/// Fig 3.13's own precharge (the default, 4.27 MPa) on the switched volume at the baseline
/// point sits below the load pressure: the gas takes the pump's flow before the switched volume
/// reaches the load, and empties it to tank in the tank phase, so nearly nothing reaches the
/// load: the pump's energy is throttled in the inlet and the tank port. This is why the preset's precharge sits above the load-open level.
#[test]
fn below_the_load_pressure_the_accumulator_swallows_the_pump_flow() {
    let mut c = with_solver(case("baseline.toml"), Solver::Adaptive);
    c.circuit = Circuit::Accumulator;
    let r = simulate(&c).unwrap().report;
    assert!(
        r.period.efficiency < 0.01 && r.period.flow_duty < 0.01,
        "efficiency {} flow duty {}",
        r.period.efficiency,
        r.period.flow_duty
    );
    // the pump's energy is throttled in and out of the accumulator: its inlet and the tank port
    let l = r.period.ledger;
    assert!(l.valve_tank_port_j + l.accumulator_inlet_j > 0.9 * l.pump_j, "{l:?}");
}
