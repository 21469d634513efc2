//! `softswitch sweep` and `softswitch merge`: their flags. The engine is
//! [`softswitch_study::sweep`]; see `docs/sweep.md`.

pub use softswitch_study::sweep::*;

use std::path::PathBuf;

/// Which quantity the x axis of a one-axis duty sweep (Fig 4.13) shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum XAxisArg {
    /// Fraction of the period the load port is open (Fig 4.13's axis).
    ControlValveDuty,
    /// Volume delivered to load over pump volume.
    FlowDuty,
    /// The command duty itself.
    CommandDuty,
}

impl From<XAxisArg> for XAxis {
    fn from(x: XAxisArg) -> Self {
        match x {
            XAxisArg::ControlValveDuty => XAxis::ControlValveDuty,
            XAxisArg::FlowDuty => XAxis::FlowDuty,
            XAxisArg::CommandDuty => XAxis::CommandDuty,
        }
    }
}

/// Arguments of `softswitch sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Preset file with a `[sweep]` table (or a sweep file that `extends` a preset).
    pub preset: PathBuf,
    /// Output folder (default: `out/sweep-<preset name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only the named sweep(s) of the file (repeatable).
    #[arg(long = "only", value_name = "NAME")]
    pub only: Vec<String>,
    /// Override a preset key for every point, in the key's units (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// X axis of the one-axis duty charts (Fig 4.13).
    #[arg(long, value_enum, default_value_t = XAxisArg::ControlValveDuty)]
    pub x_axis: XAxisArg,
    /// At each point, find the command duty that gives this flow duty (0..1) and report it.
    #[arg(long, value_name = "X")]
    pub target_flow_duty: Option<f64>,
    /// Tolerance on the flow duty for `--target-flow-duty` (absolute).
    #[arg(long, default_value_t = 1e-3, value_name = "TOL")]
    pub target_tol: f64,
    /// Worker threads and resuming from the journal.
    #[command(flatten)]
    pub journal: crate::JournalArgs,
    /// Run the K-th of N deterministic shards (K = 0..N-1), e.g. `--shard 0/4`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Instead of the sweep's outputs, check every simulated row against the converged reference
    /// (the thesis Euler solver at 1e-7 s) and write reference-check.csv/.md; exit code 3 if a row
    /// is outside the accuracy bar (docs/solver.md).
    #[arg(long)]
    pub check_reference: bool,
    /// Solver choice (`--solver`, `--dt`, `--rtol`, `--atol`). Sweeps run the adaptive solver
    /// unless `--solver`, `--set solver=...` or the preset's own `solver` key says otherwise;
    /// `euler` is exact thesis mode.
    #[command(flatten)]
    pub solver: crate::SolverArgs,
}

impl SweepArgs {
    /// The study's arguments.
    pub fn study(&self) -> Args {
        Args {
            preset: self.preset.clone(),
            out: self.out.clone(),
            threads: self.journal.threads,
            only: self.only.clone(),
            set: self.set.clone(),
            x_axis: self.x_axis.into(),
            target_flow_duty: self.target_flow_duty,
            target_tol: self.target_tol,
            resume: self.journal.resume,
            shard: self.shard.clone(),
            quiet: self.quiet,
            check_reference: self.check_reference,
            solver: self.solver.study(),
        }
    }
}

/// Arguments of `softswitch merge`.
#[derive(Debug, clap::Args)]
pub struct MergeFlags {
    /// Shard output folders to combine (all of one sweep, or all of one robust study).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// X axis of the one-axis duty charts (Fig 4.13) of a sweep (a robust study has none).
    #[arg(long, value_enum, default_value_t = XAxisArg::ControlValveDuty)]
    pub x_axis: XAxisArg,
    /// No messages.
    #[arg(long, short)]
    pub quiet: bool,
}

impl MergeFlags {
    /// The study's arguments.
    pub fn study(&self) -> MergeArgs {
        MergeArgs { dirs: self.dirs.clone(), out: self.out.clone(), x_axis: self.x_axis.into(), quiet: self.quiet }
    }
}
