//! The analytic Jacobian ([`Model::jacobian`]) against central differences of the right-hand
//! side, at states along adaptive runs of presets that cover every flow path (free and held
//! piston, lock port with and without the internal port in series, both check valves) and every
//! circuit architecture (circuit.rs): the passive chamber mid-stroke and moving, the relief valve
//! open, the check-valve load path open, the accumulator charged (its gas yielding), each at many
//! states.
#![cfg(feature = "preset")]

use softswitch_core::components::accumulator::LIFT_BAND;
use softswitch_core::components::load_path::Route;
use softswitch_core::components::{MAX_STATES, SPOOL, node_slot};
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
    /// The accumulator's gas yielding: its pressure above the precharge less two lift-off bands.
    accumulator_charged: bool,
    /// A check-valve disc off its seat with a flow force on it (that rig option on).
    disc_flow_force: bool,
    /// The load relief valve past cracking (rig option `load_line`).
    load_relief_open: bool,
    /// The driven spool moving (rig option `spool_flow_force_coefficient`): off its travel
    /// limits with a non-zero velocity.
    spool_moving: bool,
}

impl Where {
    fn of(model: &Model, y: &State) -> Self {
        let c = &model.c;
        let p = &model.case.params;
        let ps = y.y[node_slot(0)];
        let passive = c.roles.passive.map(|i| (model.system().body_slot(i), model.system().bodies[i].travel));
        Where {
            passive_moving: passive.is_some_and(|(ix, travel)| y.y[ix] > 0.0 && y.y[ix] < travel && y.y[ix + 1] != 0.0),
            relief_open: c.components.relief_valve && ps - p.tank_pressure > p.relief.crack_pressure,
            check_valve_open: c.components.load_path == Route::CheckValve && ps > p.load_pressure + p.load_line_crack,
            accumulator_charged: c.roles.accumulator.is_some_and(|n| {
                let p0 = p.atmospheric_pressure + p.accumulator.precharge;
                y.y[node_slot(n)] > p0 * (1.0 - 2.0 * LIFT_BAND)
            }),
            disc_flow_force: model.system().bodies_with_slots().any(|(ix, b)| b.flow_force.is_some() && y.y[ix] > 0.0),
            load_relief_open: c.roles.load_line.is_some_and(|n| y.y[node_slot(n)] > p.load_pressure),
            spool_moving: false,
        }
    }

    /// [`Where::of`] at time `t`, with the driven spool's motion (it needs the commanded motion).
    fn at(model: &Model, t: f64, y: &State) -> Self {
        let mut w = Self::of(model, y);
        w.spool_moving = model.c.spool_drive.is_some() && model.rhs(t, y).0.y[SPOOL] != 0.0;
        w
    }

    fn any(&self) -> bool {
        self.passive_moving
            || self.relief_open
            || self.check_valve_open
            || self.accumulator_charged
            || self.load_relief_open
            || self.spool_moving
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
        if self.n % 7 == 0 || Where::at(self.model, s.t, s.state).any() {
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
    accumulator_charged: usize,
    disc_flow_force: usize,
    max_rel: f64,
    /// The same over the new components' entries alone: the passive piston's rows and columns,
    /// d(dP_switch/dt)/dP_switch where the relief valve or the check-valve load path is open, the
    /// accumulator's row and column while it is charged, and the acceleration rows of discs with
    /// a flow force while one is off its seat.
    max_rel_new: f64,
    /// The largest |entry| of the accumulator's row and column while charged, in nominal units
    /// (so a test can see they were not all zero).
    accumulator_max_entry: f64,
    /// States with the load relief valve open (rig option `load_line`).
    load_relief_open: usize,
    /// The largest |entry| of the load-line node's row and column, in nominal units.
    load_line_max_entry: f64,
    /// States with the driven spool moving.
    spool_moving: usize,
    /// The largest |entry| of the driven spool's row (its own column included) while it
    /// moves, in nominal units, and the largest relative error there.
    spool_row_max_entry: f64,
    /// The largest |entry| of the spool row's load-line column (rig option `load_line`).
    spool_load_line_entry: f64,
}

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
    model.set_laminar_pressure(opts.laminar_pressure);
    let states = {
        let mut obs = Collect { model: &model, states: Vec::new(), n: 0 };
        adaptive::simulate_with(case, &opts, &mut obs).unwrap();
        obs.states
    };
    let nominal = model.nominal_scales();
    let mut checked = Checked::default();
    for (t, y) in &states {
        let at = Where::at(&model, *t, y);
        checked.passive_moving += at.passive_moving as usize;
        checked.relief_open += at.relief_open as usize;
        checked.check_valve_open += at.check_valve_open as usize;
        checked.accumulator_charged += at.accumulator_charged as usize;
        checked.disc_flow_force += at.disc_flow_force as usize;
        checked.load_relief_open += at.load_relief_open as usize;
        checked.spool_moving += at.spool_moving as usize;
        let accumulator = model.c.roles.accumulator.map_or(MAX_STATES, node_slot);
        let load_line = model.c.roles.load_line.map_or(MAX_STATES, node_slot);
        let j = model.jacobian(*t, y);
        let y0 = y.y;
        let len = y.len;
        let passive_x = model.c.roles.passive.map_or(MAX_STATES, |i| model.system().body_slot(i));
        // the acceleration rows of the discs that carry a flow force
        let disc_rows: Vec<usize> =
            model.system().bodies_with_slots().filter(|(_, b)| b.flow_force.is_some()).map(|(ix, _)| ix + 1).collect();
        // central, forward and backward differences: at a kink (a stop, a leakage length's branch,
        // the lock port edge) the analytic derivative is the one of the branch the state is on,
        // which one of the one-sided differences sees
        let mut diffs = [[[0.0; MAX_STATES]; MAX_STATES]; 3];
        let f0 = model.rhs(*t, y).0.y;
        // the driven spool's own column (its row alone: the nodes' spool column is left out,
        // docs/solver.md, and is not compared)
        let first = if model.c.spool_drive.is_some() { SPOOL } else { 1 };
        for col in first..len {
            let d = 1e-7 * nominal[col].max(y0[col].abs());
            let (mut up, mut down) = (y0, y0);
            up[col] += d;
            down[col] -= d;
            let fu = model.rhs(*t, &State { y: up, len }).0.y;
            let fdn = model.rhs(*t, &State { y: down, len }).0.y;
            for row in 0..len {
                diffs[0][row][col] = (fu[row] - fdn[row]) / (2.0 * d);
                diffs[1][row][col] = (fu[row] - f0[row]) / d;
                diffs[2][row][col] = (f0[row] - fdn[row]) / d;
            }
        }
        // compare in nominal units: entry (r, c) times nominal_c / nominal_r
        for row in 0..len {
            let scaled = |m: &[[f64; MAX_STATES]; MAX_STATES], col: usize| m[row][col] * nominal[col] / nominal[row];
            let row_max = (0..len).map(|col| scaled(&diffs[0], col).abs()).fold(0.0, f64::max);
            for col in (if row == SPOOL { first } else { 1 })..len {
                let a = scaled(&j, col);
                // the differences' own rounding: a few ulps of the row's value over the step (an
                // entry below it, such as the spool row's tank-port terms a hair past the port's
                // start, differences to 0)
                let step = 1e-7 * nominal[col].max(y0[col].abs());
                let rounding = 4.0 * f64::EPSILON * f0[row].abs() / step * nominal[col] / nominal[row];
                let close = |m: &[[f64; MAX_STATES]; MAX_STATES], rel: f64| {
                    let f = scaled(m, col);
                    (a - f).abs() <= rel * f.abs() + 1e-9 * row_max + 1e-9 + rounding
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
                let passive_entry = row >= passive_x || col >= passive_x;
                let open_entry = row == 1 && col == 1 && (at.relief_open || at.check_valve_open);
                let accumulator_entry = at.accumulator_charged && (row == accumulator || col == accumulator);
                let disc_entry = at.disc_flow_force && disc_rows.contains(&row);
                let load_line_entry = row == load_line || col == load_line;
                if (passive_entry && at.passive_moving)
                    || open_entry
                    || accumulator_entry
                    || disc_entry
                    || load_line_entry
                {
                    checked.max_rel_new = checked.max_rel_new.max(rel);
                }
                if accumulator_entry {
                    checked.accumulator_max_entry = checked.accumulator_max_entry.max(a.abs());
                }
                if load_line_entry {
                    checked.load_line_max_entry = checked.load_line_max_entry.max(a.abs());
                }
                if row == SPOOL && at.spool_moving {
                    checked.spool_row_max_entry = checked.spool_row_max_entry.max(a.abs());
                    checked.max_rel_new = checked.max_rel_new.max(rel);
                    if col == load_line {
                        checked.spool_load_line_entry = checked.spool_load_line_entry.max(a.abs());
                    }
                }
                assert!(
                    close(&diffs[0], 1e-4) || close(&diffs[1], 2e-4) || close(&diffs[2], 2e-4) || between,
                    "{name} at t = {t}: d f[{row}] / d y[{col}]: analytic {} against differences {} / {} / {}\nstate {}",
                    j[row][col],
                    diffs[0][row][col],
                    diffs[1][row][col],
                    diffs[2][row][col],
                    model.named(y)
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

/// The second soft switch of `twin`: its back volume, piston and discs are rows and columns of
/// their own, checked at every collected state.
#[test]
fn analytic_jacobian_matches_differences_with_two_soft_switches() {
    let c = check_case("twin", &preset("twin"));
    assert!(c.states > 100, "{c:?}");
}

#[test]
fn analytic_jacobian_matches_differences_with_the_relief_valve_open() {
    let c = check_case("relief", &preset("relief"));
    assert!(c.states > 100 && c.relief_open > 20, "the relief valve was rarely open: {c:?}");
}

/// The accumulator preset: the node's row and column (its compliance's slope on the diagonal,
/// the inlet's partials off it) while the gas yields, over the spikes it absorbs.
#[test]
fn analytic_jacobian_matches_differences_with_the_accumulator_charged() {
    let c = check_case("accumulator", &preset("accumulator"));
    assert!(c.states > 100 && c.accumulator_charged > 50, "the accumulator was rarely charged: {c:?}");
    assert!(c.accumulator_max_entry > 0.0, "{c:?}");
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

/// The rig options (docs/model.md "Rig options") on the baseline and the locked control case:
/// the hose walls' compliance in the switched volume's modulus and its slope (the switched row
/// and its diagonal) and the pump leakage's partial on that diagonal, checked at every state.
#[test]
fn analytic_jacobian_matches_differences_with_the_rig_options_on() {
    let set =
        ["hose_volume_cm3=40", "hose_wall_modulus_gpa=0.5", "pump_outlet_volume_cm3=10", "pump_leakage_lpm_mpa=0.05"];
    for name in ["baseline", "control"] {
        let mut case = preset(name);
        apply_overrides(&mut case, &set.map(String::from)).unwrap();
        let c = check_case(&format!("{name} with the rig options"), &case);
        assert!(c.states > 50, "{name}: {c:?}");
    }
}

/// The discs' flow force (docs/model.md "Flow forces on the check-valve discs") at K_f = 0.72
/// and at the range's top, 2, on the baseline, Updated Model 3 and `twin` (four discs): its
/// partials in each disc's acceleration row (the pressures' columns and the lift's), checked at
/// every state, many of them with a disc off its seat. (With the piston locked the discs never
/// leave their seats, so the control case would not exercise them.)
#[test]
fn analytic_jacobian_matches_differences_with_the_disc_flow_force_on() {
    for name in ["baseline", "updated-3", "twin"] {
        for k_f in ["0.72", "2"] {
            let mut case = preset(name);
            apply_overrides(&mut case, &[format!("check_valve_flow_force_coefficient={k_f}")]).unwrap();
            let c = check_case(&format!("{name} with K_f = {k_f}"), &case);
            assert!(c.states > 50 && c.disc_flow_force > 20, "{name} K_f = {k_f}: discs rarely open: {c:?}");
        }
    }
}

/// The rig's load line (docs/model.md "Rig load line") on the baseline, the locked control case,
/// `twin` (its four nodes, the most a circuit has) and the check-valve circuit: the node's row
/// (its gas-charged compliance's slope on the diagonal, the load relief valve's gain) and its
/// column in the switched volume's and the back volumes' rows (the load path's and the back
/// check valves' partials with respect to the line's pressure, the discs' rear pressure),
/// checked at every state, nearly all with the relief valve open.
#[test]
fn analytic_jacobian_matches_differences_with_the_load_line_on() {
    for name in ["baseline", "control", "twin", "check-valve"] {
        let mut case = preset(name);
        apply_overrides(&mut case, &["load_line=true".to_string()]).unwrap();
        let c = check_case(&format!("{name} with the load line"), &case);
        assert!(c.states > 50 && c.load_relief_open > 50, "{name}: the load relief valve rarely open: {c:?}");
        assert!(c.load_line_max_entry > 0.0, "{name}: {c:?}");
    }
}

/// The driven spool (docs/model.md "Driven spool and spool flow forces") on the baseline and the
/// locked control case at K_f = 0.72 with drives of 20 N and 50 N, with and without the load
/// line: its row (the switched volume's pressure, the load port's downstream pressure where it
/// is a node, and its own position through A_t(s), A_l(s) and the load port's series share) on
/// the branch the state is on, checked at every state the spool moves through (and the rest).
#[test]
fn analytic_jacobian_matches_differences_with_the_driven_spool() {
    for name in ["baseline", "control"] {
        for drive in ["20", "50"] {
            for load_line in [false, true] {
                let mut case = preset(name);
                let sets = [
                    "spool_flow_force_coefficient=0.72".to_string(),
                    format!("spool_drive_force_tank_n={drive}"),
                    format!("spool_drive_force_load_n={drive}"),
                    format!("load_line={load_line}"),
                ];
                apply_overrides(&mut case, &sets).unwrap();
                let what = format!("{name} at {drive} N, load line {load_line}");
                let c = check_case(&what, &case);
                assert!(c.states > 50 && c.spool_moving > 20, "{what}: the spool rarely moved: {c:?}");
                assert!(c.spool_row_max_entry > 0.0, "{what}: {c:?}");
                if load_line {
                    assert!(c.spool_load_line_entry > 0.0, "{what}: no load-line column: {c:?}");
                }
            }
        }
    }
}
