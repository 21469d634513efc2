//! A row's typed figures are the same bits whether built from a fresh result or read back from
//! its cells (the journal's text): every number in a cell round-trips, so a resumed run scores
//! exactly as the run that journaled it.

use softswitch_study::optimize::figures::{PointRow, RowFigures, ledger_value};
use softswitch_study::sweep::exec::{Status, compute_point, row_cells};
use softswitch_study::sweep::{Args, XAxis, build_plan};
use std::path::Path;

fn args(only: &str, target_flow_duty: Option<f64>, solver: Option<&str>) -> Args {
    Args {
        preset: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/sweep-small.toml"),
        out: None,
        threads: Some(1),
        only: vec![only.into()],
        set: Vec::new(),
        x_axis: XAxis::ControlValveDuty,
        target_flow_duty,
        target_tol: 1e-3,
        resume: false,
        shard: None,
        quiet: true,
        check_reference: false,
        solver: softswitch_study::SolverArgs { solver: solver.map(String::from), ..Default::default() },
    }
}

/// Bit equality (`{:?}` of an f64 round-trips it, -0 and NaN included).
fn same(a: &RowFigures, b: &RowFigures) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn figures_of_a_result_are_the_figures_read_from_its_cells() {
    let mut seen = [false; 3];
    // ok rows (a report, a throttling row, a target search), invalid ones (the thesis solver
    // misses the steady-state test on `line`) and failed ones (a target out of reach)
    let cases = [("map", None, None), ("line", None, None), ("map", Some(0.4), None), ("map", Some(0.99), None)];
    for (only, target, solver) in cases.into_iter().chain([("line", None, Some("euler"))]) {
        let (plan, base) = build_plan(&args(only, target, solver)).unwrap();
        for p in 0..plan.total_points.min(3) {
            for r in compute_point(&plan, &base, p) {
                let typed = RowFigures::of_result(&plan, &r);
                let cells = row_cells(&plan, &r);
                let back = RowFigures::from_cells(&plan, &cells);
                assert!(same(&typed, &back), "{only} point {p} {}:\n{typed:?}\n{back:?}", r.circuit.name());
                assert_eq!(PointRow::of_result(&plan, &r), PointRow::from_cells(&plan, cells.clone()));
                seen[match r.status {
                    Status::Ok => 0,
                    Status::Invalid => 1,
                    Status::Failed => 2,
                }] = true;
                if let Some(l) = &typed.ledger {
                    let pump = PointRow::from_cells(&plan, cells).cell(&plan, "ledger.pump_j").parse::<f64>().ok();
                    assert_eq!(ledger_value(l, "ledger.pump_j"), pump);
                }
            }
        }
    }
    assert_eq!(seen, [true; 3], "ok, invalid and failed rows all checked");
}
