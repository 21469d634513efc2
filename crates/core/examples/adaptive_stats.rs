//! Prints the adaptive solver's work counters and step-size histogram for a preset (diagnostics).
//!
//! `cargo run --release -p softswitch-core --features preset --example adaptive_stats -- baseline [rtol] [atol] [bs32|dp54]`
use softswitch_core::preset::load;
use softswitch_core::simulate::{Observer, Sample};
use softswitch_core::solver::adaptive::{self, Method, Options};
use std::path::PathBuf;

struct Hist {
    last_t: f64,
    bins: [u64; 12],
    by_phase: [u64; 30],
    period: u32,
    window: Option<(f64, f64)>,
    show_period: u32,
}

impl Observer for Hist {
    fn observe(&mut self, s: &Sample) {
        let h = s.t - self.last_t;
        self.last_t = s.t;
        if s.period != self.period {
            self.period = s.period;
            self.bins = [0; 12];
            self.by_phase = [0; 30];
        }
        let b = (-(h.max(1e-12)).log10()).floor().clamp(0.0, 11.0) as usize;
        self.bins[b] += 1;
        if let Some((a, b)) = self.window {
            if s.period == self.show_period && s.phase >= a && s.phase <= b {
                // the trace row names the first soft switch's parts
                let r = softswitch_core::trace::TraceRow::from_sample(s);
                println!(
                    "{:.7} h={:.2e} ps={:.4e} pb={:.4e} x={:.4e} v={:.3e} xl={:.3e} xt={:.3e} lock={:.3e}",
                    s.phase, h, r.p_switch, r.p_back, r.x_piston, r.v_piston, r.x_load_cv, r.x_tank_cv, r.q_lock
                );
            }
        }
        let p = ((s.phase / 0.15) * 30.0).floor().clamp(0.0, 29.0) as usize;
        self.by_phase[p] += 1;
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets");
    let name = args.first().map(String::as_str).unwrap_or("baseline");
    let case = load(&dir.join(format!("{name}.toml"))).unwrap().case;
    let mut o = Options::from_case(&case);
    if let Some(r) = args.get(1) {
        o.rtol = r.parse().unwrap();
    }
    if let Some(a) = args.get(2) {
        o.atol = a.parse().unwrap();
    }
    if let Some(p) = args.get(4) {
        o.laminar_pressure = p.parse().unwrap();
    }
    if let Some(m) = args.get(3) {
        o.method = Method::from_name(m).expect("method: ros23, ros34pw2, ros34pw3, ros4, rodas4, bs32 or dp54");
    }
    let window = std::env::var("WINDOW").ok().map(|w| {
        let (a, b) = w.split_once(',').unwrap();
        (a.parse().unwrap(), b.parse().unwrap())
    });
    let mut h = Hist { last_t: 0.0, bins: [0; 12], by_phase: [0; 30], period: 0, window, show_period: 1 };
    let out = adaptive::simulate_with(&case, &o, &mut h).unwrap();
    println!("{:?}", out.stats);
    println!("periods {} period_steps {}", out.report.periods_simulated, out.report.period.period_steps);
    println!("last period steps by -log10(h): {:?}", h.bins);
    println!("last period steps by phase (T/30 bins): {:?}", h.by_phase);
    println!("{:?}", out.report.period.valve_events);
    println!(
        "unlock {:?} reseat {:?} eff {}",
        out.report.period.unlock_time_s, out.report.period.reseat_time_s, out.report.period.efficiency
    );
}
