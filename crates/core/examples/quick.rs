use softswitch_core::*;
fn main() {
    let mut case = Case::default();
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map(|s| s.as_str()).unwrap_or("design");
    if which == "baseline" || which == "control" {
        let p = &mut case.params;
        p.load_delay = 44e-3;
        p.tank_delay = 7e-3;
        p.tank_pressure = 827e3;
        p.viscosity = 0.0275;
        p.lock_port_series = true;
        p.load_pressure = 5.62e6;
        p.load_line_crack = 124e3;
        p.load_line_cda = 3.3e-6;
        p.preload = 27.3;
        p.spring_rate = 5.38e3;
        p.sleeve_shim = 2.54e-3;
        p.sleeve_hole_diameter = 5.59e-3;
        p.lock_open_travel = 2.29e-3;
        p.air_switch = 0.04;
        p.air_back = 0.04;
        p.piston_gap = 31.2e-6;
        p.pump_flow = 3.79e-3 / 60.0;
        p.duty = 0.6;
        if which == "control" {
            p.duty = 0.52;
            p.load_pressure = 5.63e6;
            p.pump_flow = 3.78e-3 / 60.0;
            case.circuit = Circuit::Locked { displacement: 0.0 };
        }
    }
    if let Some(d) = args.get(2) {
        case.params.duty = d.parse().unwrap();
    }
    let t0 = std::time::Instant::now();
    let o = simulate::simulate(&case).unwrap();
    let el = t0.elapsed();
    println!("{:#?}", o.report);
    println!("wall {:?}, per period {:?}", el, el / o.report.periods_simulated);
}
