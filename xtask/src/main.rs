//! `cargo xtask`: project automation, a thin shell over `aerotrack-repro`. `reproduce`
//! trains the SRM and the PPO agent (or reuses their checkpoints), runs the paper's
//! protocols for PPO, PID and the ground-truth upper bound, runs the statistics, times the
//! simulator, and writes `docs/results/` ([`aerotrack_repro::reproduce`]).
//!
//! `sweep` judges the claims over the paper's unknowns, the claims map
//! ([`aerotrack_repro::sweep::sweep`]); `ablations` trains every recipe of the method with
//! one part taken away ([`aerotrack_repro::ablations::ablations`]); `study` trains N seeds of
//! `ours` and `paper` and writes the power calculation and the agent-level comparisons
//! ([`aerotrack_repro::study::study`]); `rendered` trains the rendered world's detector,
//! puts its p̄ beside the teacher's on the SRM's states and trains the SRM on it
//! ([`aerotrack_repro::rendered::rendered`]); `budget` trains `ours` for several training
//! lengths over a few seeds, the training-budget curve ([`aerotrack_repro::budget::budget`]).
//!
//! ```text
//! cargo xtask reproduce [--quick] [--check] [--fresh] [--episodes N] [--world FILE.toml]
//!     [--out DIR] [--checkpoints DIR] [--seed S] [--seeds N] [--threads N]
//! cargo xtask sweep [--quick] [--fresh] [--out DIR] [--checkpoints DIR] [--threads N]
//! cargo xtask ablations [--quick] [--fresh] [--seeds N] [--recovery-seeds N] [--episodes N]
//!     [--out DIR] [--checkpoints DIR] [--threads N]
//! cargo xtask study [--quick] [--fresh] [--seeds N] [--episodes N] [--out DIR]
//!     [--checkpoints DIR] [--threads N] [--ro-ours LIST --ro-paper LIST] [--only LIST]
//! cargo xtask rendered [--quick] [--full-world] [--check] [--fresh] [--out DIR]
//!     [--checkpoints DIR] [--threads N]
//! cargo xtask budget [--quick] [--fresh] [--seeds N] [--budgets LIST] [--out DIR]
//!     [--checkpoints DIR] [--threads N]
//! cargo xtask label-older PAGE
//! ```

use std::path::Path;
use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, parse_args};
use aerotrack_repro::{Plan, ReproduceArgs, reproduce};
use clap::{Parser, Subcommand};

// The allocator the networks are measured with (docs/PERFORMANCE.md). `cargo xtask` runs
// through cargo, whose `.cargo/config.toml` also sets candle's thread variables to 1.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(name = "cargo xtask", about = "Project automation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Every table and figure of the paper, with ours beside it, into docs/results/.
    Reproduce(ReproduceArgs),
    /// The claims map: each claim over K, the UAV's mode and the cut length, into
    /// docs/results/SWEEP.md.
    Sweep(aerotrack_repro::sweep::SweepArgs),
    /// Which parts of the method matter: every recipe over the seeds, into
    /// docs/results/ABLATIONS.md.
    Ablations(aerotrack_repro::ablations::AblationArgs),
    /// Enough seeds to decide: N seeds of ours and paper, the power calculation first, into
    /// docs/results/STUDY.md.
    Study(aerotrack_repro::study::StudyArgs),
    /// The rendered world: a detector trained on its frames, against the teacher on the
    /// SRM's states, and the SRM trained on it, into docs/results/RENDERED.md.
    Rendered(aerotrack_repro::rendered::RenderedArgs),
    /// The training-budget curve: ours trained for several training lengths over a few
    /// seeds, into docs/results/BUDGET.md.
    Budget(aerotrack_repro::budget::BudgetArgs),
    /// Labels a page the reproduction does not regenerate (SWEEP.md, ABLATIONS.md,
    /// STUDY.md, BUDGET.md) as made by older code, so that `reproduce --check` accepts it as such.
    LabelOlder {
        /// The page, e.g. docs/results/SWEEP.md.
        page: std::path::PathBuf,
    },
}

fn main() -> ExitCode {
    let cli: Cli = parse_args();
    // this crate is `xtask/` in the workspace root
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap_or(Path::new("."));
    match cli.command {
        Command::Reproduce(args) => match Plan::new(&args, root).and_then(|p| reproduce(&p)) {
            Ok(true) => ExitCode::SUCCESS,
            Ok(false) => ExitCode::FAILURE,
            Err(e) => exit_with(&e),
        },
        Command::Sweep(args) => match aerotrack_repro::sweep::sweep(&args, root) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => exit_with(&e),
        },
        Command::Ablations(args) => match aerotrack_repro::ablations::ablations(&args, root) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => exit_with(&e),
        },
        Command::Study(args) => match aerotrack_repro::study::study(&args, root) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => exit_with(&e),
        },
        Command::Rendered(args) => match aerotrack_repro::rendered::rendered(&args, root) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => exit_with(&e),
        },
        Command::Budget(args) => match aerotrack_repro::budget::budget(&args, root) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => exit_with(&e),
        },
        Command::LabelOlder { page } => {
            match aerotrack_repro::provenance::label_older_page(&page) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => exit_with(&e),
            }
        }
    }
}
