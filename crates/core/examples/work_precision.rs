//! Work-precision data: error in efficiency (and the other figures of the accuracy bar) against
//! right-hand-side evaluations and wall time per period, for Euler at several steps and the
//! adaptive solver at several tolerances, on the baseline and an early-unlock case, measured
//! side by side in one run. Writes CSV (stdout, or the file given with `--out`).
//!
//! `cargo run --release -p softswitch-core --features preset --example work_precision -- --out work_precision.csv`
//!
//! The reference is Richardson extrapolation of Euler at 5e-7 and 2.5e-7 s. Wall times are the
//! median of `--repeat` runs (default 3).
use softswitch_core::preset::load;
use softswitch_core::simulate::{NoObserver, Outcome};
use softswitch_core::solver::adaptive::{self, Method, Options};
use softswitch_core::solver::reference::{Deviation, Figures, richardson};
use softswitch_core::{Case, Solver};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

fn timed(repeat: usize, mut f: impl FnMut() -> Outcome) -> (Outcome, f64) {
    let mut times = Vec::new();
    let mut out = None;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let o = f();
        times.push(t0.elapsed().as_secs_f64());
        out = Some(o);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (out.unwrap(), times[times.len() / 2])
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut out_path: Option<String> = None;
    let mut repeat = 3;
    let mut cases = vec!["baseline".to_string(), "unlock-low".to_string()];
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--out" => {
                i += 1;
                out_path = Some(args[i].clone());
            }
            "--repeat" => {
                i += 1;
                repeat = args[i].parse().unwrap();
            }
            "--cases" => {
                i += 1;
                cases = args[i].split(',').map(String::from).collect();
            }
            other => panic!("unknown argument {other}"),
        }
        i += 1;
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets");
    let mut w: Box<dyn Write> = match &out_path {
        Some(p) => Box::new(std::fs::File::create(p).unwrap()),
        None => Box::new(std::io::stdout()),
    };
    writeln!(
        w,
        "case,solver,setting,rhs_evals_per_period,wall_ms_per_period,steps_per_period,efficiency,efficiency_error_pp,\
         flow_duty_error_pp,peak_error_pct,times_error_ms,same_verdict,within_bar"
    )
    .unwrap();
    for name in &cases {
        let case: Case = load(&dir.join(format!("{name}.toml"))).unwrap().case;
        let reference = richardson(&case, 5e-7).unwrap();
        let mut row = |solver: &str, setting: String, o: &Outcome, wall: f64| {
            let periods = o.report.periods_simulated as f64;
            let f = Figures::of(&o.report);
            let d = Deviation::of(&f, &reference);
            writeln!(
                w,
                "{name},{solver},{setting},{:.0},{:.4},{:.0},{:.6},{:.5},{:.5},{:.4},{:.5},{},{}",
                o.stats.rhs_evals as f64 / periods,
                1e3 * wall / periods,
                o.stats.steps as f64 / periods,
                f.efficiency,
                d.efficiency_pp,
                d.flow_duty_pp,
                d.peak_pct,
                d.times_ms,
                d.same_verdict,
                d.within_bar()
            )
            .unwrap();
        };
        for dt in [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7] {
            let mut c = case;
            c.settings.solver = Solver::Euler;
            c.settings.time_step = dt;
            let (o, wall) = timed(repeat, || softswitch_core::simulate::simulate(&c).unwrap());
            row("euler", format!("dt={dt:e}"), &o, wall);
        }
        for method in [Method::Rosenbrock23, Method::BogackiShampine32] {
            for rtol in [1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7] {
                let mut c = case;
                c.settings.solver = Solver::Adaptive;
                c.settings.rtol = rtol;
                c.settings.atol = 0.1 * rtol;
                let mut opts = Options::from_case(&c);
                opts.method = method;
                let run = || adaptive::simulate_with(&c, &opts, &mut NoObserver);
                match run() {
                    Ok(_) => {
                        let (o, wall) = timed(repeat, || run().unwrap());
                        row(method.name(), format!("rtol={rtol:e};atol={:e}", 0.1 * rtol), &o, wall);
                    }
                    Err(e) => eprintln!("{name} {} rtol {rtol:e}: {e}", method.name()),
                }
            }
        }
    }
}
