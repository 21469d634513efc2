//! Issue 22: the trace columns of the second soft switch (circuit `twin`) hold its states, and
//! only circuits with a second switch have them.
#![cfg(feature = "preset")]

use softswitch_core::components::{Restriction, node_slot};
use softswitch_core::simulate::{Observer, Sample, simulate_with};
use softswitch_core::trace::TraceRow;
use softswitch_core::{Case, preset};
use std::path::PathBuf;

fn case(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
    preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

const SWITCH2: [&str; 4] = ["x_piston2_m", "v_piston2_ms", "p_back2_pa", "q_lock2_m3s"];

/// The second switch's slots found from the system's own lists (the second body keyed `piston`,
/// the second node keyed `back`, the second lock port), not from the roles the trace reads.
struct Second {
    rows: usize,
    moved: f64,
}

impl Observer for Second {
    fn observe(&mut self, s: &Sample) {
        let sys = s.model.system();
        let piston = sys.bodies().iter().enumerate().filter(|(_, b)| b.key == "piston").nth(1).expect("two pistons").0;
        let back = sys.nodes().iter().enumerate().filter(|(_, v)| v.key == "back").nth(1).expect("two backs").0;
        let lock = sys
            .restrictions()
            .iter()
            .enumerate()
            .filter(|(_, r)| matches!(r, Restriction::LockPort(_)))
            .nth(1)
            .expect("two lock ports")
            .0;
        let y = &s.state.y;
        let row = TraceRow::from_sample(s);
        let x = sys.body_slot(piston);
        assert_eq!(row.x_piston2.to_bits(), y[x].to_bits(), "t {}", s.t);
        assert_eq!(row.v_piston2.to_bits(), y[x + 1].to_bits(), "t {}", s.t);
        assert_eq!(row.p_back2.to_bits(), y[node_slot(back)].to_bits(), "t {}", s.t);
        assert_eq!(row.q_lock2.to_bits(), s.eval.flows[lock].to_bits(), "t {}", s.t);
        // and not the first switch's
        let first = sys.body_slot(s.model.c.roles.piston.unwrap());
        assert_ne!(first, x);
        self.rows += 1;
        self.moved = self.moved.max(row.x_piston2);
    }
}

#[test]
fn the_twins_trace_has_the_second_switchs_columns_and_states() {
    let mut twin = case("twin.toml");
    twin.settings.max_periods = 2;
    let names: Vec<&str> = TraceRow::columns_for_case(&twin).into_iter().map(|i| TraceRow::COLUMNS[i]).collect();
    // the first switch's columns keep their names and order, the second's come last
    assert_eq!(names[..22], TraceRow::COLUMNS[..22]);
    assert_eq!(names[names.len() - 4..], SWITCH2);
    let mut obs = Second { rows: 0, moved: 0.0 };
    simulate_with(&twin, &mut obs).unwrap();
    assert!(obs.rows > 1000, "{} samples", obs.rows);
    assert!(obs.moved > 0.0, "the second piston never moved");
}

#[test]
fn only_circuits_with_a_second_switch_have_its_columns() {
    for circuit in softswitch_core::Circuit::ALL {
        let names = TraceRow::column_names_for(&circuit.components());
        let has = SWITCH2.iter().filter(|c| names.contains(c)).count();
        let want = if circuit.components().second_switch { 4 } else { 0 };
        assert_eq!(has, want, "{}", circuit.name());
    }
    let base = case("baseline.toml");
    let names: Vec<&str> = TraceRow::columns_for_case(&base).into_iter().map(|i| TraceRow::COLUMNS[i]).collect();
    assert_eq!(names, TraceRow::COLUMNS[..22], "the baseline keeps its 22 columns");
}

/// The columns of a model (the instances its system holds) are its circuit's table's, for
/// every circuit, with and without the rig's load line: the browser's list, read from the
/// table, names the columns a trace writes.
#[test]
fn every_circuits_columns_come_from_the_instances_its_model_holds() {
    use softswitch_core::circuit::Architecture;
    use softswitch_core::model::Model;
    let base = case("baseline.toml");
    let mut kept = std::collections::BTreeSet::new();
    for arch in Architecture::ALL {
        let Some(circuit) = arch.circuit(1e-3) else { continue };
        for load_line in [false, true] {
            let mut c = base;
            c.circuit = circuit;
            c.params.rig.load_line.enabled = load_line;
            let model = Model::new(&c).unwrap_or_else(|e| panic!("{}: {e}", circuit.name()));
            let of_model = TraceRow::columns_of(&model);
            let mut of_table = TraceRow::columns_for(&circuit.components());
            if load_line {
                // the load line's two columns, in their place
                of_table.extend(
                    TraceRow::COLUMNS
                        .iter()
                        .enumerate()
                        .filter(|(_, n)| n.contains("load_relief") || n.starts_with("p_load_line"))
                        .map(|(i, _)| i),
                );
                of_table.sort();
            }
            assert_eq!(of_model, of_table, "{} load line {load_line}", circuit.name());
            assert_eq!(TraceRow::columns_for_case(&c), of_model, "{}", circuit.name());
            kept.insert(of_model.len());
        }
    }
    // the columns do differ between circuits: 22 (the thesis'), and more with a component
    assert!(kept.contains(&22) && kept.len() >= 4, "{kept:?}");
}
