//! The reproduce engine: the computations behind `softswitch reproduce`'s figures and tables of
//! the thesis, as typed results.
//!
//! Each item has a compute step in [`items`] that loads its presets through [`Inputs`], runs
//! them (traced with [`traced`] or plain with [`plain`]) and returns a struct of the runs,
//! reports (with their validity flags) and derived numbers the item shows. Nothing here writes
//! a file or formats a number: a front end's writers turn the results into CSV files, tables,
//! plots and the report (the command line's live in `crates/cli/src/reproduce/`).

pub mod items;

use std::path::PathBuf;

use rayon::prelude::*;
use softswitch_core::Case;
use softswitch_core::RunReport;
use softswitch_core::preset::Preset;
use softswitch_core::simulate::{Observer, Outcome, Sample, simulate_with};
use softswitch_core::trace::{TraceRecorder, TraceRow};

use crate::measured::Measured;
use crate::spike::SpikeObserver;
use crate::{StudyError, UsageError};

/// Trace sampling interval of the traced runs, s (10 us: 15,000 rows per baseline period).
pub const TRACE_INTERVAL: f64 = 1e-5;

/// One reproducible item: the id a front end selects it by and what of the thesis it reproduces.
#[derive(Clone, Copy, Debug)]
pub struct Item {
    /// The id (`softswitch reproduce --only ID`).
    pub id: &'static str,
    /// The thesis figure or table, in words.
    pub title: &'static str,
}

/// Every item, in report order.
pub const ITEMS: &[Item] = &[
    Item { id: "fig-2.6", title: "Fig 2.6: valve command, spool displacement and port areas" },
    Item { id: "fig-2.9", title: "Fig 2.9: piston displacement over one cycle, design model" },
    Item { id: "fig-3.7", title: "Fig 3.7: energy lost in the internal piston ports vs port area" },
    Item { id: "fig-4.1", title: "Fig 4.1: control case profiles" },
    Item { id: "fig-4.2", title: "Fig 4.2: baseline case profiles" },
    Item { id: "figs-4.3-4.7", title: "Figs 4.3-4.7: the ten Table 4.2 cases beside the baseline" },
    Item { id: "fig-4.10", title: "Fig 4.10: design model and Updated Models 1-3 on the baseline" },
    Item { id: "table-4.3", title: "Table 4.3: switched-volume pressure spike per case" },
    Item { id: "table-4.5", title: "Table 4.5: efficiency per case" },
    Item { id: "fig-4.13", title: "Fig 4.13: efficiency vs control valve duty" },
];

/// The ten cases of Table 4.2, grouped as in Figs 4.3-4.7: (figure, parameter, high, low).
pub const TABLE_4_2: [(&str, &str, &str, &str); 5] = [
    ("4.3", "Control valve switching period", "period-high", "period-low"),
    ("4.4", "Load pressure", "pressure-high", "pressure-low"),
    ("4.5", "Pump flow rate", "flow-high", "flow-low"),
    ("4.6", "Soft switch unlocking distance", "unlock-high", "unlock-low"),
    ("4.7", "Soft switch spring preload", "preload-high", "preload-low"),
];

/// Control, baseline and the ten Table 4.2 cases, in the order of the thesis' tables.
pub fn all_cases() -> Vec<&'static str> {
    let mut v = vec!["control", "baseline"];
    v.extend(table_4_2_cases());
    v
}

/// The ten Table 4.2 cases, high then low of each parameter, in the order of [`TABLE_4_2`].
pub fn table_4_2_cases() -> Vec<&'static str> {
    TABLE_4_2.iter().flat_map(|(_, _, h, l)| [*h, *l]).collect()
}

/// What the engine reads: the preset folder, the thesis' measured numbers, and the thread count
/// of the simulations. A front end finds the paths (the command line's `--presets`,
/// `--measured`, or the repository's files) and builds this.
pub struct Inputs {
    /// Preset folder: a preset `NAME` is the file `NAME.toml` in it.
    pub presets: PathBuf,
    /// The thesis' measured numbers.
    pub measured: Measured,
    /// Path the measured numbers were read from.
    pub measured_path: PathBuf,
    /// Worker threads for the simulations (0 = every core; more are capped at the cores there are).
    pub threads: usize,
}

impl Inputs {
    /// Read the measured numbers of `measured_path`; a bad file is a usage error ([`crate::ErrorKind::BadInput`]).
    pub fn new(presets: PathBuf, measured_path: PathBuf, threads: usize) -> Result<Self, StudyError> {
        let measured = Measured::load(&measured_path).map_err(|e| anyhow::Error::from(UsageError(format!("{e:#}"))))?;
        Ok(Inputs { presets, measured, measured_path, threads })
    }

    /// Load `<name>.toml` from the preset folder.
    pub fn preset(&self, name: &str) -> Result<Preset, StudyError> {
        let p = self.presets.join(format!("{name}.toml"));
        softswitch_core::preset::load(&p).map_err(|e| anyhow::Error::from(e).into())
    }

    /// The rayon pool of [`Inputs::threads`] the items are to run on (`pool.install(|| ...)`).
    pub fn pool(&self) -> Result<rayon::ThreadPool, StudyError> {
        crate::runner::pool(self.threads)
    }
}

/// The presets an item used, in the order it first loaded them, and every file read for them
/// (each preset's file and the files it extends).
#[derive(Clone, Debug, Default)]
pub struct Used {
    /// Preset names.
    pub presets: Vec<String>,
    /// Preset files read.
    pub files: Vec<PathBuf>,
}

impl Used {
    /// Note a loaded preset.
    pub fn add(&mut self, p: &Preset) {
        if !self.presets.contains(&p.name) {
            self.presets.push(p.name.clone());
        }
        for f in &p.chain {
            if !self.files.contains(f) {
                self.files.push(f.clone());
            }
        }
    }

    /// Load one preset of `inputs` and note it.
    pub fn load(&mut self, inputs: &Inputs, name: &str) -> Result<Preset, StudyError> {
        let p = inputs.preset(name)?;
        self.add(&p);
        Ok(p)
    }

    /// Load the named presets and note them; returns them with their cases.
    pub fn load_all<S: AsRef<str>>(
        &mut self,
        inputs: &Inputs,
        names: &[S],
    ) -> Result<(Vec<Preset>, Vec<Case>), StudyError> {
        let presets: Vec<Preset> =
            names.iter().map(|n| self.load(inputs, n.as_ref())).collect::<Result<_, StudyError>>()?;
        let cases = presets.iter().map(|p| p.case).collect();
        Ok((presets, cases))
    }
}

/// A run with the trace of its last periods.
#[derive(Clone, Debug)]
pub struct Run {
    /// The run's outcome (its report of the last period).
    pub out: Outcome,
    /// Trace rows of the last periods kept, every [`TRACE_INTERVAL`].
    pub rows: Vec<TraceRow>,
    /// The last period's switched-volume pressure spike (see [`SpikeObserver`]), Pa.
    pub spike: Option<f64>,
}

impl Run {
    /// The report of the last simulated period.
    pub fn report(&self) -> &RunReport {
        &self.out.report
    }
}

/// A trace recorder that also finds, at every solver step (not only the traced ones), the
/// switched-volume pressure spike of each period ([`SpikeObserver`]).
pub struct SpikeRecorder {
    /// The trace.
    pub trace: TraceRecorder,
    /// The spike.
    pub spike: SpikeObserver,
}

impl SpikeRecorder {
    /// Keep the trace of the last `keep` periods.
    pub fn new(keep: usize) -> Self {
        SpikeRecorder { trace: TraceRecorder::new(TRACE_INTERVAL, keep), spike: SpikeObserver::default() }
    }
}

impl Observer for SpikeRecorder {
    fn observe(&mut self, s: &Sample) {
        self.trace.observe(s);
        self.spike.observe(s);
    }

    fn period_done(&mut self, period: u32, report: &RunReport) {
        self.trace.period_done(period, report);
        self.spike.period_done(period, report);
    }
}

/// Simulate cases in parallel on the current rayon pool (input order kept), keeping a trace of
/// the last `keep` periods of each.
pub fn traced(cases: &[Case], keep: usize) -> Result<Vec<Run>, StudyError> {
    cases
        .par_iter()
        .map(|c| {
            let mut rec = SpikeRecorder::new(keep);
            let out = simulate_with(c, &mut rec).map_err(anyhow::Error::from)?;
            Ok(Run { out, rows: rec.trace.rows(), spike: rec.spike.last() })
        })
        .collect()
}

/// Simulate cases in parallel on the current rayon pool without traces; the first failure fails all.
pub fn plain(cases: &[Case]) -> Result<Vec<Outcome>, StudyError> {
    crate::runner::simulate_many(cases).into_iter().map(|r| r.map_err(|e| anyhow::Error::from(e).into())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ErrorKind;
    use std::path::Path;

    fn repo(rel: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
    }

    fn inputs() -> Inputs {
        Inputs::new(repo("presets"), repo("data/thesis-measured.toml"), 1).expect("repository inputs")
    }

    #[test]
    fn the_case_lists_follow_the_thesis_tables() {
        let all = all_cases();
        assert_eq!(all.len(), 12);
        assert_eq!(&all[..4], &["control", "baseline", "period-high", "period-low"]);
        assert_eq!(ITEMS.len(), 10);
        assert!(ITEMS.iter().all(|i| !i.title.is_empty()));
    }

    #[test]
    fn bad_inputs_are_bad_input_errors() {
        let e = Inputs::new(repo("presets"), repo("no-such-measured.toml"), 1).err().expect("missing file");
        assert_eq!(e.kind(), ErrorKind::BadInput);
        let e = inputs().preset("no-such-preset").expect_err("missing preset");
        assert_eq!(e.kind(), ErrorKind::BadInput, "{e}");
    }

    #[test]
    fn used_lists_each_preset_and_file_once() {
        let ins = inputs();
        let mut used = Used::default();
        used.load_all(&ins, &["baseline", "baseline", "period-high"]).unwrap();
        assert_eq!(used.presets, ["baseline", "period-high"]);
        let mut files = used.files.clone();
        files.dedup();
        assert_eq!(files.len(), used.files.len());
        assert!(used.files.iter().any(|f| f.ends_with("baseline.toml")));
    }

    #[test]
    fn fig_2_6_returns_two_traced_periods_of_the_design_model_at_60_percent() {
        let f = items::fig_2_6(&inputs()).unwrap();
        assert_eq!(f.used.presets, ["design"]);
        assert_eq!(f.case.params.duty, 0.6);
        let span = f.run.rows.last().unwrap().t - f.t0;
        assert!(span > 1.5 * f.case.params.period && span <= 2.0 * f.case.params.period + 1e-9, "{span}");
        assert!(f.max_area_load > 0.0 && f.max_area_tank > 0.0);
    }
}
