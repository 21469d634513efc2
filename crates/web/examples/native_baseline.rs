//! Native reference for the browser test: the baseline preset's efficiency (same core, same
//! bits as the WASM build) and the native wall time of the run the page makes.
//!
//! `cargo run -q --release -p softswitch-web --example native_baseline [PRESET|FILE.toml] [TRACE_INTERVAL_S]`
//! prints one JSON line: `efficiency` (the core's report, read from `presets/PRESET.toml` or FILE with
//! the core's file loader), `periods`, and `ms_per_period` of the median of 3 runs through
//! [`softswitch_web::run_case`] with the page's trace interval (and `ms_per_period_min`, the fastest).
//! The solver is the page's default (`Preset::case_preferring(Adaptive)`: adaptive unless the preset
//! sets `solver`); a third argument `euler` or `adaptive` chooses it.

use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("baseline");
    let interval: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-4);
    // A bare name is a preset of presets/; anything ending in .toml is a file path.
    let path = if name.ends_with(".toml") {
        Path::new(name).to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(format!("{name}.toml"))
    };
    let mut case = match softswitch_core::preset::load(&path) {
        Ok(p) => p.case_preferring(softswitch_core::Solver::Adaptive),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Some(s) = args.get(3) {
        match softswitch_core::Solver::from_name(s) {
            Some(s) => case.settings.solver = s,
            None => {
                eprintln!("solver: euler or adaptive, not {s}");
                std::process::exit(2);
            }
        }
    }
    let mut times = Vec::new();
    let mut report = None;
    for _ in 0..3 {
        let t0 = Instant::now();
        match softswitch_web::run_case(&case, interval, &mut |_, _, _| {}) {
            Ok((outcome, _)) => {
                times.push(t0.elapsed().as_secs_f64() * 1e3 / outcome.report.periods_simulated as f64);
                report = Some(outcome.report);
            }
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let r = report.expect("three runs");
    let line = serde_json::json!({
        "preset": name,
        "efficiency": r.period.efficiency,
        "flow_duty": r.period.flow_duty,
        "periods": r.periods_simulated,
        "solver": case.settings.solver.name(),
        "trace_interval_s": interval,
        "ms_per_period": times[1],
        "ms_per_period_min": times[0],
    });
    println!("{line}");
}
