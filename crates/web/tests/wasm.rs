//! wasm-bindgen-test tests of the JS bindings (run under Node):
//! `CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner cargo test -p softswitch-web --target wasm32-unknown-unknown`
//! Natively this file compiles to no tests.
#![cfg(target_arch = "wasm32")]

use serde_json::Value;
use softswitch_web::{TRACE_WIDTH, case_toml, circuits, inspect, param_specs, presets, run, summary, trace_columns};
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::wasm_bindgen_test;

fn parse(s: &str) -> Value {
    serde_json::from_str(s).expect("bindings return JSON")
}

fn message(e: wasm_bindgen::JsError) -> String {
    let v: JsValue = e.into();
    v.dyn_into::<js_sys::Error>().map(|e| String::from(e.message())).unwrap_or_default()
}

#[wasm_bindgen_test]
fn presets_and_specs_are_listed() {
    let list = parse(&presets());
    let stems: Vec<&str> = list.as_array().unwrap().iter().map(|p| p["stem"].as_str().unwrap()).collect();
    assert!(stems.contains(&"baseline") && stems.contains(&"design") && stems.contains(&"control"), "{stems:?}");
    for stem in ["passive", "dual", "check-valve", "relief", "accumulator"] {
        assert!(stems.contains(&stem), "{stem} not in {stems:?}");
    }
    let specs = parse(&param_specs());
    assert!(specs.as_array().unwrap().iter().any(|s| s["key"] == "duty"));
    assert_eq!(trace_columns().len(), TRACE_WIDTH);
}

#[wasm_bindgen_test]
fn inspect_reports_values_and_errors() {
    let ok = parse(&inspect("baseline", r#"{"duty": 0.55, "circuit": "none"}"#));
    assert_eq!(ok["ok"], true);
    assert_eq!(ok["values"]["duty"], 0.55);
    assert_eq!(ok["circuit"], "none");
    // the explorer runs the adaptive solver unless told otherwise
    assert_eq!(ok["solver"], "adaptive");
    let eu = parse(&inspect("baseline", r#"{"solver": "euler"}"#));
    assert_eq!(eu["solver"], "euler");
    let bad = parse(&inspect("baseline", r#"{"solver": "rk99"}"#));
    assert_eq!(bad["error"]["key"], "solver");
    let bad = parse(&inspect("baseline", r#"{"duty": 1.5}"#));
    assert_eq!(bad["ok"], false);
    assert_eq!(bad["error"]["key"], "duty");
    assert!(bad["error"]["message"].as_str().unwrap().contains("out of range"));
    let bad = parse(&inspect("no-such-preset", "{}"));
    assert_eq!(bad["ok"], false);
}

#[wasm_bindgen_test]
fn run_streams_periods_and_matches_summary() {
    let counter = js_sys::Function::new_with_args(
        "p, r, t",
        "globalThis.__periods = (globalThis.__periods || 0) + 1; \
         const j = JSON.parse(r); \
         if (!(t instanceof Float64Array) || typeof j.report.efficiency !== 'number') throw new Error('bad'); \
         if (j.validity !== null) throw new Error('a period of a run going on is not checked yet');",
    );
    let res = run("baseline", "{}", 1e-3, &counter).unwrap_or_else(|e| panic!("{}", message(e)));
    let report = parse(&res.report());
    let periods = report["report"]["periods_simulated"].as_u64().unwrap();
    let seen = js_sys::Reflect::get(&js_sys::global(), &"__periods".into()).unwrap().as_f64().unwrap();
    assert_eq!(seen as u64, periods);
    let trace = res.trace();
    assert_eq!(trace.len() % TRACE_WIDTH, 0);
    assert!(trace.len() / TRACE_WIDTH >= 100);
    let again = parse(&summary("baseline", "{}").unwrap_or_else(|e| panic!("{}", message(e))));
    assert_eq!(again["report"]["efficiency"].as_f64(), report["report"]["efficiency"].as_f64());
    // the finished run is checked: the baseline is valid
    assert_eq!(report["validity"]["valid"], true);
    assert_eq!(report["validity"]["warnings"].as_array().map(Vec::len), Some(0));
    assert_eq!(again["validity"], report["validity"]);
}

#[wasm_bindgen_test]
fn a_result_that_fails_a_check_says_so() {
    // a components' rating below the baseline's peak pressure
    let r = parse(&summary("baseline", r#"{"pressure_rating_mpa": 5}"#).unwrap_or_else(|e| panic!("{}", message(e))));
    assert_eq!(r["validity"]["valid"], false);
    let w = &r["validity"]["warnings"][0];
    assert_eq!(w["check"], "pressure-rating");
    assert_eq!(w["limit"], 5e6);
    assert!(w["text"].as_str().is_some_and(|t| !t.is_empty()), "{w}");
    // the figures are still there
    assert!(r["report"]["efficiency"].as_f64().is_some());
}

#[wasm_bindgen_test]
fn bad_input_throws_the_core_message() {
    let e = run("baseline", r#"{"gap_um": -3}"#, 1e-3, &JsValue::NULL).err().expect("invalid gap must throw");
    let m = message(e);
    assert!(m.contains("gap_um") && m.contains("out of range"), "{m}");
    assert!(summary("baseline", "not json").is_err());
}

#[wasm_bindgen_test]
fn toml_download_holds_the_overrides() {
    let text = case_toml("baseline", r#"{"duty": 0.55}"#).unwrap_or_else(|e| panic!("{}", message(e)));
    assert!(text.lines().any(|l| l == "duty = 0.55"), "{text}");
    assert!(text.lines().any(|l| l == "circuit = \"soft-switch\""));
}

#[wasm_bindgen_test]
fn every_circuit_is_listed_and_dual_gives_a_checked_result() {
    let list = parse(&circuits());
    let names: Vec<&str> = list.as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["soft-switch", "locked", "none", "passive", "dual", "check-valve", "relief", "twin", "accumulator"]
    );
    assert!(list.as_array().unwrap().iter().all(|c| c["label"].as_str().is_some_and(|l| !l.is_empty())));
    let r = parse(&summary("baseline", r#"{"circuit": "dual"}"#).unwrap_or_else(|e| panic!("{}", message(e))));
    assert_eq!(r["circuit"], "dual");
    assert!(r["validity"]["valid"].is_boolean(), "{}", r["validity"]);
    assert!(r["verdict_text"].as_str().is_some_and(|t| !t.is_empty()));
    assert!(r["report"]["efficiency"].as_f64().is_some_and(|e| e > 0.0 && e < 1.0));
    assert!(r["columns"].as_array().unwrap().iter().any(|c| c == "x_passive_m"));
    assert_eq!(r["components"]["passive_piston"], "free");
    // a name the core does not know is refused with its message
    let bad = parse(&inspect("baseline", r#"{"circuit": "bypass"}"#));
    assert_eq!(bad["error"]["key"], "circuit");
}
