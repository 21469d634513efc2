//! Benchmarks of the model's hot path: right-hand side, one Euler step, one baseline period.
//! Run: `cargo bench -p softswitch-core --features preset --bench model`.

use criterion::{Criterion, criterion_group, criterion_main};
use softswitch_core::simulate::{Clock, simulate};
use softswitch_core::solver::euler;
use softswitch_core::{Model, preset};
use std::hint::black_box;
use std::path::PathBuf;

fn baseline() -> softswitch_core::Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml");
    preset::load(&p).expect("baseline preset").case
}

fn benches(c: &mut Criterion) {
    let case = baseline();
    let model = Model::new(&case).expect("valid");
    // a state in the middle of the load phase of a steady period
    let mut y = simulate(&case).expect("runs").final_state;
    let clock = Clock::new(case.params.period, case.settings.time_step);
    for n in 0..60_000 {
        y = euler::step(&model, clock.phase(n), case.settings.time_step, &y).next;
    }
    c.bench_function("rhs (areas, flows, rates)", |b| b.iter(|| model.rhs(black_box(0.06), black_box(&y))));
    c.bench_function("euler step", |b| b.iter(|| euler::step(&model, black_box(0.06), 1e-6, black_box(&y))));
    let mut one = case;
    one.settings.max_periods = 2;
    let mut g = c.benchmark_group("period");
    g.sample_size(10);
    g.bench_function("baseline, 2 periods (thesis Euler, dt 1e-6)", |b| b.iter(|| simulate(black_box(&one))));
    g.finish();
}

criterion_group!(model, benches);
criterion_main!(model);
