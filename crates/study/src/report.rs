//! The `softswitch simulate --json` / `report.json` document.

use std::path::Path;

use serde::Serialize;
use softswitch_core::RunReport;
use softswitch_core::simulate::Outcome;
use softswitch_core::solver::SolveStats;
use softswitch_core::{Case, Circuit};

/// Most rows written to `trace.csv`; a finer sample interval is widened to fit (with a note).
pub const MAX_TRACE_ROWS: f64 = 1_000_000.0;

/// The JSON document of `--json` and `report.json`: the flattened [`RunReport`] (SI units)
/// plus what identifies the run and what it cost.
#[derive(Clone, Debug, Serialize)]
pub struct JsonReport {
    /// Preset name (its `name` key or file stem).
    pub preset: String,
    /// Preset file as given on the command line.
    pub preset_file: String,
    /// `--set` overrides applied, in order (solver flags included).
    pub overrides: Vec<String>,
    /// Circuit variant: "soft-switch", "locked" or "none".
    pub circuit: &'static str,
    /// Locked piston displacement, m (locked circuit only, else null).
    pub locked_displacement_m: Option<f64>,
    /// The report of the last period.
    #[serde(flatten)]
    pub report: RunReport,
    /// The verdict in words.
    pub verdict_text: &'static str,
    /// Solver work counters of the whole run.
    pub stats: SolveStats,
    /// Wall-clock time of the simulation, s (not of writing files).
    pub wall_time_s: f64,
}

impl JsonReport {
    /// Assemble the document for a finished run.
    pub fn new(
        preset: &str,
        preset_file: &Path,
        overrides: &[String],
        case: &Case,
        outcome: &Outcome,
        wall: f64,
    ) -> Self {
        JsonReport {
            preset: preset.to_string(),
            preset_file: preset_file.display().to_string(),
            overrides: overrides.to_vec(),
            circuit: case.circuit.name(),
            locked_displacement_m: match case.circuit {
                Circuit::Locked { displacement } => Some(displacement),
                _ => None,
            },
            report: outcome.report,
            verdict_text: outcome.report.period.verdict.describe(),
            stats: outcome.stats,
            wall_time_s: wall,
        }
    }

    /// Pretty JSON; floats keep full round-trip precision (serde_json's default).
    pub fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }
}
