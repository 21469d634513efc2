//! `softswitch reproduce`: the model versions of the thesis' figures and tables.
//!
//! Each item (see [`ITEMS`]) is computed by the study crate's reproduce engine
//! ([`softswitch_study::reproduce`]: its presets run, typed results back); its writer here
//! writes PNG + SVG plots and the CSV files of the numbers behind them into `<out>/<id>/`, and
//! describes the item in an [`ItemDoc`]. The report
//! (`report.md`, `report.html`) is then assembled from those descriptions, with every table read
//! back from the CSV files the items wrote. Measured numbers of the thesis come from
//! `data/thesis-measured.toml`, never from code.

mod items;
pub use softswitch_study::protocol;
mod provenance;
mod report;
pub mod table;

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::UsageError;
use softswitch_core::preset::Preset;
use softswitch_study::StudyError;
pub use softswitch_study::measured;
use softswitch_study::reproduce::Inputs;

/// Arguments of `softswitch reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
    /// Make only this item (repeatable); default: every item.
    #[arg(long, value_name = "ID")]
    pub only: Vec<String>,
    /// Worker threads for the simulations (default: every core; more are capped at the cores there are).
    #[arg(long, value_name = "N", value_parser = crate::runner::parse_threads, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Folder of the preset files (default: `presets` in the current folder, else the
    /// repository's `presets` folder this binary was built from).
    #[arg(long, value_name = "DIR")]
    pub presets: Option<PathBuf>,
    /// The thesis' measured numbers (default: `data/thesis-measured.toml`, found like `--presets`).
    #[arg(long, value_name = "FILE")]
    pub measured: Option<PathBuf>,
}

/// Default output folder.
pub const DEFAULT_OUT: &str = "out/reproduce";

/// One reproducible item (its id and title are the engine's,
/// [`softswitch_study::reproduce::ITEMS`]).
pub use softswitch_study::reproduce::{ITEMS, Item};

/// The writer of an item: runs the engine's compute step and writes the item's files.
type Make = fn(&Ctx, &str) -> Result<ItemDoc>;

/// The writer of each item, by id.
const WRITERS: &[(&str, Make)] = &[
    ("fig-2.6", items::fig_2_6),
    ("fig-2.9", items::fig_2_9),
    ("fig-3.7", items::fig_3_7),
    ("fig-4.1", items::fig_4_1),
    ("fig-4.2", items::fig_4_2),
    ("figs-4.3-4.7", items::figs_4_3_4_7),
    ("fig-4.10", items::fig_4_10),
    ("table-4.3", items::table_4_3),
    ("table-4.5", items::table_4_5),
    ("fig-4.13", items::fig_4_13),
];

/// Make item `id`: its writer, or an error if the command has none for it.
fn make(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    match WRITERS.iter().find(|(w, _)| *w == id) {
        Some((_, make)) => make(ctx, id),
        None => anyhow::bail!("no writer for item {id}"),
    }
}

/// The valid item ids, in report order.
pub fn ids() -> Vec<&'static str> {
    ITEMS.iter().map(|i| i.id).collect()
}

/// A table of the report: a caption and the CSV file (relative to the output folder) it shows.
#[derive(Clone, Debug)]
pub struct TableRef {
    /// Caption shown above the table.
    pub caption: String,
    /// CSV path relative to the output folder.
    pub csv: String,
}

/// What an item made, for the report.
#[derive(Clone, Debug, Default)]
pub struct ItemDoc {
    /// Item id.
    pub id: String,
    /// Title.
    pub title: String,
    /// Preset names used.
    pub presets: Vec<String>,
    /// Every preset file read (with the files they extend).
    pub preset_files: Vec<PathBuf>,
    /// What the item shows and the choices made, one paragraph per entry.
    pub text: Vec<String>,
    /// PNG images relative to the output folder (an SVG with the same stem sits beside each).
    pub images: Vec<String>,
    /// Tables shown in the report.
    pub tables: Vec<TableRef>,
    /// Other CSV files written (traces), relative to the output folder.
    pub data: Vec<String>,
    /// Wall time of the item, s.
    pub wall_s: f64,
}

/// Shared inputs of the items: the engine's [`Inputs`] (presets, measured numbers, threads) and
/// the output folder.
pub struct Ctx {
    /// What the engine reads.
    pub inputs: Inputs,
    /// Output folder.
    pub out: PathBuf,
}

impl Ctx {
    /// Load `<name>.toml` from the preset folder (`presets`, or `--presets DIR`).
    pub fn preset(&self, name: &str) -> Result<Preset> {
        self.inputs.preset(name).map_err(StudyError::into_inner)
    }

    /// Create and return `<out>/<id>`.
    pub fn item_dir(&self, id: &str) -> Result<PathBuf> {
        let d = self.out.join(id);
        std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
        Ok(d)
    }
}

/// Find a repository file: the given path, else `rel` in the current folder, else `rel` in the
/// repository this binary was built from.
fn locate(given: Option<&Path>, rel: &str, flag: &str) -> Result<PathBuf> {
    if let Some(p) = given {
        if p.exists() {
            return Ok(p.to_path_buf());
        }
        return Err(UsageError(format!("{flag} {}: no such file or folder", p.display())).into());
    }
    let here = PathBuf::from(rel);
    if here.exists() {
        return Ok(here);
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel);
    if repo.exists() {
        return Ok(repo);
    }
    Err(UsageError(format!("cannot find {rel} (run from the repository root or pass {flag})")).into())
}

/// Run the command.
pub fn run(args: &Args) -> Result<()> {
    let valid = ids();
    let mut selected: Vec<&Item> = Vec::new();
    for id in &args.only {
        match ITEMS.iter().find(|i| i.id == id.as_str()) {
            Some(item) if !selected.iter().any(|s| s.id == item.id) => selected.push(item),
            Some(_) => {}
            None => {
                return Err(UsageError(format!("unknown item \"{id}\": valid ids are {}", valid.join(", "))).into());
            }
        }
    }
    if selected.is_empty() {
        selected = ITEMS.iter().collect();
    } else {
        // Report order, whatever the order of --only.
        selected.sort_by_key(|s| ITEMS.iter().position(|i| i.id == s.id));
    }
    let presets = locate(args.presets.as_deref(), "presets", "--presets")?;
    let measured_path = locate(args.measured.as_deref(), "data/thesis-measured.toml", "--measured")?;
    let inputs = Inputs::new(presets, measured_path, args.threads.unwrap_or(0)).map_err(StudyError::into_inner)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let ctx = Ctx { inputs, out: args.out.clone() };
    let pool = ctx.inputs.pool().map_err(StudyError::into_inner)?;
    let total = Instant::now();
    let mut docs = Vec::new();
    let mut failed = Vec::new();
    for item in selected {
        eprintln!("reproduce: {} ...", item.id);
        let t0 = Instant::now();
        // A failing item is reported and the others still run; the command fails at the end.
        let mut doc = match pool.install(|| make(&ctx, item.id)) {
            Ok(doc) => doc,
            Err(e) => {
                eprintln!("reproduce: {} FAILED: {e:#}", item.id);
                failed.push(item.id);
                ItemDoc {
                    id: item.id.into(),
                    title: item.title.into(),
                    text: vec![format!("This item FAILED: {e:#}")],
                    ..ItemDoc::default()
                }
            }
        };
        doc.wall_s = t0.elapsed().as_secs_f64();
        eprintln!("reproduce: {} done in {:.1} s", item.id, doc.wall_s);
        docs.push(doc);
    }
    let prov = provenance::write(&ctx, &docs, pool.current_num_threads(), total.elapsed().as_secs_f64())?;
    report::write(&ctx, args, &docs, &prov)?;
    eprintln!("reproduce: wrote {}", ctx.out.join("report.md").display());
    if !failed.is_empty() {
        anyhow::bail!("{} item(s) failed: {} (see the report)", failed.len(), failed.join(", "));
    }
    Ok(())
}
