//! One baseline run of two periods from the initial state: the thesis Euler solver at 1e-6 s
//! against the adaptive solver at its default tolerances (`Settings::fast()`), side by side.
//!
//! `cargo bench -p softswitch-core --features preset --bench solvers -- --warm-up-time 1 --measurement-time 5`
use criterion::{Criterion, criterion_group, criterion_main};
use softswitch_core::preset::load;
use softswitch_core::simulate::simulate;
use softswitch_core::{Case, Settings};
use std::hint::black_box;
use std::path::PathBuf;

fn baseline() -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml");
    let mut case = load(&p).unwrap().case;
    case.settings.max_periods = 2;
    case.settings.steady_tolerance = 1e-9;
    case
}

fn solvers(c: &mut Criterion) {
    let euler = baseline();
    let fast = Case { settings: Settings { max_periods: 2, steady_tolerance: 1e-9, ..Settings::fast() }, ..euler };
    let mut g = c.benchmark_group("baseline_two_periods");
    g.sample_size(10);
    g.bench_function("euler_1e-6", |b| b.iter(|| simulate(black_box(&euler)).unwrap()));
    g.bench_function("adaptive_default", |b| b.iter(|| simulate(black_box(&fast)).unwrap()));
    g.finish();
}

criterion_group!(benches, solvers);
criterion_main!(benches);
