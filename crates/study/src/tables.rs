//! Reading the text of a study's tables (`[optimize]`, `[tolerances]`, `[wear]`, `[robust]`,
//! `[calibrate]`) next to the preset loader, which does not know them: where a key is written,
//! its number, the tables a journal header records, and the preset text without them. Shared by
//! the parsers of `optimize`, `robust` and `calibrate`, so none of them imports another's.

/// Line of the first `needle` after the `[section]` header (or of the header), 1-based.
pub(crate) fn line_of(text: &str, section: &str, needle: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let header = format!("[{section}]");
    let start = lines.iter().position(|l| l.trim_start().starts_with(&header));
    let from = start.unwrap_or(0);
    let end = lines
        .iter()
        .enumerate()
        .skip(from + 1)
        .find(|(_, l)| l.trim_start().starts_with('['))
        .map(|(i, _)| i)
        .unwrap_or(lines.len());
    if !needle.is_empty() {
        if let Some(i) = (from..end).find(|&i| lines[i].contains(needle)) {
            return Some(i + 1);
        }
    }
    start.map(|i| i + 1)
}

/// A TOML number (float or integer) as `f64`; `None` for any other value.
pub(crate) fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The tables `names` of a file (those it has) as TOML text, empty when it has none: what a
/// journal header records of them, so a resume with other tables is refused.
pub fn tables_text(whole: &toml::Table, names: &[&str]) -> String {
    let recorded: toml::Table = names.iter().filter_map(|k| Some((k.to_string(), whole.get(*k)?.clone()))).collect();
    if recorded.is_empty() { String::new() } else { toml::to_string(&recorded).unwrap_or_default() }
}

/// The preset text with every table named in `names` (and its sub-tables, `[NAME.x]`) commented
/// out, so line numbers stay: the study tables (`[optimize]`, `[tolerances]`, `[wear]`,
/// `[robust]`) that the preset loader does not know.
pub fn strip_tables(text: &str, names: &[&str]) -> String {
    let mut inside = false;
    let mut out = String::with_capacity(text.len());
    for l in text.lines() {
        let t = l.trim_start();
        if t.starts_with('[') {
            let name = t.trim_start_matches('[').trim_start();
            inside = names
                .iter()
                .any(|n| name.strip_prefix(n).is_some_and(|r| r.trim_start().starts_with(']') || r.starts_with('.')));
        }
        if inside {
            out.push('#');
        }
        out.push_str(l);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stripping_the_robust_tables_keeps_lookalike_names() {
        let t =
            "[tolerances]\na = { uniform = 0.1 }\n[wear]\nkey = \"gap_um\"\n[wearing]\nb = 1\n[robust]\ndraws = 3\n";
        let s = strip_tables(t, &["tolerances", "wear", "robust"]);
        assert_eq!(
            s,
            "#[tolerances]\n#a = { uniform = 0.1 }\n#[wear]\n#key = \"gap_um\"\n[wearing]\nb = 1\n#[robust]\n#draws = 3\n"
        );
    }
}
