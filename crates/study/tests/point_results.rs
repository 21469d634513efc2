//! A point's compute step gives typed results, and `row_cells` alone turns them into the row's
//! text: the cells say what the result holds (status, error, the report's figures, the target
//! search), and they are the rows the journaled paths keep.

use softswitch_study::sweep::exec::{Figures, Status, compute_point, row_cells, rows_of};
use softswitch_study::sweep::flat::fmt_f64;
use softswitch_study::sweep::{Args, XAxis, build_plan, compute_all};
use std::path::Path;

fn args(target_flow_duty: Option<f64>) -> Args {
    Args {
        preset: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/sweep-small.toml"),
        out: None,
        threads: Some(1),
        only: vec!["map".into()],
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

fn cell<'a>(columns: &[String], row: &'a [String], col: &str) -> &'a str {
    columns.iter().position(|c| c == col).map_or("", |i| row[i].as_str())
}

#[test]
fn a_result_and_its_row_agree() {
    let (plan, base) = build_plan(&args(None)).unwrap();
    let pool = softswitch_study::runner::pool(1).unwrap();
    let records = compute_all(&plan, &base, &[0, 1], &pool);
    for p in [0, 1] {
        let results = compute_point(&plan, &base, p);
        assert_eq!(results.len(), 1, "the map runs one circuit");
        assert_eq!(rows_of(&plan, &results), records[&p], "point {p}: the records are the results' rows");
        let (r, row) = (&results[0], row_cells(&plan, &results[0]));
        assert_eq!(row.len(), plan.columns.len());
        assert_eq!(cell(&plan.columns, &row, "point"), p.to_string());
        assert_eq!(cell(&plan.columns, &row, "status"), r.status.name());
        assert_ne!(r.status, Status::Failed, "{:?}", r.error);
        let Some(Figures::Report(report)) = &r.figures else { panic!("a simulated row has its report") };
        assert_eq!(cell(&plan.columns, &row, "efficiency"), fmt_f64(report.period.efficiency));
        assert_eq!(cell(&plan.columns, &row, "work_simulations"), "1");
        assert!(r.target.is_none());
    }
}

#[test]
fn a_failed_search_is_an_error_without_figures() {
    let (plan, base) = build_plan(&args(Some(0.99))).unwrap();
    let results = compute_point(&plan, &base, 0);
    let r = &results[0];
    assert_eq!(r.status, Status::Failed);
    assert!(r.figures.is_none() && r.target.is_none());
    let error = r.error.as_deref().expect("why it failed");
    assert!(error.contains("not bracketed"), "{error}");
    let row = row_cells(&plan, r);
    assert_eq!(cell(&plan.columns, &row, "error"), error);
    assert_eq!(cell(&plan.columns, &row, "efficiency"), "");
    assert!(r.work.is_some_and(|w| w.simulations >= 1), "its runs still count");
}
