//! Checks the adaptive solver against the converged reference (the thesis Euler solver at
//! 1e-7 s; `--reference richardson` for Richardson extrapolation of Euler at 1e-6 and 5e-7 s)
//! on presets, in the units of the accuracy bar (docs/solver.md).
//!
//! `cargo run --release -p softswitch-core --features preset --example accuracy -- --all`
//! (or name presets: `-- baseline control`; `--rtol X --atol Y` to try other tolerances,
//! `--method NAME` another formula of `solver::adaptive::Method`).
use softswitch_core::preset::{files_in, load};
use softswitch_core::simulate::NoObserver;
use softswitch_core::solver::adaptive::{self, Method, Options};
use softswitch_core::solver::reference::{Deviation, Figures, REFERENCE_TIME_STEP, euler_fine, richardson};
use softswitch_core::{Settings, Solver};
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets");
    let mut names: Vec<String> = Vec::new();
    let mut settings = Settings::fast();
    let mut method: Option<Method> = None;
    let mut extrapolate = false;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--all" => {
                let files = files_in(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
                names.extend(files.iter().filter_map(|p| p.file_stem()).map(|s| s.to_string_lossy().into_owned()));
            }
            "--rtol" => {
                i += 1;
                settings.rtol = args[i].parse().unwrap();
            }
            "--reference" => {
                i += 1;
                extrapolate = match args[i].as_str() {
                    "fine" => false,
                    "richardson" => true,
                    r => panic!("--reference fine|richardson, not {r}"),
                };
            }
            "--method" => {
                i += 1;
                method = Some(Method::from_name(&args[i]).unwrap_or_else(|| panic!("unknown method {}", args[i])));
            }
            "--atol" => {
                i += 1;
                settings.atol = args[i].parse().unwrap();
            }
            n => names.push(n.to_string()),
        }
        i += 1;
    }
    if names.is_empty() {
        names = ["design", "baseline", "control", "pressure-high", "unlock-low"].map(String::from).to_vec();
    }
    println!(
        "{:<14} {:>9} {:>9} {:>7} {:>7} {:>7} {:>7} {:>8} {:>7} {:>8} {:>8}  verdict",
        "preset", "eta_ref", "eta_ad", "d_eta", "d_duty", "d_cvd", "d_pk%", "d_t_ms", "rhs/per", "ms/per", "closure"
    );
    let mut failed = 0;
    for n in &names {
        let mut case = load(&dir.join(format!("{n}.toml"))).unwrap_or_else(|e| panic!("{e}")).case;
        let reference =
            if extrapolate { richardson(&case, 1e-6) } else { euler_fine(&case, REFERENCE_TIME_STEP) }.unwrap();
        case.settings.solver = Solver::Adaptive;
        case.settings.rtol = settings.rtol;
        case.settings.atol = settings.atol;
        let t0 = Instant::now();
        let mut opts = Options::from_case(&case);
        if let Some(m) = method {
            opts.method = m;
        }
        let out = adaptive::simulate_with(&case, &opts, &mut NoObserver).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        let f = Figures::of(&out.report.period);
        let d = Deviation::of(&f, &reference);
        let periods = out.report.periods_simulated as f64;
        let ok = d.within_bar();
        if !ok {
            failed += 1;
        }
        println!(
            "{:<14} {:>9.5} {:>9.5} {:>7.4} {:>7.4} {:>7.4} {:>7.3} {:>8.4} {:>7.0} {:>8.3} {:>8.1e}  {} / {} {}",
            n,
            reference.efficiency,
            f.efficiency,
            d.efficiency_pp,
            d.flow_duty_pp,
            d.control_valve_duty_pp,
            d.peak_pct,
            d.times_ms,
            out.stats.rhs_evals as f64 / periods,
            1e3 * wall / periods,
            f.closure,
            f.verdict.name(),
            reference.verdict.name(),
            if ok { "ok" } else { "OUTSIDE BAR" }
        );
    }
    println!("{} of {} presets inside the accuracy bar", names.len() - failed, names.len());
    if failed > 0 {
        std::process::exit(1);
    }
}
