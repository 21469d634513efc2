//! # softswitch-fmu
//!
//! The softswitch circuit as an FMI 2.0 co-simulation FMU: a small hand-written C ABI (the
//! `fmi2*` functions) over the core's adaptive solver, advanced between communication points by
//! [`softswitch_core::solver::adaptive::advance::Stepper`] with every port edge, stop, seat and
//! lock-port event inside a step handled inside.
//!
//! - **Inputs**: `valve_command` (Boolean; the spool follows with the valve's delays,
//!   [`valve_command::Command`]), `pump_flow_lpm` and `load_pressure_mpa` (held over each step).
//! - **Outputs**: both chamber pressures, the flows to load and to tank, piston displacement,
//!   spool position, the passive chamber's displacement and the relief flow (0 without them), the cumulative pump and load energies, and the pressure peaks of the last
//!   step ([`variables::OUTPUTS`]).
//! - **Parameters**: the preset keys in their units ([`variables`]), `circuit` (the index in
//!   `Circuit::ALL`: 0 soft-switch, 1 locked, 2 none, 3 passive, 4 dual, 5 check-valve, 6 relief,
//!   7 accumulator;
//!   any other value is refused with that list), `locked_displacement_mm` (circuit 1 only: on
//!   any other circuit a value other than its start value fails fmi2ExitInitializationMode, as
//!   the command line refuses the key there), and `internal_pwm` (run the preset's own PWM
//!   instead of the command input).
//! - **State machine** (FMI 2.0): fmi2Instantiate returns NULL for a GUID other than the model
//!   description's; fmi2SetupExperiment and fmi2EnterInitializationMode only after
//!   instantiation (or fmi2Reset), fmi2ExitInitializationMode once after entering, fmi2DoStep
//!   not past a stop time the importer defined. Each refusal is fmi2Error (NULL) with a line
//!   through the logger callback.
//!
//! Start values come from the case in the FMU's `resources/case.toml`, written with the
//! `modelDescription.xml` by the `softswitch-fmu-description` generator (`build.sh`).
//! `fmi2SetupExperiment`'s tolerance, when given, sets rtol (and atol = rtol / 10).

pub mod valve_command;
pub mod variables;

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use softswitch_core::keys::spec;
use softswitch_core::model::Model;
use softswitch_core::params::Kind;
use softswitch_core::simulate::Sample;
use softswitch_core::solver::adaptive::Options;
use softswitch_core::solver::adaptive::advance::{self, Stepper};
use softswitch_core::trace::TraceRow;
use softswitch_core::valve::{Schedule, SpoolMotion};
use softswitch_core::{Case, Circuit, Solver};
use valve_command::Command;
use variables::{
    OUTPUTS, Role, VR_CIRCUIT, VR_INTERNAL_PWM, VR_LOCKED_DISPLACEMENT, VR_VALVE_COMMAND, param_spec, role,
};

/// `fmi2Status`.
pub type Fmi2Status = c_int;
/// fmi2OK.
pub const FMI2_OK: Fmi2Status = 0;
/// fmi2Warning.
pub const FMI2_WARNING: Fmi2Status = 1;
/// fmi2Discard.
pub const FMI2_DISCARD: Fmi2Status = 2;
/// fmi2Error.
pub const FMI2_ERROR: Fmi2Status = 3;
/// fmi2Fatal.
pub const FMI2_FATAL: Fmi2Status = 4;
/// `fmi2CoSimulation` of `fmi2Type`.
pub const FMI2_COSIMULATION: c_int = 1;
/// `fmi2Terminated` of `fmi2StatusKind`.
pub const FMI2_TERMINATED: c_int = 3;

/// `fmi2CallbackLogger`: `(env, instance, status, category, format, ...)`.
pub type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// Logger (may be null).
    pub logger: Option<Logger>,
    /// allocateMemory (unused: this FMU allocates with Rust's allocator).
    pub allocate_memory: *mut c_void,
    /// freeMemory (unused).
    pub free_memory: *mut c_void,
    /// stepFinished (unused: steps are synchronous).
    pub step_finished: *mut c_void,
    /// componentEnvironment, passed back to the logger.
    pub component_environment: *mut c_void,
}

/// Where an instance is in the FMI 2.0 co-simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
    Failed,
}

/// A running simulation.
struct Run {
    model: Model,
    stepper: Stepper,
    command: Command,
    /// Inputs the model was built with (pump flow, load pressure; key units).
    inputs: (f64, f64),
    /// Each node's pressure peak over the last communication step, Pa.
    peaks: [f64; softswitch_core::components::MAX_NODES],
}

/// Each node's pressure in state `s`, Pa (the peaks' starting values).
fn node_pressures(model: &Model, s: &softswitch_core::State) -> [f64; softswitch_core::components::MAX_NODES] {
    let n = model.system().n_nodes;
    let mut p = [0.0; softswitch_core::components::MAX_NODES];
    p[..n].copy_from_slice(&model.pressures(s)[..n]);
    p
}

/// One FMU instance.
pub struct Instance {
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    logging: bool,
    /// The case from the resources: what fmi2Reset returns to.
    start: Case,
    case: Case,
    /// The locked displacement, mm, as last set (or the start value): kept for when `circuit`
    /// becomes 1 after it is set, and compared with the start value on the other circuits.
    locked_mm: f64,
    valve_command: bool,
    internal_pwm: bool,
    tolerance: Option<f64>,
    /// The stop time of fmi2SetupExperiment, s, when the importer defined one: no step past it.
    stop_time: Option<f64>,
    phase: Phase,
    run: Option<Run>,
}

impl Instance {
    /// A new instance with the start values of `case`.
    pub fn new(name: &str, case: Case) -> Self {
        Instance {
            name: CString::new(name.replace('\0', "")).unwrap_or_default(),
            logger: None,
            env: std::ptr::null_mut(),
            logging: false,
            start: case,
            case,
            locked_mm: locked_mm(&case),
            valve_command: false,
            internal_pwm: false,
            tolerance: None,
            stop_time: None,
            phase: Phase::Instantiated,
            run: None,
        }
    }

    /// Replace the start values (and the current ones) by those of `case`.
    pub fn set_start(&mut self, case: Case) {
        self.start = case;
        self.case = case;
        self.locked_mm = locked_mm(&case);
    }

    fn log(&self, status: Fmi2Status, msg: &str) {
        if let Some(logger) = self.logger {
            if status == FMI2_OK && !self.logging {
                return;
            }
            let category = if status >= FMI2_ERROR { c"logStatusError" } else { c"logAll" };
            let text = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            // SAFETY: the importer's logger takes a printf format; "%s" with one C string.
            unsafe { logger(self.env, self.name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), text.as_ptr()) };
        }
    }

    fn fail(&mut self, msg: &str) -> Fmi2Status {
        self.log(FMI2_ERROR, msg);
        FMI2_ERROR
    }

    fn settable(&self) -> bool {
        matches!(self.phase, Phase::Instantiated | Phase::Initialization)
    }

    /// The solver options: the case's, with the experiment's tolerance if it gave one.
    fn options(&self) -> Options {
        let mut case = self.case;
        if let Some(tol) = self.tolerance {
            case.settings.rtol = tol;
            case.settings.atol = tol / 10.0;
        }
        Options::from_case(&case)
    }

    /// Build the model and the stepper at time 0 from the parameters set.
    pub fn start_run(&mut self) -> Result<(), String> {
        let mut case = self.case;
        case.settings.solver = Solver::Adaptive;
        // the command line's rule: locked_displacement_mm only on the circuit that locks the
        // piston (its start value, which importers may set back, is not a choice)
        let start_mm = locked_mm(&self.start);
        if !matches!(case.circuit, Circuit::Locked { .. }) && self.locked_mm != start_mm {
            return Err(format!(
                "locked_displacement_mm = {} applies only with circuit = 1 (locked), and the circuit is {} ({}): \
                 set circuit = 1 too, or leave locked_displacement_mm at its start value {start_mm}",
                self.locked_mm,
                variables::circuit_index(&case.circuit),
                case.circuit.name()
            ));
        }
        case.validate().map_err(|e| format!("invalid parameters: {e}"))?;
        let opts = self.options();
        let model = advance::model(&case, &opts).map_err(|e| format!("invalid parameters: {e}"))?;
        let stepper = Stepper::new(&model, &opts);
        let p = &case.params;
        let s = stepper.state();
        self.run = Some(Run {
            model,
            stepper,
            command: Command::new(p.load_delay, p.tank_delay),
            inputs: (input_value(&case, 0), input_value(&case, 1)),
            peaks: node_pressures(&model, &s),
        });
        Ok(())
    }

    /// Advance by one communication step from `t0` to `t0 + h`.
    pub fn do_step(&mut self, t0: f64, h: f64) -> Result<(), String> {
        let internal = self.internal_pwm;
        let command = self.valve_command;
        let case = self.case;
        let opts = self.options();
        let run = self.run.as_mut().ok_or("doStep before initialization")?;
        let now = run.stepper.time();
        if !(h >= 0.0 && h.is_finite()) {
            return Err(format!("communication step {h}: allowed a finite number >= 0"));
        }
        if (t0 - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(format!("doStep at t = {t0} s, but the FMU is at t = {now} s"));
        }
        if let Some(stop) = self.stop_time {
            if t0 + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(format!(
                    "doStep({t0}, {h}) ends at t = {} s, past the stop time {stop} s of fmi2SetupExperiment",
                    t0 + h
                ));
            }
        }
        // the inputs held over this step
        let inputs = (input_value(&case, 0), input_value(&case, 1));
        if inputs != run.inputs {
            run.model = advance::model(&case, &opts).map_err(|e| format!("inputs out of range at t = {t0} s: {e}"))?;
            run.inputs = inputs;
        }
        if !internal {
            run.command.set(command, now);
        }
        let t1 = t0 + h;
        let sched = run.model.c.schedule;
        loop {
            let a = run.stepper.time();
            if a >= t1 {
                break;
            }
            let (b, motion) = if internal {
                // the preset's own PWM: Eq 4.3's schedule, split at its breakpoints
                let (next, motion) = pwm_stretch(&sched, a)?;
                (next.min(t1), motion)
            } else {
                let b = run.command.next_change(a + 1e-12).min(t1);
                (b, run.command.motion(0.5 * (a + b)))
            };
            // every sub-step must advance: one that does not is an error, never a spin
            if b.is_nan() || b <= a {
                return Err(format!("no progress at t = {a} s: a sub-step to t = {b} s (doStep({t0}, {h}))"));
            }
            run.stepper.advance(&run.model, motion, b).map_err(|e| format!("simulation failed: {e}"))?;
            if run.stepper.time() <= a {
                return Err(format!("no progress at t = {a} s: the solver did not advance (doStep({t0}, {h}))"));
            }
        }
        run.peaks = run.stepper.take_peaks();
        Ok(())
    }

    /// Current value of output `vr`.
    fn output(&self, vr: u32) -> Option<f64> {
        let o = OUTPUTS.iter().find(|o| o.vr == vr)?;
        let fresh;
        let (model, s, eval, integrals, peaks) = match &self.run {
            Some(r) => (&r.model, r.stepper.state(), r.stepper.eval(&r.model), *r.stepper.integrals(), r.peaks),
            None => {
                fresh = Model::new(&self.case).ok()?;
                let s = fresh.initial_state();
                (&fresh, s, fresh.eval(&s), Default::default(), node_pressures(&fresh, &s))
            }
        };
        // the trace's columns: the same parts (the first soft switch's) by the same names
        let row = TraceRow::from_sample(&Sample {
            model,
            period: 0,
            t: 0.0,
            phase: 0.0,
            load_command: false,
            state: &s,
            eval: &eval,
        });
        let back_peak = model.c.roles.back.map_or(0.0, |b| peaks[b]);
        Some(match o.name {
            "p_switch_pa" => row.p_switch,
            "p_back_pa" => row.p_back,
            "q_valve_load_m3s" => row.q_valve_load,
            "q_load_cv_m3s" => row.q_load_cv,
            "q_valve_tank_m3s" => row.q_valve_tank,
            "q_lock_m3s" => row.q_lock,
            "x_piston_m" => row.x_piston,
            "spool_m" => row.spool,
            "energy_pump_j" => integrals.pump_j(),
            "energy_load_j" => integrals.load_j(),
            "p_switch_peak_pa" => peaks[0],
            "p_back_peak_pa" => back_peak,
            "x_passive_m" => row.x_passive,
            "q_relief_m3s" => row.q_relief,
            _ => return None,
        })
    }

    /// Read a Real variable.
    pub fn get_real(&self, vr: u32) -> Option<f64> {
        if let Some(v) = self.output(vr) {
            return Some(v);
        }
        if vr == VR_LOCKED_DISPLACEMENT {
            return Some(match self.case.circuit {
                Circuit::Locked { displacement } => displacement * 1e3,
                _ => self.locked_mm,
            });
        }
        let s = param_spec(vr).filter(|s| s.kind == Kind::Real)?;
        Some((s.get)(&self.case) / s.scale)
    }

    /// Set a Real variable (parameters before initialisation ends, inputs any time).
    pub fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
        if vr == VR_LOCKED_DISPLACEMENT {
            self.need_settable("locked_displacement_mm")?;
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("locked_displacement_mm = {v}: allowed >= 0 mm"));
            }
            // kept as given (mm), so the start value an importer sets back compares equal
            self.locked_mm = v;
            if let Circuit::Locked { displacement } = &mut self.case.circuit {
                *displacement = v * 1e-3;
            }
            return Ok(());
        }
        let s = param_spec(vr).filter(|s| s.kind == Kind::Real).ok_or(format!("no Real variable {vr}"))?;
        if role(s) == Role::Parameter {
            self.need_settable(s.key)?;
        }
        s.check(v * s.scale).map_err(|e| e.to_string())?;
        (s.set)(&mut self.case, v * s.scale);
        Ok(())
    }

    fn need_settable(&self, key: &str) -> Result<(), String> {
        if self.settable() {
            Ok(())
        } else {
            Err(format!("{key} is a fixed parameter: set it before fmi2ExitInitializationMode"))
        }
    }

    /// Read an Integer variable.
    pub fn get_integer(&self, vr: u32) -> Option<i32> {
        if vr == VR_CIRCUIT {
            return Some(variables::circuit_index(&self.case.circuit));
        }
        let s = param_spec(vr).filter(|s| s.kind == Kind::Integer)?;
        Some(((s.get)(&self.case) / s.scale) as i32)
    }

    /// Set an Integer variable.
    pub fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), String> {
        if vr == VR_CIRCUIT {
            self.need_settable("circuit")?;
            let held = match self.case.circuit {
                Circuit::Locked { displacement } => displacement,
                _ => self.locked_mm * 1e-3,
            };
            self.case.circuit = variables::circuit_of_index(v, held)
                .ok_or_else(|| format!("circuit = {v}: allowed {}", variables::circuit_choices()))?;
            return Ok(());
        }
        let s = param_spec(vr).filter(|s| s.kind == Kind::Integer).ok_or(format!("no Integer variable {vr}"))?;
        self.need_settable(s.key)?;
        s.check(v as f64 * s.scale).map_err(|e| e.to_string())?;
        (s.set)(&mut self.case, v as f64 * s.scale);
        Ok(())
    }

    /// Read a Boolean variable.
    pub fn get_boolean(&self, vr: u32) -> Option<bool> {
        match vr {
            VR_VALVE_COMMAND => Some(self.valve_command),
            VR_INTERNAL_PWM => Some(self.internal_pwm),
            _ => param_spec(vr).filter(|s| s.kind == Kind::Bool).map(|s| (s.get)(&self.case) != 0.0),
        }
    }

    /// Set a Boolean variable.
    pub fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), String> {
        match vr {
            VR_VALVE_COMMAND => self.valve_command = v,
            VR_INTERNAL_PWM => {
                self.need_settable("internal_pwm")?;
                self.internal_pwm = v;
            }
            _ => {
                let s = param_spec(vr).filter(|s| s.kind == Kind::Bool).ok_or(format!("no Boolean variable {vr}"))?;
                self.need_settable(s.key)?;
                (s.set)(&mut self.case, if v { 1.0 } else { 0.0 });
            }
        }
        Ok(())
    }
}

/// The internal PWM's stretch of constant spool motion that starts at time `a`: where it ends
/// (the first breakpoint of Eq 4.3's schedule strictly after `a`) and the motion over it.
///
/// The cycle k is stepped until k T <= a < (k + 1) T as computed, because `floor(a / T)` can be
/// one off when `(k + 1) T` rounds to `a` (which used to give zero-length stretches for ever).
/// An error, never a stretch that does not advance, when no such cycle is found.
fn pwm_stretch(sched: &Schedule, a: f64) -> Result<(f64, SpoolMotion), String> {
    let period = sched.period;
    let mut k = (a / period).floor();
    for _ in 0..4 {
        if k * period > a {
            k -= 1.0;
        } else if (k + 1.0) * period <= a {
            k += 1.0;
        } else {
            break;
        }
    }
    let start = k * period;
    let mut next = (k + 1.0) * period;
    if !(start <= a && next > a) {
        return Err(format!("internal PWM: no schedule breakpoint found after t = {a} s (period {period} s)"));
    }
    for bp in sched.breakpoints() {
        let t = start + bp;
        if t > a && t < next {
            next = t;
        }
    }
    let mid = 0.5 * (a + next);
    Ok((next, sched.motion(mid - start)))
}

/// The locked displacement of a case in mm (0 unless it is locked).
fn locked_mm(case: &Case) -> f64 {
    match case.circuit {
        Circuit::Locked { displacement } => displacement * 1e3,
        _ => 0.0,
    }
}

/// Value of input `i` ([`variables::INPUT_KEYS`]) in the case, in the key's unit.
fn input_value(case: &Case, i: usize) -> f64 {
    spec(variables::INPUT_KEYS[i]).map(|s| (s.get)(case) / s.scale).unwrap_or(0.0)
}

/// The path of a `file:` URI (`file:///a/b`, `file:/a/b`, percent-escapes decoded), or the text
/// itself when it is not one.
pub fn uri_to_path(uri: &str) -> PathBuf {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let Some(b) = std::str::from_utf8(&bytes[i + 1..i + 3]).ok().and_then(|h| u8::from_str_radix(h, 16).ok())
            {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

/// The case of an FMU's resources folder (`case.toml`, written by the generator).
pub fn resource_case(resources: &std::path::Path) -> Result<Case, String> {
    let p = resources.join("case.toml");
    softswitch_core::preset::load(&p).map(|preset| preset.case).map_err(|e| e.to_string())
}

// ---------------------------------------------------------------------------------------------
// The C ABI. Every function takes the instance pointer fmi2Instantiate returned; a null pointer
// or a panic inside gives fmi2Error / fmi2Fatal instead of undefined behaviour.

/// Run `f` on the instance behind `c`; a panic becomes fmi2Fatal.
///
/// # Safety
/// `c` is null or a pointer returned by [`fmi2Instantiate`] and not yet freed.
unsafe fn with(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Fmi2Status) -> Fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    // SAFETY: by the contract above.
    let inst = unsafe { &mut *(c as *mut Instance) };
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(_) => {
            inst.phase = Phase::Failed;
            FMI2_FATAL
        }
    }
}

/// Build a slice from a C array (empty for a null pointer or zero length).
///
/// # Safety
/// `p` points to `n` valid elements, or is null.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> &'a [T] {
    if p.is_null() || n == 0 { &[] } else { unsafe { std::slice::from_raw_parts(p, n) } }
}

/// # Safety
/// `p` points to `n` writable elements, or is null.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> &'a mut [T] {
    if p.is_null() || n == 0 { &mut [] } else { unsafe { std::slice::from_raw_parts_mut(p, n) } }
}

/// # Safety
/// `s` is null or a NUL-terminated string.
unsafe fn text(s: *const c_char) -> String {
    if s.is_null() { String::new() } else { unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned() }
}

/// fmi2GetTypesPlatform.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// fmi2GetVersion.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: reads the start values from `<resources>/case.toml`; NULL (with a log
/// line) for a GUID other than that of the model description generated for them.
///
/// # Safety
/// The strings are null or NUL-terminated; `functions` is null or points to the callbacks.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let name = unsafe { text(instance_name) };
    let guid = unsafe { text(guid) };
    let resources = uri_to_path(&unsafe { text(resource_location) });
    let (logger, env) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        let f = unsafe { &*functions };
        (f.logger, f.component_environment)
    };
    let made = catch_unwind(AssertUnwindSafe(|| {
        let mut inst = Instance::new(&name, Case::default());
        inst.logger = logger;
        inst.env = env;
        inst.logging = logging_on != 0;
        if fmu_type != FMI2_COSIMULATION {
            inst.log(FMI2_ERROR, "this FMU supports co-simulation only");
            return None;
        }
        match resource_case(&resources) {
            Ok(case) => {
                // the GUID of the model description the generator made for these start values
                let want = variables::model_description(&case).1;
                if guid != want {
                    inst.log(
                        FMI2_ERROR,
                        &format!("GUID \"{guid}\" is not this FMU's {want} (a modelDescription.xml of another build?)"),
                    );
                    return None;
                }
                inst.set_start(case);
                Some(inst)
            }
            Err(e) => {
                inst.log(FMI2_ERROR, &format!("cannot read the FMU's start values: {e}"));
                None
            }
        }
    }));
    match made {
        Ok(Some(inst)) => Box::into_raw(Box::new(inst)) as *mut c_void,
        _ => std::ptr::null_mut(),
    }
}

/// fmi2FreeInstance.
///
/// # Safety
/// `c` is null or an instance not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    }
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            i.logging = logging_on != 0;
            FMI2_OK
        })
    }
}

/// fmi2SetupExperiment: a given tolerance becomes the solver's rtol (atol = rtol / 10); a given
/// stop time is the last time fmi2DoStep may reach.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    tolerance_defined: c_int,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            if i.phase != Phase::Instantiated {
                return i.fail("fmi2SetupExperiment: allowed only after fmi2Instantiate (or fmi2Reset)");
            }
            if start_time != 0.0 {
                return i.fail("the start time must be 0 (the circuit starts at rest)");
            }
            if tolerance_defined != 0 {
                if !(tolerance > 0.0 && tolerance < 0.1) {
                    return i.fail(&format!("tolerance {tolerance}: allowed 0 < tolerance < 0.1"));
                }
                i.tolerance = Some(tolerance);
            }
            if stop_time_defined != 0 {
                if !(stop_time >= start_time && stop_time.is_finite()) {
                    return i.fail(&format!("stop time {stop_time}: allowed a finite time >= the start time"));
                }
                i.stop_time = Some(stop_time);
            }
            FMI2_OK
        })
    }
}

/// fmi2EnterInitializationMode: once, from the instantiated state.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            if i.phase != Phase::Instantiated {
                return i.fail("fmi2EnterInitializationMode: allowed once, after fmi2Instantiate (or fmi2Reset)");
            }
            i.phase = Phase::Initialization;
            FMI2_OK
        })
    }
}

/// fmi2ExitInitializationMode (once, after fmi2EnterInitializationMode): validates the
/// parameters and starts the run at t = 0.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            if i.phase != Phase::Initialization {
                return i.fail("fmi2ExitInitializationMode: allowed once, after fmi2EnterInitializationMode");
            }
            match i.start_run() {
                Ok(()) => {
                    i.phase = Phase::Stepping;
                    FMI2_OK
                }
                Err(e) => {
                    i.phase = Phase::Failed;
                    i.fail(&e)
                }
            }
        })
    }
}

/// fmi2Terminate.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            i.phase = Phase::Terminated;
            FMI2_OK
        })
    }
}

/// fmi2Reset: back to the start values, before initialisation.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            i.set_start(i.start);
            i.valve_command = false;
            i.internal_pwm = false;
            i.tolerance = None;
            i.stop_time = None;
            i.run = None;
            i.phase = Phase::Instantiated;
            FMI2_OK
        })
    }
}

/// Get or set `n` values, failing on the first unknown value reference or bad value.
fn each<T>(
    i: &mut Instance,
    vrs: &[u32],
    mut f: impl FnMut(&mut Instance, u32, usize) -> Result<T, String>,
) -> Fmi2Status {
    for (k, &vr) in vrs.iter().enumerate() {
        if let Err(e) = f(i, vr, k) {
            return i.fail(&e);
        }
    }
    FMI2_OK
}

/// fmi2GetReal.
///
/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const u32, n: usize, value: *mut f64) -> Fmi2Status {
    let (vrs, out) = unsafe { (slice(vr, n), slice_mut(value, n)) };
    unsafe {
        with(c, |i| {
            each(i, vrs, |i, vr, k| {
                out[k] = i.get_real(vr).ok_or(format!("no Real variable with value reference {vr}"))?;
                Ok(())
            })
        })
    }
}

/// fmi2GetInteger.
///
/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> Fmi2Status {
    let (vrs, out) = unsafe { (slice(vr, n), slice_mut(value, n)) };
    unsafe {
        with(c, |i| {
            each(i, vrs, |i, vr, k| {
                out[k] = i.get_integer(vr).ok_or(format!("no Integer variable with value reference {vr}"))?;
                Ok(())
            })
        })
    }
}

/// fmi2GetBoolean.
///
/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> Fmi2Status {
    let (vrs, out) = unsafe { (slice(vr, n), slice_mut(value, n)) };
    unsafe {
        with(c, |i| {
            each(i, vrs, |i, vr, k| {
                out[k] =
                    c_int::from(i.get_boolean(vr).ok_or(format!("no Boolean variable with value reference {vr}"))?);
                Ok(())
            })
        })
    }
}

/// fmi2GetString: this FMU has no String variables.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    unsafe { with(c, |i| if n == 0 { FMI2_OK } else { i.fail("this FMU has no String variables") }) }
}

/// fmi2SetReal.
///
/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const u32, n: usize, value: *const f64) -> Fmi2Status {
    let (vrs, vals) = unsafe { (slice(vr, n), slice(value, n)) };
    unsafe { with(c, |i| each(i, vrs, |i, vr, k| i.set_real(vr, vals[k]))) }
}

/// fmi2SetInteger.
///
/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> Fmi2Status {
    let (vrs, vals) = unsafe { (slice(vr, n), slice(value, n)) };
    unsafe { with(c, |i| each(i, vrs, |i, vr, k| i.set_integer(vr, vals[k]))) }
}

/// fmi2SetBoolean.
///
/// # Safety
/// `vr` and `value` point to `n` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> Fmi2Status {
    let (vrs, vals) = unsafe { (slice(vr, n), slice(value, n)) };
    unsafe { with(c, |i| each(i, vrs, |i, vr, k| i.set_boolean(vr, vals[k] != 0))) }
}

/// fmi2SetString: this FMU has no String variables.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    unsafe { with(c, |i| if n == 0 { FMI2_OK } else { i.fail("this FMU has no String variables") }) }
}

/// fmi2DoStep: advance from `t` by `h` with the inputs set now.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_prior_state: c_int) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            if i.phase != Phase::Stepping {
                return i.fail("fmi2DoStep outside step mode (after fmi2ExitInitializationMode, before an error)");
            }
            match i.do_step(t, h) {
                Ok(()) => FMI2_OK,
                Err(e) => {
                    i.phase = Phase::Failed;
                    i.fail(&e)
                }
            }
        })
    }
}

/// fmi2CancelStep: steps are synchronous, there is nothing to cancel.
///
/// # Safety
/// `c` is null or a live instance.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    unsafe { with(c, |i| i.fail("fmi2CancelStep: steps are synchronous")) }
}

/// Functions of capabilities this FMU does not declare: they fail with a message.
macro_rules! unsupported {
    ($( $(#[$doc:meta])* $name:ident ( $($arg:ident : $ty:ty),* ); )*) => {$(
        $(#[$doc])*
        ///
        /// # Safety
        /// `c` is null or a live instance.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: *mut c_void, $($arg: $ty),*) -> Fmi2Status {
            $( let _ = $arg; )*
            unsafe { with(c, |i| i.fail(concat!(stringify!($name), " is not supported by this FMU"))) }
        }
    )*};
}

unsupported! {
    /// fmi2GetFMUstate (canGetAndSetFMUstate is false).
    fmi2GetFMUstate(state: *mut *mut c_void);
    /// fmi2SetFMUstate.
    fmi2SetFMUstate(state: *mut c_void);
    /// fmi2FreeFMUstate.
    fmi2FreeFMUstate(state: *mut *mut c_void);
    /// fmi2SerializedFMUstateSize (canSerializeFMUstate is false).
    fmi2SerializedFMUstateSize(state: *mut c_void, size: *mut usize);
    /// fmi2SerializeFMUstate.
    fmi2SerializeFMUstate(state: *mut c_void, bytes: *mut c_char, size: usize);
    /// fmi2DeSerializeFMUstate.
    fmi2DeSerializeFMUstate(bytes: *const c_char, size: usize, state: *mut *mut c_void);
    /// fmi2GetDirectionalDerivative (providesDirectionalDerivative is false).
    fmi2GetDirectionalDerivative(unknown: *const u32, n_unknown: usize, known: *const u32, n_known: usize, dv_known: *const f64, dv_unknown: *mut f64);
    /// fmi2SetRealInputDerivatives (canInterpolateInputs is false).
    fmi2SetRealInputDerivatives(vr: *const u32, n: usize, order: *const c_int, value: *const f64);
    /// fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder is 0).
    fmi2GetRealOutputDerivatives(vr: *const u32, n: usize, order: *const c_int, value: *mut f64);
    /// fmi2GetStatus (steps are synchronous: no pending status).
    fmi2GetStatus(kind: c_int, value: *mut Fmi2Status);
    /// fmi2GetRealStatus.
    fmi2GetRealStatus(kind: c_int, value: *mut f64);
    /// fmi2GetIntegerStatus.
    fmi2GetIntegerStatus(kind: c_int, value: *mut c_int);
    /// fmi2GetStringStatus.
    fmi2GetStringStatus(kind: c_int, value: *mut *const c_char);
}

/// fmi2GetBooleanStatus: `fmi2Terminated` is false (the FMU never asks to stop early).
///
/// # Safety
/// `value` is null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Fmi2Status {
    unsafe {
        with(c, |i| {
            if kind != FMI2_TERMINATED || value.is_null() {
                return i.fail("fmi2GetBooleanStatus: only fmi2Terminated is available");
            }
            *value = 0;
            FMI2_OK
        })
    }
}

#[cfg(test)]
mod tests;
