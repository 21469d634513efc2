//! The FMU's logic through its Rust API and its C ABI (the FMPy tests in `test.sh` check the
//! packaged FMU).

use super::*;
use softswitch_core::simulate::NoObserver;
use softswitch_core::solver::adaptive;

fn baseline_like() -> Case {
    let mut case = Case::default();
    case.settings.solver = Solver::Adaptive;
    case
}

/// Pump and load energies of the periodic run's last period with `max_periods` periods.
fn periodic(case: &Case, periods: u32) -> (f64, f64, f64) {
    let mut c = *case;
    c.settings.max_periods = periods;
    let o = adaptive::simulate_with(&c, &Options::from_case(&c), &mut NoObserver).unwrap();
    assert_eq!(o.report.periods_simulated, periods);
    (o.report.energy_pump_j, o.report.energy_load_j, o.report.peak_switch_pressure_pa)
}

/// Run `periods` periods in steps of `h`, the valve driven by `command(t)` (or the internal
/// PWM); the energies and the switched-volume peak of the last period.
fn fmu_run(case: &Case, periods: u32, h: f64, internal: bool) -> (f64, f64, f64) {
    let mut inst = Instance::new("test", *case);
    inst.internal_pwm = internal;
    inst.start_run().unwrap();
    let period = case.params.period;
    let steps = (periods as f64 * period / h).round() as usize;
    let per = (period / h).round() as usize;
    let (mut e0, mut peak) = ((0.0, 0.0), 0.0_f64);
    for n in 0..steps {
        let t = n as f64 * h;
        let phase = t - (t / period).floor() * period;
        inst.valve_command = phase + 1e-12 < case.params.duty * period;
        if n == steps - per {
            e0 = (inst.get_real(18).unwrap(), inst.get_real(19).unwrap());
            peak = 0.0;
        }
        inst.do_step(t, h).unwrap();
        peak = peak.max(inst.get_real(20).unwrap());
    }
    (inst.get_real(18).unwrap() - e0.0, inst.get_real(19).unwrap() - e0.1, peak)
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn command_driven_periods_match_the_periodic_run() {
    let case = baseline_like();
    let want = periodic(&case, 2);
    for internal in [false, true] {
        let got = fmu_run(&case, 2, 1e-3, internal);
        assert!(rel(got.0, want.0) < 2e-3, "internal {internal}: pump {} vs {}", got.0, want.0);
        assert!(rel(got.1, want.1) < 2e-3, "internal {internal}: load {} vs {}", got.1, want.1);
        assert!(rel(got.2, want.2) < 2e-3, "internal {internal}: peak {} vs {}", got.2, want.2);
    }
}

#[test]
fn parameters_are_fixed_after_initialization_and_inputs_are_not() {
    let mut inst = Instance::new("test", baseline_like());
    let duty = variables::PARAM_VR_BASE
        + softswitch_core::params::PARAM_SPECS.iter().position(|s| s.key == "duty").unwrap() as u32;
    let flow = variables::PARAM_VR_BASE
        + softswitch_core::params::PARAM_SPECS.iter().position(|s| s.key == "pump_flow_lpm").unwrap() as u32;
    inst.set_real(duty, 0.5).unwrap();
    assert_eq!(inst.get_real(duty), Some(0.5));
    assert!(inst.set_real(duty, 1.5).unwrap_err().contains("out of range"));
    inst.phase = Phase::Stepping;
    inst.start_run().unwrap();
    assert!(inst.set_real(duty, 0.6).unwrap_err().contains("fixed parameter"));
    inst.set_real(flow, 2.0).unwrap();
    inst.valve_command = true;
    inst.do_step(0.0, 0.01).unwrap();
    assert_eq!(inst.run.as_ref().unwrap().inputs.0, 2.0);
    assert!(inst.get_real(12345).is_none());
    assert!(inst.do_step(0.5, 0.01).unwrap_err().contains("the FMU is at"));
}

#[test]
fn circuit_and_locked_displacement_in_either_order() {
    let mut inst = Instance::new("test", baseline_like());
    inst.set_real(VR_LOCKED_DISPLACEMENT, 1.5).unwrap();
    inst.set_integer(VR_CIRCUIT, 1).unwrap();
    assert_eq!(inst.case.circuit, Circuit::Locked { displacement: 1.5e-3 });
    inst.set_real(VR_LOCKED_DISPLACEMENT, 0.5).unwrap();
    assert_eq!(inst.get_real(VR_LOCKED_DISPLACEMENT), Some(0.5));
    assert!(inst.set_integer(VR_CIRCUIT, 7).is_err());
    inst.set_integer(VR_CIRCUIT, 2).unwrap();
    assert_eq!(inst.get_integer(VR_CIRCUIT), Some(2));
}

#[test]
fn file_uris_become_paths() {
    assert_eq!(uri_to_path("file:///srv/a%20b/resources"), PathBuf::from("/srv/a b/resources"));
    assert_eq!(uri_to_path("file:/srv/x"), PathBuf::from("/srv/x"));
    assert_eq!(uri_to_path("file://localhost/srv/x"), PathBuf::from("/srv/x"));
    assert_eq!(uri_to_path("/plain/path"), PathBuf::from("/plain/path"));
    assert_eq!(uri_to_path("file:///t/%zz%4"), PathBuf::from("/t/%zz%4"));
}

/// The C ABI end to end: instantiate from a resources folder, set, initialise, step, read.
#[test]
fn c_abi_runs_a_step() {
    let dir = std::env::temp_dir().join(format!("softswitch-fmu-test-{}", std::process::id()));
    let res = dir.join("resources");
    std::fs::create_dir_all(&res).unwrap();
    std::fs::write(res.join("case.toml"), softswitch_core::preset::to_toml(&baseline_like(), "test")).unwrap();
    let uri = CString::new(format!("file://{}", res.display())).unwrap();
    unsafe {
        let c = fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, c"".as_ptr(), uri.as_ptr(), std::ptr::null(), 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        let on = [1];
        assert_eq!(fmi2SetBoolean(c, [VR_VALVE_COMMAND].as_ptr(), 1, on.as_ptr()), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.05, 1), FMI2_OK);
        let vrs: Vec<u32> = OUTPUTS.iter().map(|o| o.vr).collect();
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()), FMI2_OK);
        assert!(out[0] > 1e6, "P_switch {}", out[0]);
        assert!(out[8] > 0.0, "pump energy {}", out[8]);
        assert_eq!(fmi2GetReal(c, [999].as_ptr(), 1, out.as_mut_ptr()), FMI2_ERROR);
        assert_eq!(fmi2GetFMUstate(c, std::ptr::null_mut()), FMI2_ERROR);
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        fmi2FreeInstance(c);
        let missing = CString::new(format!("file://{}", dir.join("nowhere").display())).unwrap();
        let c =
            fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, c"".as_ptr(), missing.as_ptr(), std::ptr::null(), 0, 0);
        assert!(c.is_null());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A repository preset's case on the FMU's adaptive solver.
fn preset_case(file: &str) -> Case {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(file);
    let mut case = softswitch_core::preset::load(&path).unwrap_or_else(|e| panic!("{file}: {e}")).case;
    case.settings.solver = Solver::Adaptive;
    case
}

/// The circuits added after the thesis' three, chosen by their `circuit` index on an instance
/// that starts as the soft switch: the index selects the circuit, and stepping it reproduces the
/// core's periodic run of the same circuit (so its passive chamber or relief valve is simulated,
/// not dropped).
#[test]
fn dual_and_relief_are_selected_by_index_and_simulated() {
    for (index, file, want_circuit) in [(4, "dual.toml", Circuit::Dual), (6, "relief.toml", Circuit::Relief)] {
        let case = preset_case(file);
        assert_eq!(case.circuit, want_circuit, "{file}");
        let mut start = case;
        start.circuit = Circuit::SoftSwitch;
        let mut inst = Instance::new("test", start);
        inst.set_integer(VR_CIRCUIT, index).unwrap();
        assert_eq!(inst.case.circuit, want_circuit, "index {index}");
        assert_eq!(inst.get_integer(VR_CIRCUIT), Some(index));
        assert_eq!(inst.case, case, "index {index}: only the circuit changed");
        let want = periodic(&case, 2);
        let got = fmu_run(&inst.case, 2, 1e-3, true);
        for (what, g, w) in [("pump", got.0, want.0), ("load", got.1, want.1), ("peak", got.2, want.2)] {
            assert!(rel(g, w) < 2e-3, "{file}: {what} {g} vs {w}");
        }
    }
    // the relief valve caps the switched-volume peak the same circuit without it reaches
    let relief = preset_case("relief.toml");
    let none = Case { circuit: Circuit::NoSoftSwitch, ..relief };
    let (peak_relief, peak_none) = (fmu_run(&relief, 1, 1e-3, true).2, fmu_run(&none, 1, 1e-3, true).2);
    assert!(peak_relief < peak_none, "relief peak {peak_relief} vs none {peak_none}");
}

#[test]
fn a_circuit_index_past_the_last_is_refused_naming_every_allowed_value() {
    let mut inst = Instance::new("test", baseline_like());
    for bad in [7, -1] {
        let e = inst.set_integer(VR_CIRCUIT, bad).unwrap_err();
        assert!(e.starts_with(&format!("circuit = {bad}: allowed ")), "{e}");
        for (i, c) in Circuit::ALL.iter().enumerate() {
            assert!(e.contains(&format!("{i} = {}", c.name())), "{e} lacks {i} = {}", c.name());
        }
    }
    assert_eq!(inst.case.circuit, Circuit::SoftSwitch, "a refused value leaves the circuit as it was");
}

#[test]
fn the_model_description_lists_all_seven_circuits() {
    let (xml, _) = variables::model_description(&preset_case("relief.toml"));
    let line = xml.lines().find(|l| l.contains("name=\"circuit\"")).expect("a circuit variable");
    assert_eq!(Circuit::ALL.len(), 7);
    for (i, c) in Circuit::ALL.iter().enumerate() {
        assert!(line.contains(&format!("{i} = {}", c.name())), "{line} lacks {i} = {}", c.name());
    }
    // its range is exactly the seven, and the start value is the relief preset's index
    assert!(xml.contains("<Integer start=\"6\" min=\"0\" max=\"6\"/>"), "{xml}");
}

/// Outputs 22 and 23 follow the components they name: the passive chamber's displacement stays
/// within its stroke and reaches the periodic run's peak travel (passive preset), the relief
/// flow is the relief law of the output pressure at every communication point and opens during
/// the run (relief preset), and both stay 0 on the soft switch, which has neither component.
#[test]
fn passive_displacement_and_relief_flow_are_outputs() {
    let run = |case: &Case| {
        let mut inst = Instance::new("test", *case);
        inst.internal_pwm = true;
        inst.start_run().unwrap();
        let h = 1e-4;
        let steps = (2.0 * case.params.period / h).round() as usize;
        let mut rows = Vec::with_capacity(steps);
        for n in 0..steps {
            inst.do_step(n as f64 * h, h).unwrap();
            rows.push((inst.get_real(10).unwrap(), inst.get_real(22).unwrap(), inst.get_real(23).unwrap()));
        }
        rows
    };
    let passive = preset_case("passive.toml");
    let mut two = passive;
    two.settings.max_periods = 2;
    let report = adaptive::simulate_with(&two, &Options::from_case(&two), &mut NoObserver).unwrap().report;
    let rows = run(&passive);
    let max_x = rows.iter().map(|r| r.1).fold(0.0, f64::max);
    assert!(rows.iter().all(|r| (0.0..=passive.params.passive.stroke).contains(&r.1)));
    let want = report.max_passive_displacement_m;
    assert!(want > 0.0 && rel(max_x, want) < 0.05, "passive travel {max_x} vs the periodic run's {want}");

    let relief = preset_case("relief.toml");
    let r = relief.params.relief;
    let rows = run(&relief);
    for &(p, _, q) in &rows {
        let law = softswitch_core::relief::flow(r.gain, p, relief.params.tank_pressure, r.crack_pressure);
        assert!((q - law).abs() <= 1e-12 * law.abs().max(1e-12), "relief flow {q} at {p} Pa, law {law}");
    }
    assert!(rows.iter().any(|r| r.2 > 0.0), "the relief valve never opened");

    for &(_, x, q) in &run(&baseline_like()) {
        assert_eq!((x, q), (0.0, 0.0), "soft-switch has no passive chamber or relief valve");
    }
}

/// Run `f` on another thread and fail if it has not finished within `secs` seconds, so a
/// regression that spins fails the test instead of hanging the suite.
fn within<T: Send + 'static>(secs: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(std::time::Duration::from_secs(secs)) {
        Ok(v) => v,
        Err(_) => panic!("{what}: did not finish within {secs} s (a loop without progress?)"),
    }
}

/// With `internal_pwm` every doStep of 1 ms returns and ends exactly at t0 + h, at the periods
/// and communication points where `(k + 1) * period` rounded to the FMU's time and the old
/// schedule arithmetic took zero-length sub-steps for ever (0.15 s at doStep(4.649, 0.001),
/// 0.12 s at 1.32 s, 1/3 s at 2.333 s, ...).
#[test]
fn internal_pwm_do_steps_advance_past_every_period_boundary() {
    for (period, until) in [(0.15_f64, 4.7_f64), (0.12, 1.4), (0.09, 1.4), (1.0 / 3.0, 2.4), (0.17, 2.3), (0.11, 2.6)] {
        let mut case = baseline_like();
        case.params.period = period;
        let h: f64 = 1e-3;
        let steps = (until / h).round() as usize;
        within(120, &format!("period {period}"), move || {
            let mut inst = Instance::new("test", case);
            inst.internal_pwm = true;
            inst.start_run().unwrap();
            for n in 0..steps {
                let t0 = n as f64 * h;
                if let Err(e) = inst.do_step(t0, h) {
                    panic!("period {period}: doStep({t0}, {h}): {e}");
                }
                let now = inst.run.as_ref().unwrap().stepper.time();
                assert_eq!(now, t0 + h, "period {period}: doStep({t0}, {h}) ended at {now}");
            }
        });
    }
}

/// The internal PWM's stretches, for many periods and times at, just below and just above
/// (computed several ways) multiples of the period and the schedule's breakpoints: each ends
/// strictly after its start and at most one period later, and a walk through them from any
/// start crosses a 1 ms communication step in a handful of stretches.
#[test]
fn internal_pwm_stretches_always_advance() {
    let mut periods: Vec<f64> = (1..=400).map(|i| i as f64 * 0.005).collect();
    periods.extend([1.0 / 3.0, 0.1, 0.7, 1e-3, 0.0123456789, 2.0 / 7.0, 9.99]);
    // a few irregular periods from a fixed linear congruential sequence
    let mut x: u64 = 12345;
    for _ in 0..100 {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        periods.push(1e-3 + (x >> 11) as f64 / (1u64 << 53) as f64);
    }
    let mut checked = 0usize;
    for &period in &periods {
        let sched = Schedule { period, t_off: 0.6 * period, load_delay: 0.3 * period, tank_delay: 0.05 * period };
        let mut sum = 0.0;
        for k in 1..=600u32 {
            sum += period;
            let exact = k as f64 * period;
            let mut times = vec![exact, sum, (k - 1) as f64 * period + period, exact.next_down(), exact.next_up()];
            times.extend(sched.breakpoints().iter().map(|bp| (k - 1) as f64 * period + bp));
            for a in times {
                let (b, _) = pwm_stretch(&sched, a).unwrap_or_else(|e| panic!("period {period}, t = {a}: {e}"));
                assert!(b > a && b - a <= period * (1.0 + 1e-9), "period {period}: stretch [{a}, {b}]");
                checked += 1;
            }
        }
        // a walk over one communication step from just before a boundary ends in few stretches
        let t0 = (50.0 * period).next_down() - 5e-4;
        let (mut a, t1, mut n) = (t0, t0 + 1e-3, 0);
        while a < t1 {
            a = pwm_stretch(&sched, a).unwrap().0.min(t1);
            n += 1;
            assert!(n <= 4 * (1e-3 / period).ceil() as usize + 8, "period {period}: {n} stretches in 1 ms");
        }
    }
    assert!(checked > 1_000_000);
}
