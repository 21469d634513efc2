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
    (o.report.period.energy_pump_j, o.report.period.energy_load_j, o.report.period.peak_switch_pressure_pa)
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
        + softswitch_core::keys::PARAM_SPECS.iter().position(|s| s.key == "duty").unwrap() as u32;
    let flow = variables::PARAM_VR_BASE
        + softswitch_core::keys::PARAM_SPECS.iter().position(|s| s.key == "pump_flow_lpm").unwrap() as u32;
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
    assert!(inst.set_integer(VR_CIRCUIT, Circuit::ALL.len() as i32).is_err());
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
    let (dir, uri, guid) = resources(&baseline_like(), "test");
    unsafe {
        let c = fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), uri.as_ptr(), std::ptr::null(), 0, 0);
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
            fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), missing.as_ptr(), std::ptr::null(), 0, 0);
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
/// core's periodic run of the same circuit (so its passive chamber, relief valve or accumulator
/// is simulated, not dropped).
#[test]
fn dual_relief_twin_and_accumulator_are_selected_by_index_and_simulated() {
    for (index, file, want_circuit) in [
        (4, "dual.toml", Circuit::Dual),
        (6, "relief.toml", Circuit::Relief),
        (7, "twin.toml", Circuit::Twin),
        (8, "accumulator.toml", Circuit::Accumulator),
    ] {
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
    for bad in [Circuit::ALL.len() as i32, -1] {
        let e = inst.set_integer(VR_CIRCUIT, bad).unwrap_err();
        assert!(e.starts_with(&format!("circuit = {bad}: allowed ")), "{e}");
        for (i, c) in Circuit::ALL.iter().enumerate() {
            assert!(e.contains(&format!("{i} = {}", c.name())), "{e} lacks {i} = {}", c.name());
        }
    }
    assert_eq!(inst.case.circuit, Circuit::SoftSwitch, "a refused value leaves the circuit as it was");
}

#[test]
fn the_model_description_lists_every_circuit() {
    let (xml, _) = variables::model_description(&preset_case("relief.toml"));
    let line = xml.lines().find(|l| l.contains("name=\"circuit\"")).expect("a circuit variable");
    assert_eq!(Circuit::ALL.len(), 9);
    for (i, c) in Circuit::ALL.iter().enumerate() {
        assert!(line.contains(&format!("{i} = {}", c.name())), "{line} lacks {i} = {}", c.name());
    }
    // its range is exactly the nine, and the start value is the relief preset's index
    assert!(xml.contains("<Integer start=\"6\" min=\"0\" max=\"8\"/>"), "{xml}");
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
    let want = report.period.max_passive_displacement_m;
    assert!(want > 0.0 && rel(max_x, want) < 0.05, "passive travel {max_x} vs the periodic run's {want}");

    let relief = preset_case("relief.toml");
    let r = relief.params.relief;
    let rows = run(&relief);
    for &(p, _, q) in &rows {
        let law = softswitch_core::components::relief::flow(r.gain, p, relief.params.tank_pressure, r.crack_pressure);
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
/// What the FMU logged through the logger callback: (status, message).
#[cfg(target_arch = "x86_64")]
type Log = std::sync::Mutex<Vec<(Fmi2Status, String)>>;

/// The tests' logger: appends (status, message) to the [`Log`] behind `env`. The FMU always
/// logs with the format "%s" and one string, so this six-argument function receives it (on
/// x86_64 System V a variadic pointer argument travels like a fixed one); stable Rust cannot
/// define a C-variadic function.
#[cfg(target_arch = "x86_64")]
unsafe extern "C" fn test_logger(
    env: *mut c_void,
    _instance: *const c_char,
    status: Fmi2Status,
    _category: *const c_char,
    _format: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `env` is the &Log of `callbacks`, `message` the FMU's NUL-terminated text.
    let (log, text) = unsafe { (&*(env as *const Log), CStr::from_ptr(message).to_string_lossy().into_owned()) };
    log.lock().unwrap().push((status, text));
}

/// Callbacks whose logger appends to `log`.
#[cfg(target_arch = "x86_64")]
fn callbacks(log: &Log) -> CallbackFunctions {
    type Fixed =
        unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, *const c_char);
    // SAFETY: see `test_logger` (x86_64 only, as the tests that use it).
    let logger = unsafe { std::mem::transmute::<Fixed, Logger>(test_logger as Fixed) };
    CallbackFunctions {
        logger: Some(logger),
        allocate_memory: std::ptr::null_mut(),
        free_memory: std::ptr::null_mut(),
        step_finished: std::ptr::null_mut(),
        component_environment: log as *const Log as *mut c_void,
    }
}

/// The error lines logged since the last call, emptying the log.
#[cfg(target_arch = "x86_64")]
fn errors(log: &Log) -> Vec<String> {
    log.lock().unwrap().drain(..).filter(|(s, _)| *s == FMI2_ERROR).map(|(_, m)| m).collect()
}

/// A resources folder holding `case` as its `case.toml` (a fresh directory per `tag`), its
/// `file:` URI and the GUID the generator writes into the model description of `case`.
fn resources(case: &Case, tag: &str) -> (PathBuf, CString, CString) {
    let dir = std::env::temp_dir().join(format!("softswitch-fmu-{tag}-{}", std::process::id()));
    let res = dir.join("resources");
    std::fs::create_dir_all(&res).unwrap();
    std::fs::write(res.join("case.toml"), softswitch_core::preset::to_toml(case, "test")).unwrap();
    let uri = CString::new(format!("file://{}", res.display())).unwrap();
    let guid = CString::new(variables::model_description(case).1).unwrap();
    (dir, uri, guid)
}

/// fmi2Instantiate refuses a GUID other than the model description's (returns NULL and logs
/// why); the right one instantiates.
#[cfg(target_arch = "x86_64")]
#[test]
fn a_wrong_guid_is_refused_with_a_log_line() {
    let (dir, uri, guid) = resources(&baseline_like(), "guid");
    let log = Log::default();
    let cb = callbacks(&log);
    let wrong = c"{00000000-0000-0000-0000-000000000000}";
    unsafe {
        for bad in [wrong.as_ptr(), c"".as_ptr(), std::ptr::null()] {
            let c = fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, bad, uri.as_ptr(), &cb, 0, 0);
            assert!(c.is_null(), "a wrong GUID was accepted");
            let e = errors(&log);
            assert!(e.len() == 1 && e[0].contains("GUID"), "{e:?}");
        }
        let c = fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0);
        assert!(!c.is_null(), "{:?}", errors(&log));
        fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The FMI 2.0 state machine: a second fmi2EnterInitializationMode, a second
/// fmi2ExitInitializationMode and a doStep past the stop time of fmi2SetupExperiment are each
/// fmi2Error with a log line; a step that ends at the stop time is fine.
#[cfg(target_arch = "x86_64")]
#[test]
fn calls_out_of_order_and_steps_past_the_stop_time_are_errors_with_a_log_line() {
    let (dir, uri, guid) = resources(&baseline_like(), "states");
    let log = Log::default();
    let cb = callbacks(&log);
    unsafe {
        let c = fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.01), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_ERROR, "a second fmi2EnterInitializationMode");
        let e = errors(&log);
        assert!(e.len() == 1 && e[0].contains("fmi2EnterInitializationMode"), "{e:?}");
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK, "{:?}", errors(&log));
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_ERROR, "a second fmi2ExitInitializationMode");
        let e = errors(&log);
        assert!(e.len() == 1 && e[0].contains("fmi2ExitInitializationMode"), "{e:?}");
        assert_eq!(fmi2DoStep(c, 0.0, 0.005, 1), FMI2_OK, "{:?}", errors(&log));
        assert_eq!(fmi2DoStep(c, 0.005, 0.005, 1), FMI2_OK, "a step to the stop time: {:?}", errors(&log));
        assert_eq!(fmi2DoStep(c, 0.01, 0.001, 1), FMI2_ERROR, "a step past the stop time");
        let e = errors(&log);
        assert!(e.len() == 1 && e[0].contains("stop time"), "{e:?}");
        fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `locked_displacement_mm` changed from its start value on a circuit that does not lock the
/// piston (3 = passive) fails fmi2ExitInitializationMode with a log line, as the command line
/// refuses the key there; its start value on such a circuit, and any valid value on circuit 1
/// (locked), initialise.
#[cfg(target_arch = "x86_64")]
#[test]
fn locked_displacement_on_a_circuit_that_does_not_lock_fails_initialization() {
    assert_eq!(Circuit::ALL[3], Circuit::Passive);
    let (dir, uri, guid) = resources(&baseline_like(), "locked");
    let log = Log::default();
    let cb = callbacks(&log);
    let init = |circuit: i32, locked_mm: Option<f64>| unsafe {
        let c = fmi2Instantiate(c"t".as_ptr(), FMI2_COSIMULATION, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        if let Some(mm) = locked_mm {
            assert_eq!(fmi2SetReal(c, [VR_LOCKED_DISPLACEMENT].as_ptr(), 1, [mm].as_ptr()), FMI2_OK);
        }
        assert_eq!(fmi2SetInteger(c, [VR_CIRCUIT].as_ptr(), 1, [circuit].as_ptr()), FMI2_OK);
        let status = fmi2ExitInitializationMode(c);
        fmi2FreeInstance(c);
        status
    };
    assert_eq!(init(3, Some(1.0)), FMI2_ERROR, "circuit 3 with locked_displacement_mm = 1");
    let e = errors(&log);
    assert!(e.len() == 1 && e[0].contains("locked_displacement_mm") && e[0].contains("passive"), "{e:?}");
    assert_eq!(init(3, Some(0.0)), FMI2_OK, "the start value: {:?}", errors(&log));
    assert_eq!(init(3, None), FMI2_OK, "{:?}", errors(&log));
    assert_eq!(init(1, Some(1.0)), FMI2_OK, "{:?}", errors(&log));
    let _ = std::fs::remove_dir_all(&dir);

    // from a locked start: its own displacement set back is no choice, another one is
    let locked = Case { circuit: Circuit::Locked { displacement: 0.3e-3 }, ..baseline_like() };
    for (set_back, ok) in [(None, true), (Some(true), true), (Some(false), false)] {
        let mut inst = Instance::new("test", locked);
        let start = inst.get_real(VR_LOCKED_DISPLACEMENT).unwrap();
        if let Some(same) = set_back {
            inst.set_real(VR_LOCKED_DISPLACEMENT, if same { start } else { 0.5 * start }).unwrap();
        }
        inst.set_integer(VR_CIRCUIT, 3).unwrap();
        assert_eq!(inst.start_run().is_ok(), ok, "locked start {start} mm, set back {set_back:?}, then circuit 3");
    }
}

/// fmi2Instantiate recomputes the GUID from the start values it reads back from case.toml: for
/// every repository preset that is the GUID the generator writes (the case survives the trip).
#[test]
fn every_preset_keeps_its_guid_through_case_toml() {
    let presets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets");
    let files = softswitch_core::preset::files_in(&presets).unwrap();
    assert!(files.len() >= 7, "{files:?}");
    for file in files {
        let case = softswitch_core::preset::load(&file).unwrap().case;
        let tag = format!("guid-{}", file.file_stem().unwrap().to_string_lossy());
        let (dir, _, guid) = resources(&case, &tag);
        let back = resource_case(&dir.join("resources")).unwrap();
        assert_eq!(variables::model_description(&back).1, guid.to_str().unwrap(), "{}", file.display());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Each `min` and `max` attribute of a Real or Integer variable in modelDescription.xml, by
/// variable name.
fn declared_ranges(xml: &str) -> Vec<(String, Option<f64>, Option<f64>)> {
    let attr = |block: &str, name: &str| {
        let key = format!(" {name}=\"");
        let at = block.find(&key)? + key.len();
        block[at..].split('"').next().map(|v| v.parse::<f64>().unwrap())
    };
    xml.split("<ScalarVariable ")
        .skip(1)
        .filter(|b| b.contains("<Real") || b.contains("<Integer"))
        .map(|b| {
            let name = b.split("name=\"").nth(1).and_then(|r| r.split('"').next()).unwrap().to_string();
            let typ = &b[b.find("<Real").or_else(|| b.find("<Integer")).unwrap()..];
            (name, attr(typ, "min"), attr(typ, "max"))
        })
        .collect()
}

/// Every parameter and input takes the `min` and the `max` its modelDescription.xml declares
/// (an importer that honours the attributes may send either), so an exclusive lower bound such
/// as pump_flow_lpm's 0 is declared as a value above it: the set is accepted and the
/// initialisation that follows (each bound alone on the baseline) succeeds or fails only on a
/// relation with another parameter (tank below load pressure, ...), never on the range.
#[test]
fn every_declared_min_and_max_is_accepted() {
    let case = baseline_like();
    let (xml, _) = variables::model_description(&case);
    let ranges = declared_ranges(&xml);
    let flow_min = ranges.iter().find(|r| r.0 == "pump_flow_lpm").and_then(|r| r.1);
    assert!(flow_min.is_some_and(|m| m > 0.0), "pump_flow_lpm's min {flow_min:?}");
    let mut checked = 0;
    for (name, min, max) in ranges {
        let Some((i, s)) = softswitch_core::keys::PARAM_SPECS.iter().enumerate().find(|(_, s)| s.key == name) else {
            continue;
        };
        let vr = variables::PARAM_VR_BASE + i as u32;
        for v in [min, max].into_iter().flatten() {
            let mut inst = Instance::new("test", case);
            let set = match s.kind {
                Kind::Integer => inst.set_integer(vr, v as i32),
                _ => inst.set_real(vr, v),
            };
            assert!(set.is_ok(), "{name} = {v} (declared bound): {set:?}");
            if let Err(e) = inst.start_run() {
                assert!(e.starts_with("invalid parameters: inconsistent parameters"), "{name} = {v}: {e}");
            }
            checked += 1;
        }
    }
    assert!(checked > 60, "{checked} bounds checked");
}
