fn main() {
    let p = std::env::args().nth(1).unwrap();
    let mut c = softswitch_core::preset::load(std::path::Path::new(&p)).unwrap().case;
    if let Some(dt) = std::env::args().nth(2) {
        c.settings.time_step = dt.parse().unwrap();
    }
    let o = softswitch_core::simulate::simulate(&c).unwrap();
    println!("{:#?}", o.report.ledger);
    let r = o.report;
    println!(
        "eff {} fd {} cvd {} closure {:e} cav {} verdict {:?} peakS {} peakB {} maxx {} periods {} unlock {:?} reseat {:?}",
        r.efficiency,
        r.flow_duty,
        r.control_valve_duty,
        r.closure_error_fraction,
        r.cavitation_steps,
        r.verdict,
        r.peak_switch_pressure_pa,
        r.peak_back_pressure_pa,
        r.max_piston_displacement_m,
        r.periods_simulated,
        r.unlock_time_s,
        r.reseat_time_s
    );
}
