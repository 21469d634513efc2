//! No silent wrong answers (issue "trustworthy results on any input"): each case a new user met
//! away from the presets, where `softswitch simulate` printed a result that was not one with exit
//! code 0, now gives a report flagged not valid (exit 4), a clear error (exit 2), or a right answer.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `softswitch simulate presets/baseline.toml --json ARGS` from the repository root.
fn simulate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_softswitch"))
        .args(["simulate", "presets/baseline.toml", "--json"])
        .args(args)
        .current_dir(root())
        .output()
        .expect("binary runs")
}

/// The JSON report of a run that must exit with `code`.
fn report(args: &[&str], code: i32) -> Value {
    let o = simulate(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e})"))
}

/// The names of the failed checks.
fn checks(r: &Value) -> Vec<String> {
    r["warnings"].as_array().expect("warnings list").iter().map(|w| w["check"].as_str().unwrap().to_string()).collect()
}

/// A run flagged not valid (exit 4) that failed at least `expected`.
fn flagged(args: &[&str], expected: &[&str]) -> Value {
    let r = report(args, 4);
    assert_eq!(r["valid"], false, "{args:?}");
    let got = checks(&r);
    for e in expected {
        assert!(got.iter().any(|g| g == e), "{args:?}: expected check {e} among {got:?}");
    }
    for w in r["warnings"].as_array().unwrap() {
        assert!(w["text"].as_str().is_some_and(|t| !t.is_empty()) && w["limit"].is_number(), "{w}");
    }
    r
}

fn efficiency(r: &Value) -> f64 {
    r["efficiency"].as_f64().unwrap()
}

#[test]
fn climbing_pressure_is_not_steady_although_efficiency_sits_still() {
    // Cd = 1e-9: the valve passes nothing and P_switch climbs period after period, while
    // efficiency and flow duty stay at 0 (the old criterion called that steady).
    let r = flagged(
        &["--solver", "adaptive", "--set", "discharge_coefficient=1e-9", "--set", "max_periods=3"],
        &["not-steady", "stored-energy"],
    );
    let s = &r["steady_state"];
    assert_eq!(s["efficiency"]["held"], true);
    assert_eq!(s["flow_duty"]["held"], true);
    assert_eq!(s["state"]["held"], false);
    assert_eq!(s["state_component"], "p_switch");
    assert_eq!(r["steady_state_reached"], false);
    // run on, it settles where leakage carries the pump flow: far above the components' rating
    flagged(&["--solver", "adaptive", "--set", "discharge_coefficient=1e-9"], &["pressure-rating"]);
}

#[test]
fn a_huge_switched_volume_never_reaches_steady_state_and_says_so() {
    flagged(&["--solver", "adaptive", "--set", "switch_volume_cm3=100000"], &["not-steady", "stored-energy"]);
}

#[test]
fn stiff_cases_of_the_thesis_solver_are_flagged_and_the_adaptive_solver_gets_them_right() {
    // a piston of 1e-9 g: negative pump energy and the ledger does not close
    flagged(&["--set", "piston_mass_g=1e-9"], &["ledger-closure"]);
    // 1e-3 g: Euler at 1 us is unstable on the piston (44.9 % instead of 70.7 %)
    let euler = flagged(&["--set", "piston_mass_g=1e-3"], &["euler-step"]);
    let adaptive = report(&["--solver", "adaptive", "--set", "piston_mass_g=1e-3"], 0);
    assert_eq!(adaptive["valid"], true);
    assert!((efficiency(&euler) - efficiency(&adaptive)).abs() > 0.1);
    // air-free oil: the stiffest pressures (54.5 % instead of the converged 50.8 %)
    let euler = flagged(&["--set", "air_switch_pct=0"], &["euler-step"]);
    assert!(euler["euler_step_error"].as_f64().unwrap() > 0.005);
    let adaptive = report(&["--solver", "adaptive", "--set", "air_switch_pct=0"], 0);
    assert!((efficiency(&adaptive) - 0.508).abs() < 0.002, "{}", efficiency(&adaptive));
}

#[test]
fn the_thesis_solver_passes_its_own_step_check_on_the_baseline() {
    let r = report(&[], 0);
    assert_eq!(r["valid"], true);
    assert_eq!(r["warnings"].as_array().unwrap().len(), 0);
    let e = r["euler_step_error"].as_f64().unwrap();
    assert!(e > 0.0 && e < 0.005, "{e}");
    assert!(r["stats"]["check_steps"].as_u64().unwrap() > 0);
}

#[test]
fn solver_tolerances_cannot_give_garbage() {
    // far too loose is outside the range (it gave 113.6 % and "proper operation")
    let o = simulate(&["--solver", "adaptive", "--rtol", "0.1", "--atol", "0.1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rtol"));
    // the loosest allowed is flagged as not checked against the accuracy bar
    flagged(&["--solver", "adaptive", "--rtol", "1e-3", "--atol", "1e-4"], &["loose-tolerance"]);
    // the tight end of both ranges works (1e-12 always failed with "step size too small")
    let tight = report(&["--solver", "adaptive", "--rtol", "1e-8", "--atol", "1e-9"], 0);
    let default = report(&["--solver", "adaptive"], 0);
    assert!((efficiency(&tight) - efficiency(&default)).abs() < 1e-3);
    let o = simulate(&["--solver", "adaptive", "--rtol", "1e-12"]);
    assert_eq!(o.status.code(), Some(2), "below the range is refused, not run");
}

#[test]
fn an_unlock_more_than_half_a_period_early_is_not_shifted_by_a_period() {
    // T = 0.3 s, duty 0.9: t_off + t_d = 0.277 s, the piston unlocks at 0.104 s
    let r = report(&["--solver", "adaptive", "--set", "period_s=0.3", "--set", "duty=0.9"], 0);
    assert_eq!(r["verdict"], "early-unlock");
    let rel = r["unlock_relative_s"].as_f64().unwrap();
    let t = r["unlock_time_s"].as_f64().unwrap();
    assert!((rel - (t - 0.277)).abs() < 1e-9 && rel < -0.15, "unlock_relative_s {rel}, unlock {t}");
}

#[test]
fn the_table_says_not_valid_before_any_figure() {
    let o = Command::new(env!("CARGO_BIN_EXE_softswitch"))
        .args(["simulate", "presets/baseline.toml", "--set", "piston_mass_g=1e-3"])
        .current_dir(root())
        .output()
        .expect("binary runs");
    assert_eq!(o.status.code(), Some(4));
    let out = String::from_utf8_lossy(&o.stdout);
    let flag = out.find("NOT VALID").expect("NOT VALID block");
    assert!(flag < out.find("efficiency").unwrap(), "{out}");
    assert!(out.contains("euler-step"), "{out}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("not valid"));
}
