//! The `[sweep]` table: named sweeps, their axes and circuits, expanded into a [`Plan`].
//!
//! ```toml
//! [sweep.fig413]                      # one named sweep (several may follow)
//! title = "Fig 4.13"                  # optional
//! circuits = ["soft-switch", "none", "throttling"]
//! set = { max_periods = 8 }           # optional fixed overrides for this sweep
//! axes = [
//!   { key = "duty", linspace = [0.05, 0.95, 91] },   # or logspace = [a, b, n], or values = [...]
//! ]
//! ```
//!
//! A `[sweep]` table with `axes` directly in it is one sweep named `sweep`. Keys `circuits` and
//! `set` directly under `[sweep]` are defaults for every named sweep.

use serde::{Deserialize, Serialize};
use softswitch_core::Case;
use softswitch_core::circuit::Architecture;
use softswitch_core::keys::spec;
use softswitch_core::params::Kind;
use softswitch_core::preset::{PresetError, check_key_applies, set_key, value_to_si};

/// One axis: a preset key and its values, in the key's units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Preset key (a numeric key of `PARAM_SPECS`).
    pub key: String,
    /// Values in the key's unit (a bool key: 0 for false, 1 for true).
    pub values: Vec<f64>,
}

/// One named sweep, expanded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepDef {
    /// Name (the table name under `[sweep]`).
    pub name: String,
    /// Title for plots and the summary.
    pub title: String,
    /// Circuits compared at each point, in the order given.
    pub circuits: Vec<Architecture>,
    /// Axes; the first varies slowest in the point order.
    pub axes: Vec<Axis>,
    /// Fixed overrides applied before the axes, as (key, TOML value text).
    pub set: Vec<(String, String)>,
    /// Global index of the sweep's first point.
    pub first_point: usize,
    /// Number of points (product of the axis lengths).
    pub points: usize,
}

impl SweepDef {
    /// Axis value indices of the sweep's `local`-th point (first axis slowest).
    pub fn indices(&self, local: usize) -> Vec<usize> {
        let mut rest = local;
        let mut idx = vec![0; self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            idx[i] = rest % a.values.len();
            rest /= a.values.len();
        }
        idx
    }
}

/// Value of a base-case parameter, in key units, for plots (baseline marker) and columns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaseValue {
    /// Preset key.
    pub key: String,
    /// Value of the base case, key units.
    pub value: f64,
}

/// Root finding for `--target-flow-duty`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Flow duty to reach.
    pub flow_duty: f64,
    /// Stop when |flow duty - target| <= this.
    pub tolerance: f64,
    /// Bracket on the command duty.
    pub duty_range: (f64, f64),
    /// Most model evaluations per circuit and point.
    pub max_evaluations: u32,
}

impl Target {
    /// Command duties searched: the range of Fig 4.13's command duties, 5-95 %.
    pub const DUTY_RANGE: (f64, f64) = (0.05, 0.95);
    /// Most runs per search (our choice, docs/sweep.md): a search that needs more is reported as
    /// failed rather than left to run on.
    pub const MAX_EVALUATIONS: u32 = 40;

    /// A search for `flow_duty` within `tolerance` over [`Target::DUTY_RANGE`], at most
    /// [`Target::MAX_EVALUATIONS`] runs (what `--target-flow-duty` and `reproduce` search).
    pub fn new(flow_duty: f64, tolerance: f64) -> Self {
        Target { flow_duty, tolerance, duty_range: Self::DUTY_RANGE, max_evaluations: Self::MAX_EVALUATIONS }
    }
}

/// Everything needed to run a sweep and to write its outputs: stored in the journal's first line,
/// so `merge` needs nothing but the shard folders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Format version of the journal.
    pub version: u32,
    /// Preset name.
    pub preset: String,
    /// Preset file as given on the command line.
    pub source: String,
    /// The named sweeps, in file order.
    pub sweeps: Vec<SweepDef>,
    /// Base-case values of every axis key and of `lock_open_travel_mm` (the unlock-distance offset).
    pub base: Vec<BaseValue>,
    /// The solver every point runs with, in words (summary and plot captions).
    pub solver: String,
    /// Settings of the base case: time step, s.
    pub time_step_s: f64,
    /// Settings of the base case: period cap.
    pub max_periods: u32,
    /// Settings of the base case: steady-state tolerance.
    pub steady_tolerance: f64,
    /// The base case (preset and `--set`) as a self-contained preset: `--resume` and `merge`
    /// refuse journals of a different base case.
    pub base_case: String,
    /// `--target-flow-duty`, if given.
    pub target: Option<Target>,
    /// `--set` overrides given on the command line.
    pub overrides: Vec<String>,
    /// Output columns.
    pub columns: Vec<String>,
    /// Total number of points over every sweep.
    pub total_points: usize,
}

impl Plan {
    /// The sweep a global point index belongs to, and the local index within it.
    pub fn locate(&self, point: usize) -> Option<(&SweepDef, usize)> {
        self.sweeps
            .iter()
            .find(|s| point >= s.first_point && point < s.first_point + s.points)
            .map(|s| (s, point - s.first_point))
    }

    /// Base-case value of a key, in key units.
    pub fn base_value(&self, key: &str) -> Option<f64> {
        self.base.iter().find(|b| b.key == key).map(|b| b.value)
    }

    /// Keys that get a column (every axis key of every sweep, first appearance order).
    pub fn axis_keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = Vec::new();
        for s in &self.sweeps {
            for a in &s.axes {
                if !keys.contains(&a.key) {
                    keys.push(a.key.clone());
                }
            }
        }
        keys
    }
}

/// Where a sweep definition lives, for error messages.
pub struct Source<'a> {
    /// File name as shown to the user.
    pub file: &'a str,
    /// Its text (to find line numbers).
    pub text: &'a str,
}

impl Source<'_> {
    fn err(&self, section: &str, needle: &str, key: String, message: String) -> PresetError {
        PresetError { file: self.file.to_string(), line: self.line(section, needle), key: Some(key), message }
    }

    /// Line of the first occurrence of `needle` after the `[section]` header (or of the header).
    fn line(&self, section: &str, needle: &str) -> Option<usize> {
        crate::tables::line_of(self.text, section, needle)
    }

    fn header_line(&self, section: &str) -> usize {
        self.line(section, "").unwrap_or(usize::MAX)
    }
}

/// Round to 12 significant digits so that linspace values read back cleanly (0.06, not
/// 0.060000000000000005).
pub fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn range_args(v: &toml::Value) -> Option<(f64, f64, i64)> {
    let a = v.as_array()?;
    if a.len() != 3 {
        return None;
    }
    Some((number(&a[0])?, number(&a[1])?, a[2].as_integer()?))
}

/// Values of one axis table over a key of `kind`; the message says what is wrong.
///
/// A bool key takes `values = [false, true]` only (booleans, as everywhere else: a number such
/// as 0, 1 or 0.5 is refused); its values are kept as 0 (false) and 1 (true).
fn axis_values(t: &toml::Table, kind: Kind) -> Result<Vec<f64>, String> {
    let forms: Vec<&str> = ["values", "linspace", "logspace"].into_iter().filter(|k| t.contains_key(*k)).collect();
    if forms.len() != 1 {
        return Err("an axis needs exactly one of `values = [..]`, `linspace = [start, stop, n]`, \
                    `logspace = [start, stop, n]`"
            .into());
    }
    for k in t.keys() {
        if !matches!(k.as_str(), "key" | "values" | "linspace" | "logspace") {
            return Err(format!("unknown axis field `{k}`: allowed key, values, linspace, logspace"));
        }
    }
    let form = forms[0];
    let v = &t[form];
    if kind == Kind::Bool && form != "values" {
        return Err(format!("a bool key takes `values = [false, true]`, not `{form}`"));
    }
    if form == "values" {
        let what = if kind == Kind::Bool { "booleans (true or false)" } else { "numbers" };
        let a = v.as_array().ok_or(format!("`values` must be an array of {what}"))?;
        if a.is_empty() {
            return Err("empty range: `values` has no values".into());
        }
        return a
            .iter()
            .map(|x| match (kind, x, number(x)) {
                (Kind::Bool, toml::Value::Boolean(b), _) => Ok(if *b { 1.0 } else { 0.0 }),
                (Kind::Real | Kind::Integer, toml::Value::Float(_) | toml::Value::Integer(_), Some(n)) => Ok(n),
                _ => Err(format!("`values` must hold {what}, found {x}")),
            })
            .collect();
    }
    let (a, b, n) = range_args(v).ok_or(format!("`{form}` must be [start, stop, n] with n a whole number"))?;
    if n < 1 {
        return Err(format!("empty range: `{form}` has n = {n}; n must be at least 1"));
    }
    if !(a.is_finite() && b.is_finite()) {
        return Err(format!("`{form}` bounds must be finite"));
    }
    if n > 1_000_000 {
        return Err(format!("`{form}` has n = {n}; at most 1000000 values per axis"));
    }
    let n = n as usize;
    let frac = |i: usize| if n == 1 { 0.0 } else { i as f64 / (n - 1) as f64 };
    if form == "linspace" {
        Ok((0..n).map(|i| tidy(a + (b - a) * frac(i))).collect())
    } else {
        if !(a > 0.0 && b > 0.0) {
            return Err(format!("`logspace` bounds must be positive, found [{a}, {b}]"));
        }
        let (la, lb) = (a.ln(), b.ln());
        Ok((0..n).map(|i| tidy((la + (lb - la) * frac(i)).exp())).collect())
    }
}

fn circuits(v: &toml::Value) -> Result<Vec<Architecture>, String> {
    let a = v.as_array().ok_or("`circuits` must be an array of names")?;
    if a.is_empty() {
        return Err("`circuits` is empty".into());
    }
    let mut out = Vec::new();
    for c in a {
        let k = c
            .as_str()
            .and_then(Architecture::from_name)
            .ok_or(format!("unknown circuit {c}: allowed {}", Architecture::names_quoted(false)))?;
        if out.contains(&k) {
            return Err(format!("circuit \"{}\" listed twice", k.name()));
        }
        out.push(k);
    }
    Ok(out)
}

fn set_table(v: &toml::Value) -> Result<Vec<(String, toml::Value)>, String> {
    let t = v.as_table().ok_or("`set` must be a table of preset keys")?;
    Ok(t.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
}

/// A sweep before expansion into points.
struct Raw<'a> {
    name: String,
    section: String,
    table: &'a toml::Table,
}

/// Read the `[sweep]` table of a preset into sweep definitions (without point numbering).
///
/// Every axis value is checked against its key's range and applied to a copy of `base`, so a
/// bad definition fails here, before any simulation, with the file, line, key and allowed range.
///
/// The circuits: a sweep with a `circuits` list (its own or the table's default) runs those; a
/// sweep without one runs the base case's own circuit. `circuit_override` is the `--set
/// circuit=..` assignment the base case was built with, if any: together with a `circuits` list
/// it is an error naming both, since one of them would be ignored.
pub fn parse(
    sweep: &toml::Table,
    src: &Source,
    base: &Case,
    only: &[String],
    circuit_override: Option<&str>,
) -> Result<Vec<SweepDef>, PresetError> {
    let mut raws: Vec<Raw> = Vec::new();
    let mut default_circuits: Option<Vec<Architecture>> = None;
    let mut default_set: Vec<(String, toml::Value)> = Vec::new();
    if sweep.contains_key("axes") {
        raws.push(Raw { name: "sweep".into(), section: "sweep".into(), table: sweep });
    } else {
        for (k, v) in sweep {
            match (k.as_str(), v) {
                ("circuits", v) => {
                    default_circuits =
                        Some(circuits(v).map_err(|m| src.err("sweep", "circuits", "sweep.circuits".into(), m))?)
                }
                ("set", v) => default_set = set_table(v).map_err(|m| src.err("sweep", "set", "sweep.set".into(), m))?,
                (name, toml::Value::Table(t)) => {
                    raws.push(Raw { name: name.to_string(), section: format!("sweep.{name}"), table: t })
                }
                (name, _) => {
                    return Err(src.err(
                        "sweep",
                        name,
                        format!("sweep.{name}"),
                        "expected a named sweep table `[sweep.NAME]` (or `circuits`, `set` defaults)".into(),
                    ));
                }
            }
        }
    }
    if raws.is_empty() {
        return Err(src.err("sweep", "", "sweep".into(), "no sweep defined: add `[sweep.NAME]` with `axes`".into()));
    }
    raws.sort_by_key(|r| (src.header_line(&r.section), r.name.clone()));
    for o in only {
        if !raws.iter().any(|r| &r.name == o) {
            let names: Vec<&str> = raws.iter().map(|r| r.name.as_str()).collect();
            return Err(PresetError {
                file: "--only".into(),
                line: None,
                key: Some(o.clone()),
                message: format!("no sweep named `{o}`: the file defines {}", names.join(", ")),
            });
        }
    }
    let mut out = Vec::new();
    for r in raws.iter().filter(|r| only.is_empty() || only.contains(&r.name)) {
        out.push(parse_one(r, src, base, default_circuits.as_deref(), &default_set, circuit_override)?);
    }
    Ok(out)
}

fn parse_one(
    r: &Raw,
    src: &Source,
    base: &Case,
    default_circuits: Option<&[Architecture]>,
    default_set: &[(String, toml::Value)],
    circuit_override: Option<&str>,
) -> Result<SweepDef, PresetError> {
    let sec = r.section.as_str();
    let e = |needle: &str, key: String, m: String| src.err(sec, needle, key, m);
    for k in r.table.keys() {
        if !matches!(k.as_str(), "title" | "circuits" | "set" | "axes") {
            return Err(e(k, format!("{sec}.{k}"), "unknown sweep field: allowed title, circuits, set, axes".into()));
        }
    }
    let title = match r.table.get("title") {
        Some(v) => {
            v.as_str().ok_or_else(|| e("title", format!("{sec}.title"), "expected a string".into()))?.to_string()
        }
        None => r.name.clone(),
    };
    let listed = match r.table.get("circuits") {
        Some(v) => Some((circuits(v).map_err(|m| e("circuits", format!("{sec}.circuits"), m))?, sec.to_string())),
        None => default_circuits.map(|c| (c.to_vec(), "sweep".to_string())),
    };
    let circuits = match (listed, circuit_override) {
        (Some((_, at)), Some(o)) => {
            return Err(src.err(
                &at,
                "circuits",
                format!("{at}.circuits"),
                format!(
                    "`{at}.circuits` lists the circuits to run and `--set {o}` chooses one: give one or the \
                     other (leave out --set circuit to run the listed circuits, or sweep a table without \
                     `circuits` to run the case's own circuit)"
                ),
            ));
        }
        (Some((c, _)), None) => c,
        // no list: the case's own circuit (`circuit = ..` of the preset or `--set circuit=..`)
        (None, _) => vec![base.circuit.architecture()],
    };
    let simulated: Vec<softswitch_core::params::Circuit> =
        circuits.iter().filter_map(|a| a.circuit(base.circuit.held_at().unwrap_or(0.0))).collect();
    let mut set: Vec<(String, toml::Value)> = default_set.to_vec();
    if let Some(v) = r.table.get("set") {
        for (k, v) in set_table(v).map_err(|m| e("set", format!("{sec}.set"), m))? {
            set.retain(|(q, _)| q != &k);
            set.push((k, v));
        }
    }
    let mut case = *base;
    for (k, v) in &set {
        if k == "circuit" {
            return Err(e(k, format!("{sec}.set.{k}"), "set the circuits with `circuits = [..]`".into()));
        }
        set_key(&mut case, k, v).map_err(|m| e(k, format!("{sec}.set.{k}"), m))?;
        check_key_applies(k, &simulated).map_err(|m| e(k, format!("{sec}.set.{k}"), m))?;
    }
    let axes_v = r
        .table
        .get("axes")
        .ok_or_else(|| e("", sec.to_string(), "a sweep needs `axes = [{ key = .., .. }]`".into()))?;
    let arr = axes_v
        .as_array()
        .ok_or_else(|| e("axes", format!("{sec}.axes"), "`axes` must be an array of axis tables".into()))?;
    if arr.is_empty() {
        return Err(e("axes", format!("{sec}.axes"), "`axes` is empty".into()));
    }
    let mut axes: Vec<Axis> = Vec::new();
    let mut points: usize = 1;
    for (i, a) in arr.iter().enumerate() {
        let at = format!("{sec}.axes[{i}]");
        let t = a.as_table().ok_or_else(|| {
            e("axes", at.clone(), "expected an axis table `{ key = \"duty\", linspace = [..] }`".into())
        })?;
        let key = t
            .get("key")
            .and_then(|k| k.as_str())
            .ok_or_else(|| e("axes", at.clone(), "an axis needs `key = \"<preset key>\"`".into()))?;
        let needle = format!("\"{key}\"");
        let named = format!("{at} ({key})");
        let Some(ps) = spec(key) else {
            let hint = softswitch_core::keys::PARAM_SPECS
                .iter()
                .map(|s| s.key)
                .filter(|k| key.get(..3).is_some_and(|p| k.starts_with(p)))
                .take(6)
                .collect::<Vec<_>>();
            let msg = if hint.is_empty() {
                format!("unknown key `{key}`: an axis must be a numeric preset key (see `softswitch keys`)")
            } else {
                format!("unknown key `{key}`: did you mean {}?", hint.join(" or "))
            };
            return Err(e(&needle, named, msg));
        };
        if axes.iter().any(|x| x.key == key) {
            return Err(e(&needle, named, format!("key `{key}` is swept twice")));
        }
        check_key_applies(key, &simulated).map_err(|m| e(&needle, named.clone(), m))?;
        let values = axis_values(t, ps.kind).map_err(|m| e(&needle, named.clone(), m))?;
        for &v in &values {
            let tv = match ps.kind {
                Kind::Bool => toml::Value::Boolean(v == 1.0),
                Kind::Integer if v == v.round() && v.abs() < 1e15 => toml::Value::Integer(v as i64),
                _ => toml::Value::Float(v),
            };
            let si = value_to_si(ps, &tv).map_err(|m| e(&needle, named.clone(), m))?;
            (ps.set)(&mut case, si);
        }
        points = points
            .checked_mul(values.len())
            .filter(|&p| p <= 10_000_000)
            .ok_or_else(|| e(&needle, named.clone(), "too many points (more than 10 million)".into()))?;
        axes.push(Axis { key: key.to_string(), values });
    }
    Ok(SweepDef {
        name: r.name.clone(),
        title,
        circuits,
        axes,
        set: set.into_iter().map(|(k, v)| (k, v.to_string())).collect(),
        first_point: 0,
        points,
    })
}

/// Parse a `set` entry's value text back into a TOML value.
pub fn set_value(text: &str) -> Option<toml::Value> {
    format!("v = {text}").parse::<toml::Table>().ok().and_then(|mut t| t.remove("v"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(text: &str) -> Result<Vec<f64>, String> {
        let t: toml::Table = format!("a = {text}").parse().map_err(|e| format!("{e}"))?;
        let key = t["a"].get("key").and_then(|k| k.as_str()).ok_or("no key")?;
        axis_values(t["a"].as_table().ok_or("not a table")?, spec(key).ok_or("unknown key")?.kind)
    }

    #[test]
    fn linspace_values_are_tidy_and_include_both_ends() {
        let v = axis("{ key = \"duty\", linspace = [0.05, 0.95, 91] }").unwrap();
        assert_eq!(v.len(), 91);
        assert_eq!((v[0], v[1], v[90]), (0.05, 0.06, 0.95));
        assert!(v.windows(2).all(|w| ((w[1] - w[0]) - 0.01).abs() < 1e-12));
    }

    #[test]
    fn logspace_is_geometric_between_the_bounds() {
        assert_eq!(axis("{ key = \"gap_um\", logspace = [10.0, 40.0, 3] }").unwrap(), [10.0, 20.0, 40.0]);
        assert!(axis("{ key = \"gap_um\", logspace = [0.0, 40.0, 3] }").unwrap_err().contains("positive"));
    }

    #[test]
    fn malformed_axes_are_rejected() {
        assert!(axis("{ key = \"duty\" }").unwrap_err().contains("exactly one of"));
        assert!(axis("{ key = \"duty\", values = [0.5], linspace = [0.1, 0.2, 2] }").is_err());
        assert!(axis("{ key = \"duty\", linspace = [0.1, 0.2] }").unwrap_err().contains("[start, stop, n]"));
        assert!(axis("{ key = \"duty\", step = 0.1, values = [0.5] }").unwrap_err().contains("unknown axis field"));
    }

    #[test]
    fn a_bool_axis_takes_booleans_only() {
        assert_eq!(axis("{ key = \"lock_port_series\", values = [false, true] }").unwrap(), [0.0, 1.0]);
        for numbers in ["[0.5, 2.0]", "[0, 1]", "[true, 1]"] {
            let e = axis(&format!("{{ key = \"lock_port_series\", values = {numbers} }}")).unwrap_err();
            assert!(e.contains("booleans (true or false)"), "{numbers}: {e}");
        }
        let e = axis("{ key = \"lock_port_series\", linspace = [0.0, 1.0, 2] }").unwrap_err();
        assert!(e.contains("bool key takes `values = [false, true]`"), "{e}");
        // And a numeric key takes no booleans.
        assert!(axis("{ key = \"duty\", values = [true] }").unwrap_err().contains("must hold numbers"));
    }

    #[test]
    fn point_indices_put_the_first_axis_slowest() {
        let s = SweepDef {
            name: "s".into(),
            title: "s".into(),
            circuits: vec![Architecture::SoftSwitch],
            axes: vec![
                Axis { key: "duty".into(), values: vec![0.1, 0.2] },
                Axis { key: "period_s".into(), values: vec![0.1, 0.2, 0.3] },
            ],
            set: Vec::new(),
            first_point: 0,
            points: 6,
        };
        let all: Vec<Vec<usize>> = (0..6).map(|i| s.indices(i)).collect();
        assert_eq!(all, [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]);
    }
}
