//! The analytic Jacobian ([`Model::jacobian`]) against central differences of the right-hand
//! side, at states along adaptive runs of presets that cover every flow path (free and held
//! piston, lock port with and without the internal port in series, both check valves) and every
//! circuit architecture (circuit.rs): the passive chamber mid-stroke and moving, the relief valve
//! open, the check-valve load path open, each at many states.
#![cfg(feature = "preset")]

use softswitch_core::circuit::LoadPath;
use softswitch_core::model::Model;
use softswitch_core::preset::{apply_overrides, load};
use softswitch_core::simulate::{Observer, Sample};
use softswitch_core::solver::adaptive::{self, Options};
use softswitch_core::state::State;
use softswitch_core::{Case, Circuit};
use std::path::PathBuf;

/// Where a state is on the new components' branches (thresholds from the model's coefficients).
#[derive(Clone, Copy, Default)]
struct Where {
    /// The passive piston between its stops and moving.
    passive_moving: bool,
    /// The relief valve past cracking.
    relief_open: bool,
    /// The check-valve circuit's load path (check valve alone) open.
    check_valve_open: bool,
}

impl Where {
    fn of(model: &Model, y: &State) -> Self {
        let c = &model.c;
        Where {
            passive_moving: c.components.passive_piston.is_free()
                && y.x_passive > 0.0
                && y.x_passive < c.passive_stroke
                && y.v_passive != 0.0,
            relief_open: c.components.relief_valve && y.p_switch - c.tank_pressure > c.relief_crack,
            check_valve_open: c.components.load_path == LoadPath::CheckValve && y.p_switch > c.load_path_threshold,
        }
    }

    fn any(&self) -> bool {
        self.passive_moving || self.relief_open || self.check_valve_open
    }
}

/// Every 7th accepted step, and every step on one of the new components' branches.
struct Collect<'m> {
    model: &'m Model,
    states: Vec<(f64, State)>,
    n: u64,
}

impl Observer for Collect<'_> {
    fn observe(&mut self, s: &Sample) {
        self.n += 1;
        if self.n % 7 == 0 || Where::of(self.model, s.state).any() {
            self.states.push((s.t, *s.state));
        }
    }
}

/// What one circuit's check covered, and the largest relative error of an entry against the
/// closest of the three differences (entries above the absolute floor only; at a kink or a
/// strongly curved entry it can exceed the tolerances when the analytic value lies between
/// the one-sided differences, which the assertion accepts).
#[derive(Clone, Copy, Debug, Default)]
struct Checked {
    states: usize,
    passive_moving: usize,
    relief_open: usize,
    check_valve_open: usize,
    max_rel: f64,
    /// The same over the new components' entries alone: the passive piston's rows and columns,
    /// and d(dP_switch/dt)/dP_switch where the relief valve or the check-valve load path is open.
    max_rel_new: f64,
}

/// The passive piston's position slot (layout.rs), the first of its two.
const PASSIVE_X: usize = softswitch_core::layout::Body::Passive.slots().0;

fn preset(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(format!("{name}.toml"));
    load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

fn check(name: &str) -> usize {
    check_case(name, &preset(name)).states
}

fn check_case(name: &str, case: &Case) -> Checked {
    let opts = Options::from_case(case);
    let mut model = Model::new(case).unwrap();
    model.c.laminar_pressure = opts.laminar_pressure;
    model.c.sqrt_laminar_pressure = opts.laminar_pressure.sqrt();
    let states = {
        let mut obs = Collect { model: &model, states: Vec::new(), n: 0 };
        adaptive::simulate_with(case, &opts, &mut obs).unwrap();
        obs.states
    };
    let nominal = model.nominal_scales();
    let mut checked = Checked::default();
    for (t, y) in &states {
        let at = Where::of(&model, y);
        checked.passive_moving += at.passive_moving as usize;
        checked.relief_open += at.relief_open as usize;
        checked.check_valve_open += at.check_valve_open as usize;
        let j = model.jacobian(y);
        let y0 = y.to_array();
        // central, forward and backward differences: at a kink (a stop, a leakage length's branch,
        // the lock port edge) the analytic derivative is the one of the branch the state is on,
        // which one of the one-sided differences sees
        let mut diffs = [[[0.0; State::LEN]; State::LEN]; 3];
        let f0 = model.rhs(*t, y).0.to_array();
        for col in 1..State::LEN {
            let d = 1e-7 * nominal[col].max(y0[col].abs());
            let (mut up, mut down) = (y0, y0);
            up[col] += d;
            down[col] -= d;
            let fu = model.rhs(*t, &State::from_array(up)).0.to_array();
            let fdn = model.rhs(*t, &State::from_array(down)).0.to_array();
            for row in 0..State::LEN {
                diffs[0][row][col] = (fu[row] - fdn[row]) / (2.0 * d);
                diffs[1][row][col] = (fu[row] - f0[row]) / d;
                diffs[2][row][col] = (f0[row] - fdn[row]) / d;
            }
        }
        // compare in nominal units: entry (r, c) times nominal_c / nominal_r
        for row in 0..State::LEN {
            let scaled = |m: &[[f64; State::LEN]; State::LEN], col: usize| m[row][col] * nominal[col] / nominal[row];
            let row_max = (0..State::LEN).map(|col| scaled(&diffs[0], col).abs()).fold(0.0, f64::max);
            for col in 1..State::LEN {
                let a = scaled(&j, col);
                let close = |m: &[[f64; State::LEN]; State::LEN], rel: f64| {
                    let f = scaled(m, col);
                    (a - f).abs() <= rel * f.abs() + 1e-9 * row_max + 1e-9
                };
                // a strongly curved entry (the lock port just open): the derivative lies between the
                // one-sided differences
                let (fw, bw) = (scaled(&diffs[1], col), scaled(&diffs[2], col));
                let between = a >= fw.min(bw) - 1e-9 && a <= fw.max(bw) + 1e-9;
                let floor = 1e-9 * row_max + 1e-9;
                let rel = (0..3)
                    .map(|m| {
                        let f = scaled(&diffs[m], col);
                        if f.abs() > floor { (a - f).abs() / f.abs() } else { 0.0 }
                    })
                    .fold(f64::INFINITY, f64::min);
                checked.max_rel = checked.max_rel.max(rel);
                let passive_entry = row >= PASSIVE_X || col >= PASSIVE_X;
                let open_entry = row == 1 && col == 1 && (at.relief_open || at.check_valve_open);
                if (passive_entry && at.passive_moving) || open_entry {
                    checked.max_rel_new = checked.max_rel_new.max(rel);
                }
                assert!(
                    close(&diffs[0], 1e-4) || close(&diffs[1], 2e-4) || close(&diffs[2], 2e-4) || between,
                    "{name} at t = {t}: d f[{row}] / d y[{col}]: analytic {} against differences {} / {} / {}\nstate {y}",
                    j[row][col],
                    diffs[0][row][col],
                    diffs[1][row][col],
                    diffs[2][row][col]
                );
            }
        }
        checked.states += 1;
    }
    eprintln!("{name}: {checked:?}");
    checked
}

#[test]
fn analytic_jacobian_matches_differences_on_the_baseline() {
    assert!(check("baseline") > 100);
}

#[test]
fn analytic_jacobian_matches_differences_with_the_internal_port_in_series() {
    assert!(check("updated-3") > 100);
}

#[test]
fn analytic_jacobian_matches_differences_on_the_design_and_control_circuits() {
    assert!(check("design") > 100);
    assert!(check("control") > 50);
}

#[test]
fn analytic_jacobian_matches_differences_with_the_passive_chamber_moving() {
    // dual's preset chamber barely leaves its seat (0.02 mm at the baseline point, README), so the
    // dual circuit is checked with a chamber that opens below the load pressure and moves all period
    let mut dual = preset("dual");
    dual.params.passive.spring_pressure = 4.5e6;
    for (name, case) in [("passive", preset("passive")), ("dual", dual)] {
        let c = check_case(name, &case);
        assert!(c.states > 100, "{name}: {c:?}");
        // the chamber's rows and its columns in the switched volume's row are exercised
        assert!(c.passive_moving > 100, "{name}: the passive piston was rarely mid-stroke and moving: {c:?}");
    }
}

#[test]
fn analytic_jacobian_matches_differences_with_the_relief_valve_open() {
    let c = check_case("relief", &preset("relief"));
    assert!(c.states > 100 && c.relief_open > 20, "the relief valve was rarely open: {c:?}");
}

#[test]
fn analytic_jacobian_matches_differences_with_the_check_valve_load_path_open() {
    let c = check_case("check-valve", &preset("check-valve"));
    assert!(c.states > 100 && c.check_valve_open > 100, "the load path was rarely open: {c:?}");
}

/// Every simulated circuit on the baseline (`--set circuit=...`), with the default chamber and
/// relief sizing (DEFAULT_PASSIVE, DEFAULT_RELIEF): the baseline's transition spike still moves
/// the chamber and opens the relief valve there, and the rest of the period checks that their
/// terms vanish on the inactive branch as the right-hand side's do.
#[test]
fn analytic_jacobian_matches_differences_for_every_circuit_on_the_baseline() {
    for circuit in Circuit::ALL {
        let mut case = preset("baseline");
        apply_overrides(&mut case, &[format!("circuit={}", circuit.name())]).unwrap();
        assert_eq!(case.circuit, circuit);
        let c = check_case(circuit.name(), &case);
        assert!(c.states > 50, "{}: {c:?}", circuit.name());
    }
}
