//! How far one preset's efficiency moves when one input changes by one or two ulp (the last bit
//! of an `f64`), with the thesis Euler solver and the adaptive solver. This is the result's own
//! rounding floor: a change of arithmetic that is not bit-identical (a faster `exp`, a reordered
//! sum, FMA) perturbs the solution by about as much at every step, so an accuracy bar below this
//! floor can be held only bit for bit. Issue 12 uses it for its 0.001 pp bar (docs/profile.md).
//!
//! `cargo run --release -p softswitch-core --features preset --example rounding_sensitivity [-- baseline unlock-high]`
//! (no names: every preset in `presets/`).
use softswitch_core::params::{Case, Params, Solver};
use softswitch_core::preset::{files_in, load};
use softswitch_core::simulate::{NoObserver, simulate_euler_checked, simulate_with};
use std::path::PathBuf;

/// A perturbed input: its name and where it sits in the parameters.
type Input = (&'static str, fn(&mut Params) -> &mut f64);

/// The inputs perturbed, each by the ulp offsets of [`OFFSETS`].
const INPUTS: [Input; 3] =
    [("preload", |p| &mut p.preload), ("load_pressure", |p| &mut p.load_pressure), ("pump_flow", |p| &mut p.pump_flow)];

/// Ulp offsets applied to each input in turn.
const OFFSETS: [i64; 4] = [-2, -1, 1, 2];

/// `x` moved by `k` units in the last place (for the positive finite inputs perturbed here).
fn ulps(x: f64, k: i64) -> f64 {
    f64::from_bits(x.to_bits().wrapping_add_signed(k))
}

/// Efficiency and periods simulated; the thesis Euler run without its step check, which
/// does not change the reported figures.
fn run(case: &Case) -> Option<(f64, u32)> {
    let out = match case.settings.solver {
        Solver::Euler => simulate_euler_checked(case, &mut NoObserver, false),
        Solver::Adaptive => simulate_with(case, &mut NoObserver),
    };
    out.ok().map(|o| (o.report.period.efficiency, o.report.periods_simulated))
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let paths = if args.is_empty() {
        files_in(&dir).unwrap_or_else(|e| {
            eprintln!("{}: {e}", dir.display());
            std::process::exit(2);
        })
    } else {
        args.iter().map(|name| dir.join(format!("{name}.toml"))).collect()
    };
    println!(
        "largest |efficiency change| over +-1 and +-2 ulp of preload, load pressure and pump flow (one at a time)"
    );
    println!(
        "{:16} {:>8} {:>11} {:>9} {:>11} {:>11} {:>9}",
        "preset", "solver", "eta %", "periods", "max d pp", "input", "periods'"
    );
    let mut above = [0usize; 2];
    for path in &paths {
        let name = path.file_stem().map(|s| s.to_string_lossy()).unwrap_or_default();
        let preset = match load(path) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("{}: {e}", path.display());
                std::process::exit(2);
            }
        };
        for (si, solver) in [Solver::Euler, Solver::Adaptive].into_iter().enumerate() {
            let mut case = preset.case;
            case.settings.solver = solver;
            let Some((eta, periods)) = run(&case) else {
                println!("{name:16} {:>8} (does not run)", solver.name());
                continue;
            };
            let (mut worst, mut worst_input, mut counts) = (0.0f64, "", Vec::new());
            for (input, field) in INPUTS {
                for k in OFFSETS {
                    let mut c = case;
                    let v = field(&mut c.params);
                    *v = ulps(*v, k);
                    if let Some((e, n)) = run(&c) {
                        counts.push(n);
                        let d = 100.0 * (e - eta).abs();
                        if d > worst {
                            (worst, worst_input) = (d, input);
                        }
                    }
                }
            }
            counts.sort_unstable();
            counts.dedup();
            if worst > 0.001 {
                above[si] += 1;
            }
            println!(
                "{name:16} {:>8} {:>11.5} {periods:>9} {worst:>11.5} {worst_input:>11} {:>9}",
                solver.name(),
                100.0 * eta,
                format!("{counts:?}")
            );
        }
    }
    println!(
        "above 0.001 pp: {} of {} presets with the thesis Euler solver, {} with the adaptive solver",
        above[0],
        paths.len(),
        above[1]
    );
}
