//! The thesis' measured (experiment) numbers, read from `data/thesis-measured.toml`.
//!
//! `reproduce` prints them beside the model's numbers; `calibrate` fits to them when a
//! `[calibrate]` table asks it to (never to the thesis' own model rows, which are not in the file).

use crate::StudyError;
use anyhow::{Context, Result};
use serde::Deserialize;
use std::path::Path;

/// A Table 4.3 entry: the measured switched-volume pressure spike of one case.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureSpike {
    /// Preset name of the case.
    pub case: String,
    /// Measured spike, MPa.
    pub value_mpa: f64,
    /// The thesis' row (Control, Baseline, Early Unlock, Late Unlock).
    pub thesis_row: String,
    /// Where the number is printed.
    pub source: String,
}

/// A Table 4.5 entry: the measured efficiency of one case.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Efficiency {
    /// Preset name of the case.
    pub case: String,
    /// Measured efficiency (Eq 4.1), %.
    pub value_pct: f64,
    /// Where the number is printed.
    pub source: String,
}

/// A Table 4.1/4.2 entry: the flow duty measured at one test point.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlowDuty {
    /// Preset name of the case.
    pub case: String,
    /// Measured flow duty, %.
    pub value_pct: f64,
    /// Where the number is printed.
    pub source: String,
}

/// A number printed in a figure caption.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptionValue {
    /// Preset name of the case.
    pub case: String,
    /// What the number is.
    pub quantity: String,
    /// The value.
    pub value: f64,
    /// Its unit.
    pub unit: String,
    /// Where the number is printed.
    pub source: String,
}

/// Everything in the data file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measured {
    /// Table 4.3.
    #[serde(default)]
    pub pressure_spike: Vec<PressureSpike>,
    /// Table 4.5.
    #[serde(default)]
    pub efficiency: Vec<Efficiency>,
    /// Tables 4.1 and 4.2.
    #[serde(default)]
    pub flow_duty: Vec<FlowDuty>,
    /// Figure captions.
    #[serde(default)]
    pub caption_value: Vec<CaptionValue>,
}

impl Measured {
    /// Read and check the data file (every value finite, no case listed twice per table).
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let m: Measured = toml::from_str(&text).with_context(|| format!("malformed {}", path.display()))?;
        let check = |what: &str, cases: Vec<(&str, f64)>| -> Result<()> {
            let mut seen = std::collections::BTreeSet::new();
            for (c, v) in cases {
                anyhow::ensure!(v.is_finite(), "{}: {what} of {c} is not a number", path.display());
                anyhow::ensure!(seen.insert(c), "{}: {what} lists case {c} twice", path.display());
            }
            Ok(())
        };
        check("pressure_spike", m.pressure_spike.iter().map(|e| (e.case.as_str(), e.value_mpa)).collect())?;
        check("efficiency", m.efficiency.iter().map(|e| (e.case.as_str(), e.value_pct)).collect())?;
        check("flow_duty", m.flow_duty.iter().map(|e| (e.case.as_str(), e.value_pct)).collect())?;
        Ok(m)
    }

    /// The measured spike of a case.
    pub fn spike(&self, case: &str) -> Option<&PressureSpike> {
        self.pressure_spike.iter().find(|e| e.case == case)
    }

    /// The measured efficiency of a case.
    pub fn efficiency(&self, case: &str) -> Option<&Efficiency> {
        self.efficiency.iter().find(|e| e.case == case)
    }

    /// The measured flow duty of a case.
    pub fn flow_duty(&self, case: &str) -> Option<&FlowDuty> {
        self.flow_duty.iter().find(|e| e.case == case)
    }
}
