//! The FMU's variables and its `modelDescription.xml`, both from the core's key table
//! ([`PARAM_SPECS`]): every preset key is a parameter with its unit, range and description,
//! except the two that are inputs (pump flow and load pressure) and the run settings that only
//! the periodic runs use (the key table's `Run` group but the solver tolerances).

use std::fmt::Write as _;

use sha2::{Digest, Sha256};
use softswitch_core::keys::PARAM_SPECS;
use softswitch_core::params::{Group, Kind, ParamSpec};
use softswitch_core::{Case, Circuit};

/// The FMU's model identifier: the name of its shared library in `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "softswitch";

/// Value reference of the valve command input (Boolean: true = load).
pub const VR_VALVE_COMMAND: u32 = 1;
/// Value reference of the `circuit` parameter (Integer: the index in [`Circuit::ALL`]: 0
/// soft-switch, 1 locked, 2 none, 3 passive, 4 dual, 5 check-valve, 6 relief, 7 accumulator).
pub const VR_CIRCUIT: u32 = 90;
/// Value reference of the `locked_displacement_mm` parameter.
pub const VR_LOCKED_DISPLACEMENT: u32 = 91;
/// Value reference of the `internal_pwm` parameter (Boolean).
pub const VR_INTERNAL_PWM: u32 = 92;
/// Value references of the preset-key parameters and inputs start here: key `i` of
/// [`PARAM_SPECS`] has `PARAM_VR_BASE + i`.
pub const PARAM_VR_BASE: u32 = 1000;

/// Preset keys that are inputs (Real, in the key's unit) instead of parameters.
pub const INPUT_KEYS: [&str; 2] = ["pump_flow_lpm", "load_pressure_mpa"];
/// The run settings ([`Group::Run`]) the FMU uses: the adaptive solver's tolerances. The group's
/// other keys (Euler step, period cap, steady-state tests) only concern periodic runs.
pub const SOLVER_KEYS: [&str; 2] = ["rtol", "atol"];

/// One output, SI units.
#[derive(Clone, Copy, Debug)]
pub struct Output {
    /// Variable name.
    pub name: &'static str,
    /// Value reference.
    pub vr: u32,
    /// Unit.
    pub unit: &'static str,
    /// Description.
    pub doc: &'static str,
}

/// What each output is (the values are computed in `lib.rs`).
pub const OUTPUTS: [Output; 14] = [
    Output { name: "p_switch_pa", vr: 10, unit: "Pa", doc: "Switched-volume pressure (absolute)" },
    Output { name: "p_back_pa", vr: 11, unit: "Pa", doc: "Back-volume pressure (absolute)" },
    Output {
        name: "q_valve_load_m3s",
        vr: 12,
        unit: "m3/s",
        doc: "Flow to load through the valve's load path (switched volume to load, Eq 2.16)",
    },
    Output {
        name: "q_load_cv_m3s",
        vr: 13,
        unit: "m3/s",
        doc: "Flow to load through the back-to-load check valve (Eq 2.17)",
    },
    Output {
        name: "q_valve_tank_m3s",
        vr: 14,
        unit: "m3/s",
        doc: "Flow to tank through the valve's tank port (switched volume to tank, Eq 2.14)",
    },
    Output {
        name: "q_lock_m3s",
        vr: 15,
        unit: "m3/s",
        doc: "Flow to tank through the soft switch's lock port (back volume to tank, Eqs 2.19, 4.2)",
    },
    Output { name: "x_piston_m", vr: 16, unit: "m", doc: "Soft switch piston displacement" },
    Output { name: "spool_m", vr: 17, unit: "m", doc: "Valve spool position (0 = load port fully open)" },
    Output {
        name: "energy_pump_j",
        vr: 18,
        unit: "J",
        doc: "Pump energy since the start, (P_switch - P_tank) Q_pump integrated (the report's energy_pump_j per period)",
    },
    Output {
        name: "energy_load_j",
        vr: 19,
        unit: "J",
        doc: "Energy to load since the start, (P_load - P_tank) Q_valve_load integrated (the report's energy_load_j per period)",
    },
    Output {
        name: "p_switch_peak_pa",
        vr: 20,
        unit: "Pa",
        doc: "Highest switched-volume pressure during the last communication step",
    },
    Output {
        name: "p_back_peak_pa",
        vr: 21,
        unit: "Pa",
        doc: "Highest back-volume pressure during the last communication step",
    },
    Output {
        name: "x_passive_m",
        vr: 22,
        unit: "m",
        doc: "Passive chamber piston displacement (circuits passive and dual; 0 in the others)",
    },
    Output {
        name: "q_relief_m3s",
        vr: 23,
        unit: "m3/s",
        doc: "Flow to tank through the relief valve (circuit relief; 0 in the others)",
    },
];

/// The role of a preset key in the FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A parameter (fixed after initialisation).
    Parameter,
    /// A Real input.
    Input,
    /// Not exposed.
    Unused,
}

/// The role of a preset key.
pub fn role(s: &ParamSpec) -> Role {
    if INPUT_KEYS.contains(&s.key) {
        Role::Input
    } else if s.group == Group::Run && !SOLVER_KEYS.contains(&s.key) {
        Role::Unused
    } else {
        Role::Parameter
    }
}

/// The preset key of a parameter or input value reference.
pub fn param_spec(vr: u32) -> Option<&'static ParamSpec> {
    let i = vr.checked_sub(PARAM_VR_BASE)? as usize;
    PARAM_SPECS.get(i).filter(|s| role(s) != Role::Unused)
}

/// The unit of a key as an FMI unit name, or none for the table's pseudo-units ("(fraction)",
/// "(count)", "(-)", ...).
fn fmi_unit(unit: &str) -> Option<String> {
    if unit.is_empty() || unit.starts_with('(') { None } else { Some(unit.replace('^', "")) }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Shortest text that reads back as the same f64.
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// The `modelDescription.xml` of the FMU whose start values are those of `case`, and its GUID
/// (derived from the rest of the text, so a changed description gets a new one).
pub fn model_description(case: &Case) -> (String, String) {
    let body = variables_xml(case);
    let digest = Sha256::digest(body.as_bytes());
    let h: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    let guid = format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32]);
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"softswitch\" guid=\"{guid}\" \
         description=\"Switch-mode hydraulic circuit with a lock-release soft switch (thesis Chapter 2 model, \
         adaptive Rosenbrock solver)\" generationTool=\"softswitch-fmu {}\" variableNamingConvention=\"flat\" \
         numberOfEventIndicators=\"0\">",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" \
         maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>"
    );
    x.push_str(&body);
    x.push_str("</fmiModelDescription>\n");
    (x, guid)
}

/// Everything inside `<fmiModelDescription>` after `<CoSimulation>`.
fn variables_xml(case: &Case) -> String {
    let mut units: Vec<String> = OUTPUTS.iter().filter_map(|o| fmi_unit(o.unit)).collect();
    units.extend(PARAM_SPECS.iter().filter(|s| role(s) != Role::Unused).filter_map(|s| fmi_unit(s.unit)));
    units.push("mm".into());
    units.sort();
    units.dedup();
    let mut x = String::new();
    x.push_str("  <UnitDefinitions>\n");
    for u in &units {
        let _ = writeln!(x, "    <Unit name=\"{}\"/>", escape(u));
    }
    x.push_str("  </UnitDefinitions>\n");
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{}\" stepSize=\"0.001\"/>",
        num(4.0 * case.params.period)
    );
    x.push_str("  <ModelVariables>\n");
    let mut index = 0usize;
    let mut outputs = Vec::new();
    let mut var = |x: &mut String, name: &str, vr: u32, attrs: &str, doc: &str, typ: &str| {
        index += 1;
        let _ = writeln!(x, "    <!-- {index} -->");
        let _ = writeln!(
            x,
            "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" {attrs} description=\"{}\">\n      {typ}\n    </ScalarVariable>",
            escape(name),
            escape(doc)
        );
        index
    };
    var(
        &mut x,
        "valve_command",
        VR_VALVE_COMMAND,
        "causality=\"input\" variability=\"discrete\"",
        "Valve command: true = load, false = tank. The spool follows with the valve's delays and \
         transition times (Eq 4.3: load_delay_ms after switching on, tank_delay_ms after switching off). \
         Ignored when internal_pwm is true.",
        "<Boolean start=\"false\"/>",
    );
    for (i, s) in PARAM_SPECS.iter().enumerate() {
        if role(s) == Role::Input {
            let typ = real_type(s, case);
            var(
                &mut x,
                s.key,
                PARAM_VR_BASE + i as u32,
                "causality=\"input\" variability=\"continuous\"",
                &format!("{} (input; held over each communication step)", doc_of(s)),
                &typ,
            );
        }
    }
    for o in &OUTPUTS {
        let unit = fmi_unit(o.unit).map(|u| format!(" unit=\"{}\"", escape(&u))).unwrap_or_default();
        let i = var(
            &mut x,
            o.name,
            o.vr,
            "causality=\"output\" variability=\"continuous\" initial=\"calculated\"",
            o.doc,
            &format!("<Real{unit}/>"),
        );
        outputs.push(i);
    }
    let fixed = "causality=\"parameter\" variability=\"fixed\"";
    let circuit = circuit_index(&case.circuit);
    let locked = match case.circuit {
        softswitch_core::Circuit::Locked { displacement } => displacement * 1e3,
        _ => 0.0,
    };
    var(
        &mut x,
        "circuit",
        VR_CIRCUIT,
        fixed,
        &format!("Circuit variant: {}", circuit_choices()),
        &format!("<Integer start=\"{circuit}\" min=\"0\" max=\"{}\"/>", Circuit::ALL.len() - 1),
    );
    var(
        &mut x,
        "locked_displacement_mm",
        VR_LOCKED_DISPLACEMENT,
        fixed,
        "Displacement the piston is locked at when circuit = 1, mm (below the unlock distance); with any \
         other circuit it must keep its start value",
        &format!("<Real unit=\"mm\" start=\"{}\" min=\"0.0\"/>", num(locked)),
    );
    var(
        &mut x,
        "internal_pwm",
        VR_INTERNAL_PWM,
        fixed,
        "Drive the valve with the preset's own PWM (period_s, duty; Eq 4.3) instead of valve_command",
        "<Boolean start=\"false\"/>",
    );
    for (i, s) in PARAM_SPECS.iter().enumerate() {
        if role(s) != Role::Parameter {
            continue;
        }
        let v = (s.get)(case) / s.scale;
        let typ = match s.kind {
            Kind::Real => real_type(s, case),
            Kind::Integer => {
                format!("<Integer start=\"{}\" min=\"{}\" max=\"{}\"/>", v as i64, declared_min(s) as i64, s.max as i64)
            }
            Kind::Bool => format!("<Boolean start=\"{}\"/>", v != 0.0),
        };
        var(&mut x, s.key, PARAM_VR_BASE + i as u32, fixed, &doc_of(s), &typ);
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    for i in &outputs {
        let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n");
    x
}

/// A Real key's type element: start value from `case`, range and unit from the key table.
fn real_type(s: &ParamSpec, case: &Case) -> String {
    let v = (s.get)(case) / s.scale;
    let unit = fmi_unit(s.unit).map(|u| format!(" unit=\"{}\"", escape(&u))).unwrap_or_default();
    let max = if s.max.is_finite() { format!(" max=\"{}\"", num(s.max)) } else { String::new() };
    format!("<Real{unit} start=\"{}\" min=\"{}\"{max}/>", num(v), num(declared_min(s)))
}

/// The `min` attribute of a key, in its unit: the bound itself when it is inclusive. Above an
/// exclusive bound (FMI has no exclusive `min`), the bound plus the smallest power-of-two
/// multiple of about its ulp (of the smallest normal number above 0) that the FMU's range
/// check accepts with the value and its SI value both normal numbers, so an importer that
/// honours `min` never sends a value the FMU refuses.
pub fn declared_min(s: &ParamSpec) -> f64 {
    if !s.min_exclusive {
        return s.min;
    }
    let mut d = f64::MIN_POSITIVE.max(s.min.abs() * f64::EPSILON);
    for _ in 0..2200 {
        let m = s.min + d;
        if m.is_normal() && (m * s.scale).is_normal() && s.check_value(m).is_ok() && s.check(m * s.scale).is_ok() {
            return m;
        }
        d *= 2.0;
    }
    // (never reached for the key table: max is accepted, and d doubles past it)
    s.max
}

/// A key's description: the table's line, its unit and range.
fn doc_of(s: &ParamSpec) -> String {
    format!("{} [{}]", s.doc, s.allowed())
}

/// The `circuit` parameter's value of a circuit: its index in [`Circuit::ALL`].
pub fn circuit_index(c: &Circuit) -> i32 {
    Circuit::ALL.iter().position(|k| k.architecture() == c.architecture()).unwrap_or(0) as i32
}

/// The circuit of a `circuit` parameter value, the locked one held at `held` m.
pub fn circuit_of_index(v: i32, held: f64) -> Option<Circuit> {
    let c = *Circuit::ALL.get(usize::try_from(v).ok()?)?;
    Some(match c {
        Circuit::Locked { .. } => Circuit::Locked { displacement: held },
        c => c,
    })
}

/// The allowed `circuit` values in words: `0 = soft-switch, 1 = locked (at locked_displacement_mm), ...`.
pub fn circuit_choices() -> String {
    Circuit::ALL
        .iter()
        .enumerate()
        .map(|(i, c)| match c {
            Circuit::Locked { .. } => format!("{i} = locked (at locked_displacement_mm)"),
            c => format!("{i} = {}", c.name()),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_exposed_key_has_one_variable_with_its_range() {
        let case = Case::default();
        let (xml, guid) = model_description(&case);
        assert!(xml.contains(&format!("guid=\"{guid}\"")));
        for (i, s) in PARAM_SPECS.iter().enumerate() {
            let tag = format!("name=\"{}\" valueReference=\"{}\"", s.key, PARAM_VR_BASE + i as u32);
            assert_eq!(xml.matches(&tag).count(), usize::from(role(s) != Role::Unused), "{}", s.key);
        }
        assert!(xml.contains("name=\"duty\""));
        let duty = PARAM_SPECS.iter().find(|s| s.key == "duty").unwrap();
        assert!(xml.contains(&escape(&duty.allowed())), "the range is in the description");
        assert!(!xml.contains("name=\"time_step_s\"") && !xml.contains("name=\"max_periods\""));
        assert!(xml.contains("name=\"rtol\"") && xml.contains("name=\"atol\""));
        // the driven spool's keys are parameters (the adaptive solver steps the option), at the
        // value references their place in the key table gives them
        for key in ["spool_flow_force_coefficient", "spool_drive_force_tank_n", "spool_drive_force_load_n"] {
            let i = PARAM_SPECS.iter().position(|s| s.key == key).unwrap();
            assert_eq!(role(&PARAM_SPECS[i]), Role::Parameter, "{key}");
            assert!(xml.contains(&format!("name=\"{key}\" valueReference=\"{}\"", PARAM_VR_BASE + i as u32)), "{key}");
        }
        assert_eq!(xml.matches("<ScalarVariable").count(), xml.matches("</ScalarVariable>").count());
        // the same case gives the same GUID; another start value another GUID
        assert_eq!(model_description(&case).1, guid);
        let mut other = case;
        other.params.duty = 0.5;
        assert_ne!(model_description(&other).1, guid);
    }

    #[test]
    fn value_references_are_unique() {
        let mut vrs: Vec<u32> = vec![VR_VALVE_COMMAND, VR_CIRCUIT, VR_LOCKED_DISPLACEMENT, VR_INTERNAL_PWM];
        vrs.extend(OUTPUTS.iter().map(|o| o.vr));
        vrs.extend((0..PARAM_SPECS.len() as u32).map(|i| PARAM_VR_BASE + i));
        let n = vrs.len();
        vrs.sort();
        vrs.dedup();
        assert_eq!(vrs.len(), n);
        assert!(OUTPUTS.iter().all(|o| o.vr < VR_CIRCUIT));
    }
}
