//! The `[optimize]` table: design variables with bounds, operating windows (sweep-style axes,
//! each point at a target flow duty or a fixed command duty), weights and constraints.
//!
//! ```toml
//! [optimize]
//! budget = 100                      # evaluations (designs), default 100
//! seed = 1
//! variables = [
//!   { key = "preload_n", bounds = [15.0, 60.0] },       # start: the preset's value (or `start = ..`)
//! ]
//!
//! [optimize.window.load_flow]       # one window; a file may hold several
//! target_flow_duty = 0.30           # or leave it out: the command duty of the preset (or `set`)
//! axes = [
//!   { key = "load_pressure_mpa", linspace = [4.5, 6.5, 9] },
//!   { key = "pump_flow_lpm", linspace = [3.0, 5.4, 9] },
//! ]
//! ```
//!
//! The windows are read by the sweep's own parser ([`crate::sweep::spec::parse`]), so their
//! axes, `set` and errors are those of `[sweep]` (docs/sweep.md); errors name the file, line and
//! `optimize...` key.
//!
//! `objective = "quantile"` (with `quantile`, `draws` and the file's `[tolerances]`, read by
//! robust's parser) and `objective = "worst"` (with `scenarios`) score each design over several
//! runs of it instead of its nominal values ([`Objective`]; docs/optimize.md, "Robust objectives").
//!
//! Every window runs the circuit of the file's case (`circuit = ..`, possibly through
//! `extends`, or `--set circuit=..`); any simulated circuit. With a moving locking soft switch
//! (`soft-switch`, `dual`) coverage counts the points whose soft switch operates properly and
//! leads the objective; without one there is no unlock timing to judge, so a point counts when it
//! is operable (ran, valid, within the constraints) and the objective is the window's efficiency
//! ([`Spec::judges_unlock`]; docs/optimize.md, "Every circuit").
//!
//! `[optimize.circuit.NAME]` tables (each with its own `variables`, optional `budget`) make one
//! file search several circuits over the same windows, tolerances and constraints, one after the
//! other ([`parse_for`]; the architecture comparison of `presets/optimize/architectures.toml`).

use crate::StudyError;
use crate::robust::spec::{MAX_DRAWS, Tolerance, Wear, check_key, in_range, parse_tolerances, parse_wear};
use crate::tables::{line_of, number, strip_tables, tables_text};
use crate::window::{Window, parse_windows};
use softswitch_core::Case;
use softswitch_core::keys::spec;
use softswitch_core::params::{Group, Kind};
use softswitch_core::preset::{Preset, PresetError, value_to_si};

/// Default evaluation budget.
pub const DEFAULT_BUDGET: usize = 100;

/// One design variable, in its key's units.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Preset key.
    pub key: String,
    /// Unit of the key.
    pub unit: &'static str,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Start value (the preset's, or `start`).
    pub start: f64,
}

/// One scenario of the `worst` objective: keys set on the design, key units.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// (key, value in the key's units), in the order written.
    pub set: Vec<(String, f64)>,
    /// `key = value, ..` as written (for the summary).
    pub label: String,
}

/// What a design is scored on (docs/optimize.md, "Objectives").
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// The design at its nominal values (the default).
    Nominal,
    /// The `q`-quantile of the coverage over `draws` builds drawn from `tolerances` (the same
    /// unit-cube Sobol points for every design, mapped around that design's own values).
    Quantile {
        /// The quantile, 0 < q < 1.
        q: f64,
        /// Builds per design.
        draws: usize,
        /// The `[tolerances]` table, read by robust's parser around the start design.
        tolerances: Vec<Tolerance>,
    },
    /// The lowest coverage over the scenarios.
    Worst {
        /// At least one.
        scenarios: Vec<Scenario>,
    },
}

impl Objective {
    /// The runs one evaluation makes per design (1, the draws or the scenarios).
    pub fn runs(&self) -> usize {
        match self {
            Objective::Nominal => 1,
            Objective::Quantile { draws, .. } => *draws,
            Objective::Worst { scenarios } => scenarios.len(),
        }
    }
}

/// The optimisation problem.
#[derive(Clone, Debug)]
pub struct Spec {
    /// Title for plots and the summary.
    pub title: String,
    /// Design variables.
    pub variables: Vec<Variable>,
    /// Operating windows.
    pub windows: Vec<Window>,
    /// Default evaluation budget (`--budget` wins).
    pub budget: usize,
    /// Default seed (`--seed` wins).
    pub seed: u64,
    /// Weight of the mean efficiency in the objective.
    pub efficiency_weight: f64,
    /// Weight of the mean unlock-timing margin in the objective.
    pub margin_weight: f64,
    /// Constraint on the peak switched-volume pressure (gauge, MPa), if any.
    pub max_peak_switch_pressure_mpa: Option<f64>,
    /// Constraint on the piston travel (max displacement, mm), if any.
    pub max_piston_travel_mm: Option<f64>,
    /// Initial CMA-ES step, fraction of each variable's bounds.
    pub initial_step: f64,
    /// Start each point's duty search where the nearest earlier evaluation found it (on by
    /// default: the search's answer is the same grid crossing from any start wherever flow duty
    /// is monotone near the target, so memory saves runs without changing scores there;
    /// docs/optimize.md, "Duty memory").
    pub duty_memory: bool,
    /// The `[optimize]` table as TOML text (recorded in the journal).
    pub text: String,
    /// What each design is scored on.
    pub objective: Objective,
    /// The wear curve of the best design's summary, if the file has `[wear]`.
    pub wear: Option<Wear>,
    /// The `[tolerances]` and `[wear]` tables as TOML text (recorded in the journal when not
    /// empty, so a nominal run without them keeps its header).
    pub robust_text: String,
    /// The circuit has a moving locking soft switch, whose unlock timing (thesis section 4.1)
    /// makes a point covered and leads the objective; without one a point counts when it is
    /// operable and the objective is the window's efficiency under the checks.
    pub judges_unlock: bool,
}

/// Line (1-based) of the assignment `key = ..` in the `[section]` table (before its next table).
fn assignment_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let header = format!("[{section}]");
    let mut inside = false;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim_start();
        if t.starts_with('[') {
            inside = t.starts_with(&header);
            continue;
        }
        if inside && t.strip_prefix(key).is_some_and(|r| r.trim_start().starts_with('=')) {
            return Some(i + 1);
        }
    }
    None
}

/// Line (1-based) of the first `needle` at or after the first line holding `anchor` in the
/// `[section]` table; the anchor's line when the needle is not found after it.
fn line_after(text: &str, section: &str, anchor: &str, needle: &str) -> Option<usize> {
    let from = assignment_line(text, section, anchor).or_else(|| line_of(text, section, anchor))?;
    let found = text.lines().enumerate().skip(from - 1).find(|(_, l)| l.contains(needle)).map(|(i, _)| i + 1);
    found.or(Some(from))
}

/// The preset text without its `[optimize...]` tables (commented out, so line numbers stay):
/// the preset loader does not know them.
pub fn strip_optimize(text: &str) -> String {
    strip_tables(text, &["optimize"])
}

/// Line (1-based) of the top-level assignment `key = ..` of a preset text (before any table).
fn top_level_line(text: &str, key: &str) -> Option<usize> {
    for (i, l) in text.lines().enumerate() {
        let t = l.trim_start();
        if t.starts_with('[') {
            return None;
        }
        if let Some(rest) = t.strip_prefix(key) {
            if rest.trim_start().starts_with('=') {
                return Some(i + 1);
            }
        }
    }
    None
}

/// Refuse a base case whose circuit has no moving locking soft switch, naming where its
/// circuit was chosen: an override, this file's `circuit` line, or its `extends` line.
pub(crate) fn check_circuit(
    file: &str,
    text: &str,
    preset: &Preset,
    base: &Case,
    overrides: &[String],
) -> Result<(), PresetError> {
    if base.circuit.components().lock_piston.is_free() {
        return Ok(());
    }
    let name = base.circuit.name();
    let why = format!(
        "circuit `{name}` has no moving locking soft switch, so the coverage (points whose soft switch \
         unlocks in time, thesis section 4.1) is undefined: a robust study runs `soft-switch` or `dual` \
         (`softswitch optimize` takes every circuit, judged by its efficiency)"
    );
    let set = overrides.iter().rev().find(|o| crate::assigns(o, "circuit"));
    let (line, message) = if let Some(o) = set {
        (None, format!("{why} (chosen by `--set {o}`)"))
    } else if let Some(l) = top_level_line(text, "circuit") {
        (Some(l), why)
    } else {
        // the nearest preset of the chain that sets `circuit` (the default circuit otherwise)
        let from = preset.chain.iter().skip(1).find_map(|f| {
            let t = std::fs::read_to_string(f).ok()?;
            top_level_line(&t, "circuit").map(|l| format!("{}:{l}", f.display()))
        });
        let from = from.map_or("the default circuit of the presets it extends".to_string(), |f| format!("set at {f}"));
        (top_level_line(text, "extends"), format!("{why} ({from}, through `extends`)"))
    };
    Err(PresetError { file: file.to_string(), line, key: Some("circuit".into()), message })
}

/// The circuit names of the `[optimize.circuit.NAME]` tables of a file, in the file's order
/// (empty when it has none: the file searches its own circuit).
pub fn circuit_tables(file: &str, text: &str) -> Result<Vec<String>, StudyError> {
    let whole = softswitch_core::preset::parse_table(file, text)?;
    let Some(ct) = whole.get("optimize").and_then(|o| o.get("circuit")) else { return Ok(Vec::new()) };
    let bad = |message: String| PresetError {
        file: file.to_string(),
        line: line_of(text, "optimize", "circuit"),
        key: Some("optimize.circuit".into()),
        message,
    };
    let t = ct.as_table().ok_or_else(|| bad("expected tables `[optimize.circuit.NAME]`".into()))?;
    let mut names: Vec<String> = t.keys().cloned().collect();
    for n in &names {
        let at = format!("optimize.circuit.{n}");
        let e = |message: String| PresetError {
            file: file.to_string(),
            line: line_of(text, &at, ""),
            key: Some(at.clone()),
            message,
        };
        if !t[n].is_table() {
            return Err(e("expected a table `[optimize.circuit.NAME]` with `variables`".into()).into());
        }
        match softswitch_core::circuit::Architecture::from_name(n).and_then(|a| a.circuit(0.0)) {
            Some(_) => {}
            None => {
                return Err(e(format!(
                    "unknown circuit `{n}`: allowed {}",
                    softswitch_core::circuit::Architecture::names_quoted(true)
                ))
                .into());
            }
        }
    }
    names.sort_by_key(|n| (line_of(text, &format!("optimize.circuit.{n}"), "").unwrap_or(usize::MAX), n.clone()));
    Ok(names)
}

/// Read the `[optimize]` table of the file `file` (text `text`) for the preset `preset`, whose
/// base case (solver chosen, overrides applied) is `base`.
pub fn parse(file: &str, text: &str, preset: &Preset, base: &Case, overrides: &[String]) -> Result<Spec, StudyError> {
    parse_for(file, text, preset, base, overrides, None)
}

/// [`parse`] for one `[optimize.circuit.NAME]` table (`circuit`, whose circuit `base` runs):
/// its `variables` and `budget` replace the top-level ones; the windows, constraints, objective
/// and `[tolerances]` are the file's (tolerances of a part the circuit lacks, `passive_*` or
/// `relief_*`, are left out of its builds). No variables is allowed there: the circuit is then
/// evaluated at the preset's values once.
pub fn parse_for(
    file: &str,
    text: &str,
    preset: &Preset,
    base: &Case,
    overrides: &[String],
    circuit: Option<&str>,
) -> Result<Spec, StudyError> {
    let err = |section: &str, needle: &str, key: String, message: String| PresetError {
        file: file.to_string(),
        line: line_of(text, section, needle),
        key: Some(key),
        message,
    };
    let whole = softswitch_core::preset::parse_table(file, text)?;
    let Some(opt) = whole.get("optimize") else {
        return Err(
            err("", "", "optimize".into(), "no [optimize] table (see docs/optimize.md for the format)".into()).into()
        );
    };
    let opt =
        opt.as_table().ok_or_else(|| err("", "optimize", "optimize".into(), "expected a table `[optimize]`".into()))?;
    let sec = "optimize";
    for k in opt.keys() {
        if !matches!(
            k.as_str(),
            "title"
                | "budget"
                | "seed"
                | "variables"
                | "window"
                | "efficiency_weight"
                | "margin_weight"
                | "max_peak_switch_pressure_mpa"
                | "max_piston_travel_mm"
                | "initial_step"
                | "duty_memory"
                | "objective"
                | "quantile"
                | "draws"
                | "scenarios"
                | "circuit"
        ) {
            return Err(err(
                sec,
                k,
                format!("optimize.{k}"),
                "unknown field: allowed title, budget, seed, variables, window, efficiency_weight, margin_weight, \
                 max_peak_switch_pressure_mpa, max_piston_travel_mm, initial_step, duty_memory, objective, quantile, \
                 draws, scenarios, circuit"
                    .into(),
            )
            .into());
        }
    }
    if circuit.is_none() && opt.contains_key("circuit") {
        return Err(err(
            sec,
            "circuit",
            "optimize.circuit".into(),
            "this file compares circuits ([optimize.circuit.NAME] tables): each is loaded with its table \
             (`softswitch optimize` does so)"
                .into(),
        )
        .into());
    }
    // the table holding the variables (and budget): [optimize], or [optimize.circuit.NAME]
    let (vsec, vt) = match circuit {
        None => (sec.to_string(), opt),
        Some(name) => {
            let at = format!("optimize.circuit.{name}");
            let t = opt
                .get("circuit")
                .and_then(|c| c.get(name))
                .and_then(|t| t.as_table())
                .ok_or_else(|| err(sec, "circuit", at.clone(), format!("no table [{at}]")))?;
            for k in t.keys() {
                if !matches!(k.as_str(), "variables" | "budget") {
                    return Err(
                        err(&at, k, format!("{at}.{k}"), "unknown field: allowed variables, budget".into()).into()
                    );
                }
            }
            if opt.contains_key("variables") {
                return Err(err(
                    sec,
                    "variables",
                    "optimize.variables".into(),
                    "a file with [optimize.circuit.NAME] tables gives each circuit its own `variables` there".into(),
                )
                .into());
            }
            (at, t)
        }
    };
    let vsec = vsec.as_str();
    let real = |k: &str, default: f64, lo: f64, hi: f64| -> Result<f64, PresetError> {
        match opt.get(k) {
            None => Ok(default),
            Some(v) => match number(v) {
                Some(x) if x >= lo && x <= hi => Ok(x),
                _ => Err(err(
                    sec,
                    k,
                    format!("optimize.{k}"),
                    format!("expected a number, allowed {lo} <= {k} <= {hi}; found {v}"),
                )),
            },
        }
    };
    let opt_real = |k: &str| -> Result<Option<f64>, PresetError> {
        match opt.get(k) {
            None => Ok(None),
            Some(v) => match number(v) {
                Some(x) if x > 0.0 && x.is_finite() => Ok(Some(x)),
                _ => Err(err(sec, k, format!("optimize.{k}"), format!("expected a positive number, found {v}"))),
            },
        }
    };
    let title = match opt.get("title") {
        Some(v) => v
            .as_str()
            .ok_or_else(|| err(sec, "title", "optimize.title".into(), "expected a string".into()))?
            .to_string(),
        None => format!("operating window of {}", preset.name),
    };
    let budget = match vt.get("budget").or_else(|| opt.get("budget")) {
        None => DEFAULT_BUDGET,
        Some(v) => match v.as_integer() {
            Some(n) if (1..=1_000_000).contains(&n) => n as usize,
            _ => {
                let (bsec, bkey) = if vt.contains_key("budget") {
                    (vsec, format!("{vsec}.budget"))
                } else {
                    (sec, "optimize.budget".into())
                };
                return Err(err(bsec, "budget", bkey, format!("expected a whole number 1..1000000, found {v}")).into());
            }
        },
    };
    let seed = match opt.get("seed") {
        None => 1,
        Some(v) => match v.as_integer() {
            Some(n) if n >= 0 => n as u64,
            _ => {
                return Err(err(
                    sec,
                    "seed",
                    "optimize.seed".into(),
                    format!("expected a whole number >= 0, found {v}"),
                )
                .into());
            }
        },
    };
    let efficiency_weight = real("efficiency_weight", 0.5, 0.0, 100.0)?;
    let margin_weight = real("margin_weight", 0.5, 0.0, 100.0)?;
    let initial_step = real("initial_step", 0.3, 1e-6, 1.0)?;
    let duty_memory = match opt.get("duty_memory") {
        None => true,
        Some(v) => v.as_bool().ok_or_else(|| {
            err(sec, "duty_memory", "optimize.duty_memory".into(), format!("expected true or false, found {v}"))
        })?,
    };
    let max_peak_switch_pressure_mpa = opt_real("max_peak_switch_pressure_mpa")?;
    let max_piston_travel_mm = opt_real("max_piston_travel_mm")?;

    let circuit_name = base.circuit.name();
    let judges_unlock = base.circuit.components().lock_piston.is_free();

    // windows first: the variables may not be their axes
    let windows = parse_windows(file, text, preset, base, overrides, opt)?;

    let empty = Vec::new();
    let arr = match vt.get("variables") {
        // a circuit of a comparison may have none: it is evaluated once, at the preset's values
        None if circuit.is_some() => &empty,
        None => {
            return Err(err(
                sec,
                "",
                "optimize.variables".into(),
                "no design variables: add `variables = [{ key = .., bounds = [lo, hi] }]`".into(),
            )
            .into());
        }
        Some(vars) => vars.as_array().filter(|a| circuit.is_some() || !a.is_empty()).ok_or_else(|| {
            err(
                vsec,
                "variables",
                format!("{vsec}.variables"),
                "`variables` must be a non-empty array of { key, bounds } tables".into(),
            )
        })?,
    };
    let mut variables: Vec<Variable> = Vec::new();
    for (i, v) in arr.iter().enumerate() {
        let at = format!("{vsec}.variables[{i}]");
        let sec = vsec;
        let t = v.as_table().ok_or_else(|| {
            err(sec, "variables", at.clone(), "expected `{ key = \"preload_n\", bounds = [lo, hi] }`".into())
        })?;
        let key = t
            .get("key")
            .and_then(|k| k.as_str())
            .ok_or_else(|| err(sec, "variables", at.clone(), "a variable needs `key = \"<preset key>\"`".into()))?;
        let needle = format!("\"{key}\"");
        let named = format!("{at} ({key})");
        let e = |m: String| err(sec, &needle, named.clone(), m);
        for k in t.keys() {
            if !matches!(k.as_str(), "key" | "bounds" | "start") {
                return Err(e(format!("unknown variable field `{k}`: allowed key, bounds, start")).into());
            }
        }
        let Some(ps) = spec(key) else {
            let hint: Vec<&str> = softswitch_core::keys::PARAM_SPECS
                .iter()
                .map(|s| s.key)
                .filter(|k| key.get(..3).is_some_and(|p| k.starts_with(p)))
                .take(6)
                .collect();
            return Err(e(if hint.is_empty() {
                format!("unknown key `{key}`: a variable must be a numeric preset key (see `softswitch keys`)")
            } else {
                format!("unknown key `{key}`: did you mean {}?", hint.join(" or "))
            })
            .into());
        };
        if ps.kind != Kind::Real || ps.group == Group::Run {
            return Err(e(format!("`{key}` cannot be a design variable: only real-valued circuit keys can (not counts, switches or run settings)")).into());
        }
        if let Some(what) = base.circuit.components().lacks(ps.group) {
            return Err(e(format!(
                "`{key}` has no effect: circuit `{circuit_name}` has no {what} (choose a circuit with one, e.g. \
                 `circuit = \"dual\"`)"
            ))
            .into());
        }
        if variables.iter().any(|x| x.key == key) {
            return Err(e(format!("key `{key}` is a variable twice")).into());
        }
        if let Some(w) = windows.iter().find(|w| w.plan.axis_keys().iter().any(|k| k == key)) {
            return Err(
                e(format!("key `{key}` is an axis of window `{}`; it cannot also be a variable", w.name)).into()
            );
        }
        // a window's `set` is applied to every evaluation, so it would hold the variable fixed
        // while the history and best design report the searched values
        if let Some(w) = windows.iter().find(|w| w.plan.sweeps.iter().any(|s| s.set.iter().any(|(k, _)| k == key))) {
            let wsec = format!("optimize.window.{}", w.name);
            return Err(err(
                &wsec,
                key,
                format!("{wsec}.set.{key}"),
                format!(
                    "key `{key}` is a design variable ({vsec}.variables[{i}]) and window `{}` sets it: the \
                     window's value would replace every searched value; leave it out of `set` (or of `variables`)",
                    w.name
                ),
            )
            .into());
        }
        if key == "duty" {
            if let Some(w) = windows.iter().find(|w| w.plan.target.is_some()) {
                return Err(e(format!(
                    "window `{}` finds the command duty for its target flow duty; `duty` cannot be a variable",
                    w.name
                ))
                .into());
            }
        }
        let b = t
            .get("bounds")
            .and_then(|b| b.as_array())
            .filter(|a| a.len() == 2)
            .and_then(|a| Some((number(&a[0])?, number(&a[1])?)))
            .ok_or_else(|| e("a variable needs `bounds = [lo, hi]` (two numbers)".into()))?;
        if b.0.is_nan() || b.1.is_nan() || b.0 >= b.1 {
            return Err(e(format!("empty bounds [{}, {}]: need lo < hi", b.0, b.1)).into());
        }
        for x in [b.0, b.1] {
            value_to_si(ps, &toml::Value::Float(x)).map_err(|m| e(format!("bound {x}: {m}")))?;
        }
        let start = match t.get("start") {
            Some(s) => number(s).ok_or_else(|| e(format!("`start` must be a number, found {s}")))?,
            None => crate::sweep::spec::tidy((ps.get)(base) / ps.scale),
        };
        if start.is_nan() || start < b.0 || start > b.1 {
            return Err(e(format!(
                "start value {start} (the preset's, unless `start` is given) is outside the bounds [{}, {}]",
                b.0, b.1
            ))
            .into());
        }
        variables.push(Variable { key: key.to_string(), unit: ps.unit, lo: b.0, hi: b.1, start });
    }
    let start = design_case(base, &variables, &variables.iter().map(|v| v.start).collect::<Vec<_>>())
        .map_err(|m| err(sec, "", "optimize.variables".into(), m))?;
    // a comparison's circuit draws only the tolerances of parts it has
    let mut filtered = whole.clone();
    if circuit.is_some() {
        if let Some(toml::Value::Table(tt)) = filtered.get_mut("tolerances") {
            tt.retain(|k, _| !part_absent(k, base));
        }
    }
    let whole = filtered;
    let objective = parse_objective(file, text, &whole, opt, &start, &windows)?;
    let wear = parse_wear(file, text, &whole, &start, &windows)?;
    let title = match circuit {
        Some(_) => format!("{title}: circuit `{circuit_name}`"),
        None => title,
    };
    Ok(Spec {
        title,
        variables,
        windows,
        budget,
        seed,
        efficiency_weight,
        margin_weight,
        max_peak_switch_pressure_mpa,
        max_piston_travel_mm,
        initial_step,
        duty_memory,
        text: toml::to_string(opt).unwrap_or_default(),
        objective,
        wear,
        robust_text: tables_text(&whole, &["tolerances", "wear"]),
        judges_unlock,
    })
}

/// Whether `key` belongs to a part the circuit of `case` lacks (a `passive_*` key without the
/// passive chamber, a `relief_*` key without the relief valve).
fn part_absent(key: &str, case: &Case) -> bool {
    spec(key).is_some_and(|s| case.circuit.components().lacks(s.group).is_some())
}

/// Read `objective`, `quantile`, `draws` and `scenarios` of the `[optimize]` table `opt` (and
/// `[tolerances]` of the whole file `whole`) for the start design `start`, whose windows are
/// `windows`. Each field belongs to one objective, so a field of another is refused rather than
/// silently ignored.
fn parse_objective(
    file: &str,
    text: &str,
    whole: &toml::Table,
    opt: &toml::Table,
    start: &Case,
    windows: &[Window],
) -> Result<Objective, PresetError> {
    let sec = "optimize";
    // the line assigning `needle = ..` (`quantile` also appears in `objective = "quantile"`)
    let err = |needle: &str, key: &str, message: String| PresetError {
        file: file.to_string(),
        line: assignment_line(text, sec, needle).or_else(|| line_of(text, sec, needle)),
        key: Some(key.to_string()),
        message,
    };
    let kind = match opt.get("objective") {
        None => "nominal",
        Some(v) => match v.as_str() {
            Some(k @ ("nominal" | "quantile" | "worst")) => k,
            _ => {
                return Err(err(
                    "objective",
                    "optimize.objective",
                    format!("unknown objective {v}: allowed \"nominal\" (default), \"quantile\", \"worst\""),
                ));
            }
        },
    };
    for (field, owner) in [("quantile", "quantile"), ("draws", "quantile"), ("scenarios", "worst")] {
        if opt.contains_key(field) && kind != owner {
            return Err(err(
                field,
                &format!("optimize.{field}"),
                format!("`{field}` belongs to objective = \"{owner}\" (this table's objective is \"{kind}\")"),
            ));
        }
    }
    if whole.contains_key("tolerances") && kind != "quantile" {
        return Err(PresetError {
            file: file.to_string(),
            line: line_of(text, "tolerances", ""),
            key: Some("tolerances".into()),
            message: format!(
                "[tolerances] is read only with objective = \"quantile\" (this file's objective is \"{kind}\"); \
                 `softswitch robust` reads it too"
            ),
        });
    }
    match kind {
        "quantile" => {
            let q = match opt.get("quantile") {
                None => {
                    return Err(err(
                        "objective",
                        "optimize.quantile",
                        "objective = \"quantile\" needs `quantile = Q`, 0 < Q < 1 (e.g. 0.1)".into(),
                    ));
                }
                Some(v) => number(v).filter(|q| *q > 0.0 && *q < 1.0).ok_or_else(|| {
                    err("quantile", "optimize.quantile", format!("allowed 0 < quantile < 1, found {v}"))
                })?,
            };
            let draws = match opt.get("draws") {
                None => crate::robust::spec::DEFAULT_DRAWS,
                Some(v) => v.as_integer().filter(|n| (1..=MAX_DRAWS as i64).contains(n)).ok_or_else(|| {
                    err("draws", "optimize.draws", format!("expected a whole number 1..{MAX_DRAWS}, found {v}"))
                })? as usize,
            };
            if !whole.contains_key("tolerances") {
                return Err(err(
                    "objective",
                    "optimize.objective",
                    "objective = \"quantile\" draws its builds from a [tolerances] table: add one (docs/robust.md)"
                        .into(),
                ));
            }
            let tolerances = parse_tolerances(file, text, whole, start, windows)?;
            Ok(Objective::Quantile { q, draws, tolerances })
        }
        "worst" => {
            let arr = opt.get("scenarios").and_then(|v| v.as_array()).filter(|a| !a.is_empty()).ok_or_else(|| {
                err(
                    if opt.contains_key("scenarios") { "scenarios" } else { "objective" },
                    "optimize.scenarios",
                    "objective = \"worst\" needs `scenarios = [ { key = value, .. }, .. ]` (at least one)".into(),
                )
            })?;
            let mut scenarios = Vec::new();
            for (i, sc) in arr.iter().enumerate() {
                let at = format!("optimize.scenarios[{i}]");
                let t = sc.as_table().filter(|t| !t.is_empty()).ok_or_else(|| {
                    err("scenarios", &at, format!("expected a table of key = value (key units), found {sc}"))
                })?;
                let mut set = Vec::new();
                for (key, v) in t {
                    let named = format!("{at}.{key}");
                    // the key's line at or after `scenarios` (a variable may name the same key above)
                    let e = |m: String| PresetError {
                        file: file.to_string(),
                        line: line_after(text, sec, "scenarios", key),
                        key: Some(named.clone()),
                        message: m,
                    };
                    let ps = check_key(key, start, windows, "be set by a scenario").map_err(e)?;
                    let x = number(v).ok_or_else(|| e(format!("expected a number in {}, found {v}", ps.unit)))?;
                    in_range(ps, x).map_err(e)?;
                    set.push((key.clone(), x));
                }
                let label = set
                    .iter()
                    .map(|(k, x)| format!("{k} = {}", crate::sweep::flat::fmt_f64(*x)))
                    .collect::<Vec<_>>()
                    .join(", ");
                scenarios.push(Scenario { set, label });
            }
            Ok(Objective::Worst { scenarios })
        }
        _ => Ok(Objective::Nominal),
    }
}

/// A design: the base case with the variables at `x` (key units).
pub fn design_case(base: &Case, vars: &[Variable], x: &[f64]) -> Result<Case, String> {
    let mut c = *base;
    for (v, &xv) in vars.iter().zip(x) {
        let s = spec(&v.key).ok_or_else(|| format!("unknown key `{}`", v.key))?;
        (s.set)(&mut c, xv * s.scale);
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stripping_keeps_lines_and_other_tables() {
        let t = "a = 1\n[optimize]\nbudget = 3\n[optimize.window.w]\naxes = []\n[sweep.x]\nb = 2\n";
        let s = strip_optimize(t);
        assert_eq!(s.lines().count(), t.lines().count());
        assert_eq!(s, "a = 1\n#[optimize]\n#budget = 3\n#[optimize.window.w]\n#axes = []\n[sweep.x]\nb = 2\n");
    }
}
