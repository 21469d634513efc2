//! The operating windows of `optimize` and `robust` (`[optimize.window.NAME]`): each a one-sweep
//! plan of the base case, read by the sweep's own parser. Both studies read them here, so
//! neither study's parser imports the other's.

use crate::sweep::spec::{Plan, Source};
use crate::tables::{line_of, number};
use softswitch_core::Case;
use softswitch_core::preset::{Preset, PresetError};

/// One operating window: a one-sweep plan of the base case's circuit (`soft-switch` or `dual`).
#[derive(Clone, Debug)]
pub struct Window {
    /// Name (`[optimize.window.NAME]`).
    pub name: String,
    /// The plan of its points (its target flow duty, if any, in `plan.target`).
    pub plan: Plan,
}

/// Read the operating windows `[optimize.window.NAME]` of the `[optimize]` table `opt` of the
/// file `file` (text `text`), each a one-sweep plan of the base case `base` of `preset`, in the
/// order of the file. Shared by `optimize` and `robust` (which has no variables).
pub fn parse_windows(
    file: &str,
    text: &str,
    preset: &Preset,
    base: &Case,
    overrides: &[String],
    opt: &toml::Table,
) -> Result<Vec<Window>, PresetError> {
    let err = |section: &str, needle: &str, key: String, message: String| PresetError {
        file: file.to_string(),
        line: line_of(text, section, needle),
        key: Some(key),
        message,
    };
    let sec = "optimize";
    let circuit = base.circuit.name();
    let wt = opt.get("window").and_then(|w| w.as_table()).ok_or_else(|| {
        err(sec, "", "optimize.window".into(), "no operating window: add `[optimize.window.NAME]` with `axes`".into())
    })?;
    // The sweep parser finds lines under `[sweep.NAME]`: show it the text with the window headers
    // renamed (same lines), then name the keys as written.
    let sweep_text = text.replace("[optimize.window.", "[sweep.");
    let mut windows = Vec::new();
    for (name, w) in wt {
        let wsec = format!("optimize.window.{name}");
        let w = w.as_table().ok_or_else(|| {
            err(sec, name, wsec.clone(), "expected a window table `[optimize.window.NAME]` with `axes`".into())
        })?;
        let mut stripped = w.clone();
        let target = stripped.remove("target_flow_duty");
        let tol = stripped.remove("target_tol");
        if stripped.contains_key("circuits") {
            return Err(err(
                &wsec,
                "circuits",
                format!("{wsec}.circuits"),
                format!(
                    "a window runs the file's circuit (here `{circuit}`; choose it with `circuit = ..` at \
                     the top of the file): `circuits` cannot compare others"
                ),
            ));
        }
        // no `circuits`: the window runs the base case's circuit (the sweep's rule)
        let target = match target {
            None => None,
            Some(v) => match number(&v) {
                Some(x) if x > 0.0 && x < 1.0 => Some(x),
                _ => {
                    return Err(err(
                        &wsec,
                        "target_flow_duty",
                        format!("{wsec}.target_flow_duty"),
                        format!("allowed 0 < target_flow_duty < 1, found {v}"),
                    ));
                }
            },
        };
        let tol = match tol {
            None => 1e-3,
            Some(v) => match number(&v) {
                Some(x) if x > 0.0 && x < 0.1 => x,
                _ => {
                    return Err(err(
                        &wsec,
                        "target_tol",
                        format!("{wsec}.target_tol"),
                        format!("allowed 0 < target_tol < 0.1, found {v}"),
                    ));
                }
            },
        };
        let mut one = toml::Table::new();
        one.insert(name.clone(), toml::Value::Table(stripped));
        let src = Source { file, text: &sweep_text };
        crate::sweep::spec::parse(&one, &src, base, &[], None).map_err(|mut e| {
            e.key = e.key.map(|k| k.replacen("sweep.", "optimize.window.", 1));
            e.message = e.message.replace("[sweep.NAME]", "[optimize.window.NAME]");
            if e.key.as_deref().is_some_and(|k| k.ends_with(".set.circuit")) {
                e.message =
                    "a window runs the file's circuit: choose it with `circuit = ..` at the top of the file".into();
            }
            e
        })?;
        let plan = crate::sweep::prepare(&crate::sweep::Request {
            preset,
            source: file,
            base,
            overrides: overrides.to_vec(),
            table: Some((one, file.to_string())),
            only: &[],
            target_flow_duty: target,
            target_tol: tol,
        })
        .map_err(|e| err(&wsec, "", wsec.clone(), format!("{e:#}")))?;
        windows.push(Window { name: name.clone(), plan });
    }
    windows.sort_by_key(|w| {
        (line_of(text, &format!("optimize.window.{}", w.name), "").unwrap_or(usize::MAX), w.name.clone())
    });
    Ok(windows)
}
