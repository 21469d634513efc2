//! Prints, for a preset at command duties 0.1-0.9 with both solvers, each period's steady-state
//! criteria (docs/simulate.md): the largest state change over its nominal scale and the component
//! it was, the stored-energy change, and how far the period's efficiency is from the last one's.
//! Issue 12 uses it to show why a cold start needs two periods (docs/profile.md).
//!
//! `cargo run --release -p softswitch-core --features preset --example steady_periods -- baseline`
use softswitch_core::RunReport;
use softswitch_core::params::Solver;
use softswitch_core::preset::load;
use softswitch_core::simulate::{Observer, Sample, simulate_with};
use std::path::PathBuf;

/// Each finished period's criteria: (state change, its component, stored-energy change, efficiency).
struct Periods(Vec<(f64, String, f64, f64)>);

impl Observer for Periods {
    fn observe(&mut self, _s: &Sample) {}
    fn period_done(&mut self, _period: u32, r: &RunReport) {
        let s = &r.steady_state;
        self.0.push((s.state.value, format!("{:?}", s.state_component), s.stored_energy.value, r.period.efficiency));
    }
}

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "baseline".into());
    let path = PathBuf::from(format!("presets/{name}.toml"));
    let preset = match load(&path) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{}: {e}", path.display());
            std::process::exit(2);
        }
    };
    println!("{name}: per period, state change / component / stored-energy change / |efficiency - last period's|");
    for solver in [Solver::Adaptive, Solver::Euler] {
        for tenth in 1..=9 {
            let mut case = preset.case;
            case.settings.solver = solver;
            case.params.duty = f64::from(tenth) / 10.0;
            let mut obs = Periods(Vec::new());
            if let Err(e) = simulate_with(&case, &mut obs) {
                println!("{} duty {:.1}: {e}", solver.name(), case.params.duty);
                continue;
            }
            let last = obs.0.last().map_or(f64::NAN, |p| p.3);
            let cells: Vec<String> =
                obs.0.iter().map(|(d, k, e, eff)| format!("{d:.1e} {k} {e:.1e} {:.1e}", (eff - last).abs())).collect();
            println!("{} duty {:.1}, {} periods: {}", solver.name(), case.params.duty, obs.0.len(), cells.join(" | "));
        }
    }
}
