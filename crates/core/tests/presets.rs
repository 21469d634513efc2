//! Every preset in `presets/` loads, validates and states what its header says.
#![cfg(feature = "preset")]

use softswitch_core::preset::{files_in, load};
use softswitch_core::{Circuit, Params};
use std::path::PathBuf;

fn preset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name)
}

#[test]
fn every_preset_loads() {
    let dir = preset("");
    let files = files_in(&dir).unwrap();
    for p in &files {
        load(p).unwrap_or_else(|e| panic!("{e}"));
    }
    assert_eq!(
        files.len(),
        25,
        "design, updated 1-3, baseline, control, ten cases, six architectures (passive, dual, check-valve, \
         relief, twin, accumulator), the optimised designs (nominal and robust) and the calibrated baseline"
    );
}

#[test]
fn design_preset_matches_design_params() {
    let p = load(&preset("design.toml")).unwrap().case.params;
    let d = Params::design();
    let (a, b) = (format!("{p:?}"), format!("{d:?}"));
    // values equal to rounding of the unit conversion
    for spec in softswitch_core::keys::PARAM_SPECS {
        let case_a = softswitch_core::Case { params: p, ..Default::default() };
        let case_b = softswitch_core::Case { params: d, ..Default::default() };
        let (x, y) = ((spec.get)(&case_a), (spec.get)(&case_b));
        assert!((x - y).abs() <= 1e-12 * y.abs().max(1e-30), "{}: {x} vs {y}\n{a}\n{b}", spec.key);
    }
}

#[test]
fn updated_model_3_and_cases() {
    let u3 = load(&preset("updated-3.toml")).unwrap().case.params;
    assert!((u3.unlock_distance() - 4.83e-3).abs() < 1e-9);
    assert!(u3.lock_port_series);
    assert_eq!(u3.tank_pressure, 827e3);
    let hi = load(&preset("unlock-high.toml")).unwrap().case.params;
    let lo = load(&preset("unlock-low.toml")).unwrap().case.params;
    assert!((hi.unlock_distance() - u3.unlock_distance() - 0.635e-3).abs() < 1e-12);
    assert!((u3.unlock_distance() - lo.unlock_distance() - 0.635e-3).abs() < 1e-12);
    let control = load(&preset("control.toml")).unwrap().case;
    assert_eq!(control.circuit, Circuit::Locked { displacement: 0.0 });
    let fh = load(&preset("flow-high.toml")).unwrap().case.params;
    assert_eq!(fh.tank_pressure, 1.03e6);
    assert_eq!(fh.duty, 0.58);
}

#[test]
fn a_preferred_solver_yields_to_the_preset_s_own_choice() {
    use softswitch_core::Solver;
    let base = load(&preset("baseline.toml")).unwrap();
    assert_eq!(base.case.settings.solver, Solver::Euler, "a preset alone runs the thesis solver");
    assert_eq!(base.case_preferring(Solver::Adaptive).settings.solver, Solver::Adaptive);
    let dir = std::env::temp_dir().join(format!("softswitch-prefer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("euler.toml");
    let text = format!("extends = {:?}\nsolver = \"euler\"\n", preset("baseline.toml").display().to_string());
    std::fs::write(&file, text).unwrap();
    let chosen = load(&file).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(chosen.case_preferring(Solver::Adaptive).settings.solver, Solver::Euler);
}

#[test]
fn architecture_presets_set_their_circuit_at_the_baseline_point() {
    let base = load(&preset("baseline.toml")).unwrap().case;
    for (name, circuit) in [
        ("passive.toml", Circuit::Passive),
        ("dual.toml", Circuit::Dual),
        ("check-valve.toml", Circuit::CheckValve),
        ("relief.toml", Circuit::Relief),
        ("accumulator.toml", Circuit::Accumulator),
    ] {
        let c = load(&preset(name)).unwrap().case;
        assert_eq!(c.circuit, circuit, "{name}");
        // the operating point and every shared component are the baseline's: only the
        // component's own keys differ (circuit.rs: each architecture differs by what it adds)
        let p = Params {
            passive: base.params.passive,
            relief: base.params.relief,
            accumulator: base.params.accumulator,
            ..c.params
        };
        assert_eq!(p, base.params, "{name}");
    }
    let dual = load(&preset("dual.toml")).unwrap().case.params.passive;
    let passive = load(&preset("passive.toml")).unwrap().case.params.passive;
    // dual adds the locking switch to passive's chamber (dual.toml extends passive.toml): one
    // chamber sizing, so the two circuits differ only by the locking switch
    assert_eq!(dual, passive, "dual's chamber is passive's");
}
