//! `softswitch optimize`: its flags. The engine is [`softswitch_study::optimize`]; see
//! `docs/optimize.md`.

pub use softswitch_study::optimize::*;

use std::path::PathBuf;

/// Search method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// CMA-ES (the `cmaes` crate), in the unit box of the bounds.
    Cmaes,
    /// Deterministic compass (coordinate pattern) search, step halved when no move improves.
    Compass,
}

impl From<MethodArg> for Method {
    fn from(x: MethodArg) -> Self {
        match x {
            MethodArg::Cmaes => Method::Cmaes,
            MethodArg::Compass => Method::Compass,
        }
    }
}

/// Arguments of `softswitch optimize`.
#[derive(Debug, clap::Args)]
pub struct OptimizeArgs {
    /// Preset file with an `[optimize]` table.
    pub preset: PathBuf,
    /// Output folder (default: `out/optimize-<preset name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Evaluations (designs) to run, the start design included (default: the file's `budget`).
    #[arg(long, value_name = "N")]
    pub budget: Option<usize>,
    /// Seed of the search (default: the file's `seed`, else 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Search method.
    #[arg(long, value_enum, default_value_t = MethodArg::Cmaes)]
    pub method: MethodArg,
    /// Worker threads and resuming from the journal.
    #[command(flatten)]
    pub journal: crate::JournalArgs,
    /// Skip the recheck of the best design against the converged reference (Euler at 1e-7 s).
    #[arg(long)]
    pub no_recheck: bool,
    /// Override a preset key for every design and point, in the key's units (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Solver choice, as for `sweep` (adaptive unless said otherwise).
    #[command(flatten)]
    pub solver: crate::SolverArgs,
}

impl OptimizeArgs {
    /// The study's arguments.
    pub fn study(&self) -> Args {
        Args {
            preset: self.preset.clone(),
            out: self.out.clone(),
            budget: self.budget,
            seed: self.seed,
            method: self.method.into(),
            threads: self.journal.threads,
            resume: self.journal.resume,
            no_recheck: self.no_recheck,
            set: self.set.clone(),
            quiet: self.quiet,
            solver: self.solver.study(),
        }
    }
}
