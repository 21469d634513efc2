//! The adaptive solver against a converged reference on a representative subset of presets
//! (issue 6's accuracy bar). The reference is the thesis Euler solver at 1e-7 s ([`euler_fine`]). `cargo run --release -p softswitch-core --features
//! preset --example accuracy -- --all` checks every preset.
#![cfg(feature = "preset")]

use softswitch_core::preset::{apply_overrides, load, to_toml};
use softswitch_core::simulate::simulate;
use softswitch_core::solver::reference::{Deviation, Figures, REFERENCE_TIME_STEP, euler_fine, richardson};
use softswitch_core::{Case, Settings, Solver, Verdict};
use std::path::PathBuf;

fn preset(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(format!("{name}.toml"));
    load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

fn check(name: &str) {
    let case = preset(name);
    let reference = euler_fine(&case, REFERENCE_TIME_STEP).unwrap();
    let fast = Case { settings: Settings::fast(), ..case };
    let out = simulate(&fast).unwrap();
    assert!(out.report.steady_state_reached, "{name}: no cyclic steady state");
    let f = Figures::of(&out.report.period);
    let d = Deviation::of(&f, &reference);
    eprintln!("{name}: {d:?}, efficiency {} against {}", f.efficiency, reference.efficiency);
    assert!(d.within_bar(), "{name}: outside the accuracy bar: {d:?}\nadaptive {f:?}\nreference {reference:?}");
    // the ledger closes to the integration error
    assert!(f.closure.abs() < 1e-4, "{name}: ledger closure {}", f.closure);
    // and it did far less work than Euler at 1e-6 s (150,000 right-hand sides per period): at
    // least 20 times fewer right-hand sides (issue 6's target; a count, not a timing)
    let per_period = out.stats.rhs_evals as f64 / out.report.periods_simulated as f64;
    let euler_per_period = case.params.period / 1e-6;
    assert!(per_period * 20.0 < euler_per_period, "{name}: {per_period} right-hand sides per period");
}

#[test]
fn design_within_bar() {
    check("design");
}

#[test]
fn baseline_within_bar() {
    check("baseline");
}

#[test]
fn control_within_bar() {
    check("control");
}

#[test]
fn early_unlock_cases_within_bar() {
    check("pressure-high");
    check("unlock-low");
}

/// The architecture presets (circuit.rs): the passive chamber's events and modes (its stops),
/// the relief valve's kink at cracking and the check valve alone on the load path (the
/// accumulator's below).
#[test]
fn passive_and_dual_within_bar() {
    check("passive");
    check("dual");
}

#[test]
fn check_valve_and_relief_within_bar() {
    check("check-valve");
    check("relief");
}

/// The accumulator: its compliance's lift-off band and the stiff gas node behind the inlet.
#[test]
fn accumulator_within_bar() {
    check("accumulator");
}

#[test]
fn the_reference_is_converged() {
    // Euler at 1e-7 s and at 5e-8 s agree to well inside the bar
    let case = preset("baseline");
    let a = euler_fine(&case, REFERENCE_TIME_STEP).unwrap();
    let b = euler_fine(&case, 0.5 * REFERENCE_TIME_STEP).unwrap();
    let d = Deviation::of(&a, &b);
    assert!(d.efficiency_pp < 0.3 * 0.1 && d.flow_duty_pp < 0.3 * 0.1, "{d:?}");
    assert!(d.times_ms < 0.3 * 0.1 && d.peak_pct < 0.3 && d.same_verdict, "{d:?}");
}

#[test]
fn richardson_extrapolation_agrees_with_the_fine_reference_on_the_baseline() {
    let case = preset("baseline");
    let r = richardson(&case, 1e-6).unwrap();
    let f = euler_fine(&case, REFERENCE_TIME_STEP).unwrap();
    let d = Deviation::of(&r, &f);
    assert!(d.within_bar(), "{d:?}");
}

#[test]
fn solver_keys_select_the_solver() {
    let mut case = preset("baseline");
    assert_eq!(case.settings.solver, Solver::Euler, "Euler stays the default");
    let sets: Vec<String> = ["solver=adaptive", "rtol=1e-4", "atol=2e-5"].map(String::from).to_vec();
    apply_overrides(&mut case, &sets).unwrap();
    assert_eq!(case.settings.solver, Solver::Adaptive);
    assert_eq!((case.settings.rtol, case.settings.atol), (1e-4, 2e-5));
    assert!(apply_overrides(&mut case, &["solver=rk4".to_string()]).is_err());
    assert!(apply_overrides(&mut case, &["rtol=0".to_string()]).is_err());
    // the key survives a round trip through a written preset
    let dir = std::env::temp_dir().join(format!("softswitch-adaptive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("p.toml");
    std::fs::write(&file, to_toml(&case, "test")).unwrap();
    let back = load(&file).unwrap().case;
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(back.settings, case.settings);
}

#[test]
fn adaptive_reports_events_and_counts_work() {
    let mut case = preset("baseline");
    case.settings = Settings::fast();
    let out = simulate(&case).unwrap();
    let r = &out.report;
    assert_eq!(r.period.verdict, Verdict::Proper);
    assert!(r.period.unlock_time_s.is_some() && r.period.reseat_time_s.is_some());
    let ev = r.period.valve_events;
    assert!(ev.tank_close_s.is_some() && ev.load_open_s.is_some() && ev.load_close_s.is_some());
    assert!(ev.tank_open_s.is_some());
    let s = out.stats;
    assert!(s.steps > 0 && s.rhs_evals > 2 * s.steps && s.jacobians > 0 && s.lu_factorizations > s.jacobians);
    assert!(s.events > 0);
    assert_eq!(r.steps, s.steps);
}

struct Every {
    dt: f64,
    samples: Vec<(f64, f64)>,
}

impl softswitch_core::simulate::Observer for Every {
    fn observe(&mut self, s: &softswitch_core::simulate::Sample) {
        self.samples.push((s.t, s.model.c.roles.piston.map_or(0.0, |i| s.model.position(i, s.state))));
    }
    fn sample_interval(&self) -> Option<f64> {
        Some(self.dt)
    }
}

#[test]
fn dense_output_samples_at_the_requested_interval() {
    let mut case = preset("baseline");
    case.settings = Settings { max_periods: 2, ..Settings::fast() };
    let mut obs = Every { dt: 1e-4, samples: Vec::new() };
    let out = softswitch_core::simulate::simulate_with(&case, &mut obs).unwrap();
    let n = obs.samples.len();
    let expected = (out.report.periods_simulated as f64 * case.params.period / 1e-4).round() as usize;
    assert!(n.abs_diff(expected) <= 1, "{n} samples, expected {expected}");
    for (i, (t, x)) in obs.samples.iter().enumerate() {
        assert!((t - (i + 1) as f64 * 1e-4).abs() < 1e-12, "sample {i} at {t}");
        assert!(*x >= -1e-9 && *x <= case.params.max_displacement + 1e-9, "x_p {x} at {t}");
    }
    // the piston moved and came back in the trace
    assert!(obs.samples.iter().any(|s| s.1 > case.params.unlock_distance()));
}

/// The driven spool (docs/model.md "Driven spool and spool flow forces", K_f = 0.72, 20 N) on
/// the baseline and the locked control case: the adaptive solver, which steps the spool as a
/// state with its port edges and travel limits as state events, inside the accuracy bar of the
/// converged reference, whose Euler steps move the driven spool as section 2.3's do.
#[test]
fn driven_spool_within_bar() {
    for name in ["baseline", "control"] {
        let mut case = preset(name);
        let sets = ["spool_flow_force_coefficient=0.72", "spool_drive_force_tank_n=20", "spool_drive_force_load_n=20"];
        apply_overrides(&mut case, &sets.map(String::from)).unwrap();
        let reference = euler_fine(&case, REFERENCE_TIME_STEP).unwrap();
        let fast = Case { settings: Settings::fast(), ..case };
        let out = simulate(&fast).unwrap();
        assert!(out.report.steady_state_reached, "{name}: no cyclic steady state");
        assert!(out.report.period.spool.is_some(), "{name}: the option was off");
        let f = Figures::of(&out.report.period);
        let d = Deviation::of(&f, &reference);
        eprintln!(
            "{name} with the driven spool: {d:?}, efficiency {} against {}, {} steps",
            f.efficiency, reference.efficiency, out.stats.steps
        );
        assert!(d.within_bar(), "{name}: outside the accuracy bar: {d:?}\nadaptive {f:?}\nreference {reference:?}");
        assert!(f.closure.abs() < 1e-4, "{name}: ledger closure {}", f.closure);
    }
}

/// The kept LU of a W-method (`Options::kept_lu`, issue 23 item 3; not the default): on the
/// baseline it stays inside the bar with at least 3 times fewer Jacobians and fewer LU
/// factorisations per period than the default Ros4, and its counters say so. (It is not the
/// default: docs/solver.md "A kept LU, measured" has the presets where it leaves the bar.)
#[test]
fn kept_lu_evaluates_fewer_jacobians_and_factors_less() {
    use softswitch_core::solver::adaptive::{self, KeptLu, Method, Options};
    let mut case = preset("baseline");
    case.settings = Settings::fast();
    let reference = euler_fine(&case, REFERENCE_TIME_STEP).unwrap();
    let default = Options::from_case(&case);
    assert_eq!(default.kept_lu, None);
    let run = |o: &Options| adaptive::simulate_with(&case, o, &mut softswitch_core::simulate::NoObserver).unwrap();
    let base = run(&default);
    let kept = run(&Options { method: Method::Ros34Pw2, kept_lu: Some(KeptLu::DEFAULT), ..default });
    let d = Deviation::of(&Figures::of(&kept.report.period), &reference);
    assert!(d.within_bar(), "kept LU: outside the bar: {d:?}");
    let per = |o: &softswitch_core::simulate::Outcome, n: u64| n as f64 / o.report.periods_simulated as f64;
    let (jb, jk) = (per(&base, base.stats.jacobians), per(&kept, kept.stats.jacobians));
    let (lb, lk) = (per(&base, base.stats.lu_factorizations), per(&kept, kept.stats.lu_factorizations));
    assert!(3.0 * jk <= jb, "Jacobians per period: kept {jk} against {jb}");
    assert!(2.0 * lk <= lb, "LU per period: kept {lk} against {lb}");
    // the factors are used over steps of other sizes: fewer factorisations than steps
    assert!(kept.stats.lu_factorizations < kept.stats.steps);
}
