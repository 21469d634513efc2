//! A row's typed figures are the same bits whether built from a fresh result or read back from
//! its cells (the journal's text): every number in a cell round-trips, so a resumed run scores
//! exactly as the run that journaled it.

use softswitch_study::optimize::figures::{PointRow, RowFigures, ledger_value};
use softswitch_study::sweep::exec::{Status, compute_point, row_cells};
use softswitch_study::sweep::{Args, XAxis, build_plan};
use std::path::Path;

fn args(only: &str, target_flow_duty: Option<f64>) -> Args {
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
        solver: Default::default(),
    }
}

/// Bit equality (`{:?}` of an f64 round-trips it, -0 and NaN included).
fn same(a: &RowFigures, b: &RowFigures) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn figures_of_a_result_are_the_figures_read_from_its_cells() {
    let mut seen = [false; 3];
    for (only, target) in [("map", None), ("line", None), ("map", Some(0.4)), ("map", Some(0.99))] {
        let (plan, base) = build_plan(&args(only, target)).unwrap();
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
    assert!(seen[0] && seen[2], "ok and failed rows both checked");
}
