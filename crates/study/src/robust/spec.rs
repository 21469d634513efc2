//! The `[tolerances]`, `[wear]` and `[robust]` tables of a robust-design study (docs/robust.md).
//!
//! ```toml
//! [tolerances]
//! gap_um = { uniform = 0.20, relative = true }        # ±20 % of the design's value
//! sleeve_shim_mm = { uniform = 0.05 }                 # ±0.05 mm (the key's units)
//! piston_mass_g = { normal = 0.02, relative = true }  # sigma, truncated to the key's range
//! load_delay_ms = { values = [1.0, 1.5, 2.0] }        # discrete scenarios, equally likely
//!
//! [wear]
//! key = "gap_um"
//! linspace = [12.7, 31.2, 5]                          # or values = [..]: as-built to worn
//!
//! [robust]
//! draws = 64
//! seed = 1
//! max_peak_switch_pressure_mpa = 20.7
//! ```
//!
//! Keys are those of `softswitch keys` (real-valued circuit keys only); errors name the file,
//! line and key ([`PresetError`]) and stop before anything runs.

use crate::tables::{line_of, number};
use crate::window::Window;
use softswitch_core::Case;
use softswitch_core::keys::spec;
use softswitch_core::params::{Group, Kind, ParamSpec};
use softswitch_core::preset::{PresetError, value_to_si};

/// Default number of builds.
pub const DEFAULT_DRAWS: usize = 64;
/// Most builds: `sobol_burley` gives at most 2^16 points of a sequence (its crate docs).
pub const MAX_DRAWS: usize = 1 << 16;

/// How one key spreads around the design's value.
#[derive(Clone, Debug, PartialEq)]
pub enum Dist {
    /// Uniform in `[nominal - half, nominal + half]` (key units).
    Uniform {
        /// Half-width, key units (already multiplied by the nominal when relative).
        half: f64,
    },
    /// Normal with this sigma (key units), truncated to the key's range.
    Normal {
        /// Standard deviation, key units.
        sigma: f64,
    },
    /// Discrete scenarios, equally likely.
    Values(Vec<f64>),
}

/// One toleranced key.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    /// Preset key.
    pub key: String,
    /// Unit of the key.
    pub unit: &'static str,
    /// The design's value, key units.
    pub nominal: f64,
    /// Its spread.
    pub dist: Dist,
    /// The entry as written (for the summary), e.g. `uniform ±20 %`.
    pub written: String,
    /// The share of the design's value when the width is relative (`relative = true`), so the
    /// width can follow another design's value ([`Tolerance::around`]); `None` for absolute widths.
    pub share: Option<f64>,
}

impl Tolerance {
    /// The key's spec (the key was checked when parsed).
    pub fn spec(&self) -> Option<&'static ParamSpec> {
        spec(&self.key)
    }

    /// This tolerance around another design's value `nominal` (key units): a relative width is
    /// the same share of the new value, an absolute width and `values` stay. `optimize` uses it
    /// to spread each searched design by its own tolerances (docs/optimize.md).
    pub fn around(&self, nominal: f64) -> Tolerance {
        let mut t = self.clone();
        t.nominal = nominal;
        if let Some(r) = self.share {
            t.dist = match &self.dist {
                Dist::Uniform { .. } => Dist::Uniform { half: r * nominal.abs() },
                Dist::Normal { .. } => Dist::Normal { sigma: r * nominal.abs() },
                d => d.clone(),
            };
        }
        t
    }

    /// The one-at-a-time cases of the sensitivity sweep: (label, value). Uniform: the band's
    /// edges; normal: ±2 sigma clipped to the key's range; values: each value.
    pub fn edges(&self) -> Vec<(String, f64)> {
        let (lo, hi) = self.spec().map_or((f64::NEG_INFINITY, f64::INFINITY), |s| (s.min, s.max));
        match &self.dist {
            Dist::Uniform { half } => {
                vec![("low".into(), self.nominal - half), ("high".into(), self.nominal + half)]
            }
            Dist::Normal { sigma } => vec![
                ("low".into(), (self.nominal - 2.0 * sigma).clamp(lo, hi)),
                ("high".into(), (self.nominal + 2.0 * sigma).clamp(lo, hi)),
            ],
            Dist::Values(v) => v.iter().enumerate().map(|(i, x)| (format!("value {}", i + 1), *x)).collect(),
        }
    }
}

/// The wear curve: the nominal design with one key at each value.
#[derive(Clone, Debug, PartialEq)]
pub struct Wear {
    /// Preset key.
    pub key: String,
    /// Unit of the key.
    pub unit: &'static str,
    /// Values, key units, as-built to worn.
    pub values: Vec<f64>,
}

/// A robust-design study.
#[derive(Clone, Debug)]
pub struct RobustSpec {
    /// Toleranced keys, in the order of `softswitch keys` (which fixes their Sobol dimensions).
    pub tolerances: Vec<Tolerance>,
    /// Wear curve, if any.
    pub wear: Option<Wear>,
    /// Default number of builds (`--draws` wins).
    pub draws: usize,
    /// Default seed (`--seed` wins).
    pub seed: u32,
    /// Constraint on the peak switched-volume pressure (gauge, MPa), if any.
    pub max_peak_switch_pressure_mpa: Option<f64>,
    /// Constraint on the piston travel (mm), if any.
    pub max_piston_travel_mm: Option<f64>,
    /// The `[tolerances]`, `[wear]` and `[robust]` tables as TOML (recorded in the journal).
    pub text: String,
}

fn keys_hint(key: &str) -> String {
    let hint: Vec<&str> = softswitch_core::keys::PARAM_SPECS
        .iter()
        .map(|s| s.key)
        .filter(|k| key.get(..3).is_some_and(|p| k.starts_with(p)))
        .take(6)
        .collect();
    if hint.is_empty() {
        format!("unknown key `{key}`: see `softswitch keys` for the numeric preset keys")
    } else {
        format!("unknown key `{key}`: did you mean {}?", hint.join(" or "))
    }
}

/// Check that `key` can be varied in this study: a real-valued circuit key of the base case's
/// circuit, not an axis or `set` key of a window (which would replace the drawn value).
pub(crate) fn check_key(key: &str, base: &Case, windows: &[Window], what: &str) -> Result<&'static ParamSpec, String> {
    let ps = spec(key).ok_or_else(|| keys_hint(key))?;
    if ps.kind != Kind::Real || ps.group == Group::Run {
        return Err(format!(
            "`{key}` cannot {what}: only real-valued circuit keys can (not counts, switches or run settings)"
        ));
    }
    if let Some(c) = base.circuit.components().lacks(ps.group) {
        return Err(format!("`{key}` has no effect: circuit `{}` has no {c}", base.circuit.name()));
    }
    if let Some(w) = windows.iter().find(|w| w.plan.axis_keys().iter().any(|k| k == key)) {
        return Err(format!("key `{key}` is an axis of window `{}`; it cannot also {what}", w.name));
    }
    if let Some(w) = windows.iter().find(|w| w.plan.sweeps.iter().any(|s| s.set.iter().any(|(k, _)| k == key))) {
        return Err(format!(
            "key `{key}` is set by window `{}` (its `set`), which would replace every drawn value; it cannot also {what}",
            w.name
        ));
    }
    if key == "duty" && windows.iter().any(|w| w.plan.target.is_some()) {
        return Err(format!("a window finds the command duty for its target flow duty; `duty` cannot {what}"));
    }
    Ok(ps)
}

/// Whether `x` (key units) is inside the key's range.
pub(crate) fn in_range(ps: &ParamSpec, x: f64) -> Result<(), String> {
    value_to_si(ps, &toml::Value::Float(x)).map(|_| ())
}

/// Read the `[tolerances]`, `[wear]` and `[robust]` tables of the file `file` (text `text`,
/// parsed as `whole`) for the design `base`, whose windows are `windows`.
pub fn parse(
    file: &str,
    text: &str,
    whole: &toml::Table,
    base: &Case,
    windows: &[Window],
) -> Result<RobustSpec, PresetError> {
    let err = |section: &str, needle: &str, key: String, message: String| PresetError {
        file: file.to_string(),
        line: line_of(text, section, needle),
        key: Some(key),
        message,
    };
    let tolerances = parse_tolerances(file, text, whole, base, windows)?;
    let wear = parse_wear(file, text, whole, base, windows)?;
    // [robust]
    let mut draws = DEFAULT_DRAWS;
    let mut seed = 1u32;
    let mut max_peak_switch_pressure_mpa = None;
    let mut max_piston_travel_mm = None;
    if let Some(r) = whole.get("robust") {
        let sec = "robust";
        let r = r.as_table().ok_or_else(|| err("", "robust", "robust".into(), "expected a table `[robust]`".into()))?;
        for (k, v) in r {
            let e = |m: String| err(sec, k, format!("robust.{k}"), m);
            match k.as_str() {
                "draws" => {
                    draws = v
                        .as_integer()
                        .filter(|n| (1..=MAX_DRAWS as i64).contains(n))
                        .ok_or_else(|| e(format!("expected a whole number 1..{MAX_DRAWS}, found {v}")))?
                        as usize;
                }
                "seed" => {
                    seed = v
                        .as_integer()
                        .and_then(|n| u32::try_from(n).ok())
                        .ok_or_else(|| e(format!("expected a whole number 0..{}, found {v}", u32::MAX)))?;
                }
                "max_peak_switch_pressure_mpa" | "max_piston_travel_mm" => {
                    let x = number(v)
                        .filter(|x| *x > 0.0 && x.is_finite())
                        .ok_or_else(|| e(format!("expected a positive number, found {v}")))?;
                    if k == "max_piston_travel_mm" {
                        max_piston_travel_mm = Some(x);
                    } else {
                        max_peak_switch_pressure_mpa = Some(x);
                    }
                }
                _ => {
                    return Err(e(
                        "unknown field: allowed draws, seed, max_peak_switch_pressure_mpa, max_piston_travel_mm".into(),
                    ));
                }
            }
        }
    }
    Ok(RobustSpec {
        tolerances,
        wear,
        draws,
        seed,
        max_peak_switch_pressure_mpa,
        max_piston_travel_mm,
        text: crate::tables::tables_text(whole, &["tolerances", "wear", "robust"]),
    })
}

/// Read the `[tolerances]` table of the file `file` (text `text`, parsed as `whole`) around the
/// design `base`, whose windows are `windows`: the toleranced keys in the order of `softswitch
/// keys`. Shared by `robust` and `optimize`'s quantile objective (the same syntax and errors).
pub(crate) fn parse_tolerances(
    file: &str,
    text: &str,
    whole: &toml::Table,
    base: &Case,
    windows: &[Window],
) -> Result<Vec<Tolerance>, PresetError> {
    let err = |section: &str, needle: &str, key: String, message: String| PresetError {
        file: file.to_string(),
        line: line_of(text, section, needle),
        key: Some(key),
        message,
    };
    // [tolerances]
    let tt = match whole.get("tolerances") {
        Some(t) => t
            .as_table()
            .ok_or_else(|| err("", "tolerances", "tolerances".into(), "expected a table `[tolerances]`".into()))?,
        None => {
            return Err(err(
                "",
                "",
                "tolerances".into(),
                "no [tolerances] table: add one entry per toleranced key (see docs/robust.md)".into(),
            ));
        }
    };
    let sec = "tolerances";
    let mut tolerances = Vec::new();
    for (key, v) in tt {
        let at = format!("tolerances.{key}");
        let needle = key.as_str();
        let e = |m: String| err(sec, needle, at.clone(), m);
        let ps = check_key(key, base, windows, "be toleranced").map_err(e)?;
        let t = v.as_table().ok_or_else(|| {
            e("expected `{ uniform = W }`, `{ normal = SIGMA }` or `{ values = [..] }` (with `relative = true` for a \
               share of the design's value)"
                .into())
        })?;
        for k in t.keys() {
            if !matches!(k.as_str(), "uniform" | "normal" | "values" | "relative") {
                return Err(e(format!(
                    "unknown distribution or field `{k}`: allowed uniform, normal, values (one of them) and relative"
                )));
            }
        }
        let kinds: Vec<&str> = ["uniform", "normal", "values"].into_iter().filter(|k| t.contains_key(*k)).collect();
        if kinds.len() != 1 {
            return Err(e(format!(
                "give exactly one of uniform, normal, values (found {})",
                if kinds.is_empty() { "none".to_string() } else { kinds.join(", ") }
            )));
        }
        let relative = match t.get("relative") {
            None => false,
            Some(toml::Value::Boolean(b)) => *b,
            Some(o) => return Err(e(format!("`relative` must be true or false, found {o}"))),
        };
        let nominal = crate::sweep::spec::tidy((ps.get)(base) / ps.scale);
        let unit = ps.unit;
        // the written width, kept for a relative tolerance around another design's value
        let raw_share = t.get(kinds[0]).and_then(number).unwrap_or(0.0);
        let (dist, written) = match kinds[0] {
            "values" => {
                if relative {
                    return Err(e("`relative` applies to uniform and normal widths, not to `values`".into()));
                }
                let arr = t
                    .get("values")
                    .and_then(|v| v.as_array())
                    .ok_or_else(|| e("`values` must be an array of numbers in the key's units".into()))?;
                if arr.is_empty() {
                    return Err(e("empty `values`: give at least one scenario".into()));
                }
                let mut vals = Vec::new();
                for x in arr {
                    let x = number(x).ok_or_else(|| e(format!("`values` must hold numbers, found {x}")))?;
                    in_range(ps, x).map_err(|m| e(format!("value {x}: {m}")))?;
                    vals.push(x);
                }
                let w = format!(
                    "values {}",
                    vals.iter().map(|x| crate::sweep::flat::fmt_f64(*x)).collect::<Vec<_>>().join(", ")
                );
                (Dist::Values(vals), w)
            }
            kind => {
                let raw = t.get(kind).and_then(number).ok_or_else(|| e(format!("`{kind}` must be a number")))?;
                if !(raw.is_finite() && raw >= 0.0) {
                    return Err(e(format!("`{kind} = {raw}`: a width must be a finite number >= 0 (0 = no spread)")));
                }
                let width = if relative { raw * nominal.abs() } else { raw };
                let shown = if relative {
                    format!("{} %", crate::sweep::flat::fmt_f64(crate::sweep::spec::tidy(100.0 * raw)))
                } else {
                    format!("{} {unit}", crate::sweep::flat::fmt_f64(raw))
                };
                if kind == "uniform" {
                    for x in [nominal - width, nominal + width] {
                        let x = crate::sweep::spec::tidy(x);
                        in_range(ps, x).map_err(|m| {
                            e(format!(
                                "the band {} ± {} {unit} leaves the key's range at {}: {m} (narrow the band or move the \
                                 design; uniform bands are not clipped)",
                                crate::sweep::flat::fmt_f64(nominal),
                                crate::sweep::flat::fmt_f64(width),
                                crate::sweep::flat::fmt_f64(x)
                            ))
                        })?;
                    }
                    (Dist::Uniform { half: width }, format!("uniform ± {shown}"))
                } else {
                    (Dist::Normal { sigma: width }, format!("normal, sigma {shown}, truncated to the key's range"))
                }
            }
        };
        tolerances.push(Tolerance {
            key: key.clone(),
            unit,
            nominal,
            dist,
            written,
            share: relative.then_some(raw_share),
        });
    }
    if tolerances.is_empty() {
        return Err(err(sec, "", "tolerances".into(), "empty [tolerances] table: give at least one key".into()));
    }
    let order = |k: &str| softswitch_core::keys::PARAM_SPECS.iter().position(|s| s.key == k).unwrap_or(usize::MAX);
    tolerances.sort_by_key(|t| order(&t.key));

    Ok(tolerances)
}

/// Read the optional `[wear]` table of the file `file` (text `text`, parsed as `whole`) for the
/// design `base`, whose windows are `windows`. Shared by `robust` and `optimize`.
pub(crate) fn parse_wear(
    file: &str,
    text: &str,
    whole: &toml::Table,
    base: &Case,
    windows: &[Window],
) -> Result<Option<Wear>, PresetError> {
    let err = |section: &str, needle: &str, key: String, message: String| PresetError {
        file: file.to_string(),
        line: line_of(text, section, needle),
        key: Some(key),
        message,
    };
    // [wear]
    let wear = match whole.get("wear") {
        None => None,
        Some(w) => {
            let sec = "wear";
            let w = w.as_table().ok_or_else(|| err("", "wear", "wear".into(), "expected a table `[wear]`".into()))?;
            for k in w.keys() {
                if !matches!(k.as_str(), "key" | "values" | "linspace") {
                    return Err(err(
                        sec,
                        k,
                        format!("wear.{k}"),
                        "unknown field: allowed key and one of values, linspace".into(),
                    ));
                }
            }
            let key = w
                .get("key")
                .and_then(|k| k.as_str())
                .ok_or_else(|| err(sec, "key", "wear.key".into(), "`[wear]` needs `key = \"<preset key>\"`".into()))?;
            let ps = check_key(key, base, windows, "be the wear key")
                .map_err(|m| err(sec, "key", format!("wear.key ({key})"), m))?;
            let values = match (w.get("values"), w.get("linspace")) {
                (Some(v), None) => {
                    let arr = v.as_array().ok_or_else(|| {
                        err(sec, "values", "wear.values".into(), "`values` must be an array of numbers".into())
                    })?;
                    let mut out = Vec::new();
                    for x in arr {
                        out.push(number(x).ok_or_else(|| {
                            err(sec, "values", "wear.values".into(), format!("`values` must hold numbers, found {x}"))
                        })?);
                    }
                    out
                }
                (None, Some(l)) => {
                    let a = l.as_array().filter(|a| a.len() == 3);
                    let (a, b, n) = a
                        .and_then(|a| Some((number(&a[0])?, number(&a[1])?, a[2].as_integer()?)))
                        .ok_or_else(|| {
                            err(sec, "linspace", "wear.linspace".into(), "expected `linspace = [from, to, n]`".into())
                        })?;
                    if n < 2 {
                        return Err(err(
                            sec,
                            "linspace",
                            "wear.linspace".into(),
                            format!("`linspace` has n = {n}: a wear curve needs at least 2 values"),
                        ));
                    }
                    let n = n.min(10_000) as usize;
                    (0..n).map(|i| crate::sweep::spec::tidy(a + (b - a) * i as f64 / (n - 1) as f64)).collect()
                }
                _ => {
                    return Err(err(
                        sec,
                        "",
                        "wear".into(),
                        "give exactly one of `values = [..]` or `linspace = [from, to, n]`".into(),
                    ));
                }
            };
            let needle = if w.contains_key("values") { "values" } else { "linspace" };
            if values.len() < 2 {
                return Err(err(
                    sec,
                    needle,
                    format!("wear.{needle}"),
                    format!("{} value(s): a wear curve needs at least 2", values.len()),
                ));
            }
            for x in &values {
                in_range(ps, *x).map_err(|m| err(sec, needle, format!("wear.{needle}"), format!("value {x}: {m}")))?;
            }
            Some(Wear { key: key.to_string(), unit: ps.unit, values })
        }
    };

    Ok(wear)
}
