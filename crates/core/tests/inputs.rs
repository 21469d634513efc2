//! Input rules of the key table (issue 10): every range check is exact at both ends, in the
//! key's units and in SI, and what `to_toml` writes reads back to the same SI value.
#![cfg(feature = "preset")]

use softswitch_core::Case;
use softswitch_core::keys::PARAM_SPECS;
use softswitch_core::params::{Kind, ParamSpec};
use softswitch_core::preset::{to_toml, value_to_si};

/// The next float above `x` (`f64::next_up` is newer than the workspace's rust-version).
fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// A value of the key's kind as its preset would write it.
fn value(s: &ParamSpec, raw: f64) -> toml::Value {
    match s.kind {
        Kind::Integer => toml::Value::Integer(raw as i64),
        _ => toml::Value::Float(raw),
    }
}

/// Whether `raw` (key units) is accepted through the preset path, and if so, that the SI value
/// it gives passes the SI check that `Case::validate` runs on a case holding it.
fn accepted(s: &ParamSpec, raw: f64) -> bool {
    match value_to_si(s, &value(s, raw)) {
        Ok(si) => {
            let mut case = Case::default();
            (s.set)(&mut case, si);
            assert_eq!(s.check((s.get)(&case)), Ok(()), "{}: {raw} accepted at load but not by validate", s.key);
            true
        }
        Err(_) => false,
    }
}

/// The value `to_toml` writes for `key`, read back.
fn written(text: &str, key: &str) -> toml::Value {
    let t: toml::Table = text.parse().expect("to_toml writes TOML");
    t[key].clone()
}

#[test]
fn every_key_accepts_its_inclusive_bounds_and_refuses_just_outside() {
    let mut bad = Vec::new();
    for s in PARAM_SPECS.iter().filter(|s| s.kind != Kind::Bool) {
        let (below, above) = match s.kind {
            Kind::Integer => (s.min - 1.0, s.max + 1.0),
            _ => (next_down(s.min), next_up(s.max)),
        };
        if !accepted(s, s.max) {
            bad.push(format!("{}: max {} refused", s.key, s.max));
        }
        if accepted(s, above) {
            bad.push(format!("{}: {above} above the max accepted", s.key));
        }
        if accepted(s, s.min) == s.min_exclusive {
            bad.push(format!("{}: min {} (exclusive: {}) wrongly judged", s.key, s.min, s.min_exclusive));
        }
        if accepted(s, below) {
            bad.push(format!("{}: {below} below the min accepted", s.key));
        }
        // The SI check itself is exact at the SI image of each bound.
        let (lo, hi) = (s.min * s.scale, s.max * s.scale);
        if s.check(hi).is_err() || s.check(next_up(hi)).is_ok() {
            bad.push(format!("{}: SI check wrong at the max", s.key));
        }
        if s.check(lo).is_ok() == s.min_exclusive || s.check(next_down(lo)).is_ok() {
            bad.push(format!("{}: SI check wrong at the min", s.key));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn a_case_at_a_bound_is_written_as_the_bound() {
    // A case written by `to_toml` (case.toml, sweep journals) must load again: a key at its
    // maximum is written as the maximum, not as 1000.0000000000001.
    for s in PARAM_SPECS.iter().filter(|s| s.kind == Kind::Real) {
        for raw in [s.max, if s.min_exclusive { s.min + (s.max - s.min) * 1e-6 } else { s.min }] {
            let mut case = Case::default();
            let si = value_to_si(s, &toml::Value::Float(raw)).expect("bound accepted");
            (s.set)(&mut case, si);
            let v = written(&to_toml(&case, ""), s.key);
            assert_eq!(value_to_si(s, &v), Ok(si), "{} = {raw} written as {v}", s.key);
        }
    }
}

#[test]
fn preset_names_are_safe_file_name_parts() {
    use softswitch_core::preset::{NAME_MAX_LEN, check_name};
    for ok in ["baseline", "sweep-small", "Updated_3.v2", "9", &"a".repeat(NAME_MAX_LEN)] {
        assert_eq!(check_name(ok), Ok(()), "{ok}");
    }
    for bad in ["", ".hidden", "..", "-flag", "_x", "a/../../esc", "a\\b", "a b", "é", &"a".repeat(NAME_MAX_LEN + 1)] {
        let e = check_name(bad).expect_err(bad);
        assert!(e.contains("allowed 1 to 64 characters of A-Z a-z 0-9 . _ -"), "{bad}: {e}");
    }
}

#[test]
fn a_range_error_says_whether_its_lower_bound_is_excluded() {
    // issue 20: `allowed 0 to 1000 L/min` did not say that 0 itself is refused
    for s in PARAM_SPECS.iter().filter(|s| s.kind == Kind::Real) {
        let below = if s.min_exclusive { s.min } else { s.min - 1e-3 * (s.max - s.min) };
        let msg = s.check(below * s.scale).map(|()| String::new()).unwrap_or_else(|e| e.to_string());
        let op = if s.min_exclusive { "<" } else { "<=" };
        let want = format!("allowed {} {op} {} <= {}", s.min, s.key, s.max);
        assert!(msg.contains(&want), "{}: {msg:?} should contain {want:?}", s.key);
    }
}
