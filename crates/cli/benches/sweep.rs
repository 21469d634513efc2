//! Sweep throughput: a 20-point sweep of the baseline (command duty 40 % to 78 %, soft switch,
//! three periods per point) with 1 and 2 threads. Points per second = 20 / median time; the
//! scaling ratio is the 1-thread median over the 2-thread median.
//!
//! `cargo bench -p softswitch-cli --bench sweep -- --warm-up-time 1 --measurement-time 5`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use softswitch_cli::sweep::{Args, XAxis, build_plan, compute_all};
use std::hint::black_box;
use std::path::PathBuf;

fn plan_file() -> PathBuf {
    let presets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml");
    let p = std::env::temp_dir().join(format!("softswitch-bench-sweep-{}.toml", std::process::id()));
    let text = format!(
        "extends = {:?}\nmax_periods = 3\n[sweep.bench]\ncircuits = [\"soft-switch\"]\n\
         axes = [{{ key = \"duty\", linspace = [0.40, 0.78, 20] }}]\n",
        presets.display().to_string()
    );
    std::fs::write(&p, text).expect("write the bench sweep file");
    p
}

fn bench(c: &mut Criterion) {
    let file = plan_file();
    let args = Args {
        preset: file.clone(),
        out: None,
        threads: None,
        only: Vec::new(),
        set: Vec::new(),
        x_axis: XAxis::ControlValveDuty,
        target_flow_duty: None,
        target_tol: 1e-3,
        resume: false,
        shard: None,
        quiet: true,
        check_reference: false,
        solver: Default::default(),
    };
    let (plan, base) = build_plan(&args).expect("bench plan");
    let points: Vec<usize> = (0..plan.total_points).collect();
    assert_eq!(points.len(), 20);
    let mut g = c.benchmark_group("sweep_20_points");
    g.sample_size(10);
    g.throughput(Throughput::Elements(points.len() as u64));
    for threads in [1usize, 2] {
        let pool = softswitch_cli::runner::pool(threads).expect("pool");
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| black_box(compute_all(&plan, &base, black_box(&points), &pool)))
        });
    }
    g.finish();
    let _ = std::fs::remove_file(file);
}

criterion_group! {
    name = benches;
    // criterion's HTML plots need system fonts this workspace's plotters build does not load
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
