//! `cargo xtask`: project automation. `reproduce` trains the SRM and the PPO agent (or
//! reuses their checkpoints), runs the paper's protocols for PPO, PID and the ground-truth
//! upper bound, runs the statistics, times the simulator, and writes `docs/results/`.
//!
//! ```text
//! cargo xtask reproduce [--quick] [--check] [--fresh] [--episodes N] [--out DIR]
//!     [--checkpoints DIR] [--seed S] [--threads N]
//! ```

mod check;
mod claims;
mod pipeline;
mod report;
mod samples;

use std::path::PathBuf;
use std::process::ExitCode;

use aerotrack_examples::{parse_args, usage_error};
use clap::{Parser, Subcommand};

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
}

/// The options of `reproduce`.
#[derive(clap::Args, Clone, Debug)]
pub struct ReproduceArgs {
    /// The same pipeline at small sizes (300 training episodes, 4 episodes per scenario,
    /// 10 robustness runs; about a minute). Writes under target/, never docs/results.
    #[arg(long)]
    pub quick: bool,
    /// Regenerate into target/ and fail with a diff when a file in the output directory
    /// (default docs/results) would change. RUN.md is not compared.
    #[arg(long)]
    pub check: bool,
    /// Train the SRM and the agent again even when matching checkpoints exist (a checkpoint
    /// matches when its config and the code that trained it are this run's).
    #[arg(long)]
    pub fresh: bool,
    /// PPO training episodes instead of the default (8,000; --quick: 300), for trial runs;
    /// writes under target/ unless --out is given.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Output directory (default docs/results; target/aerotrack/quick with --quick,
    /// target/aerotrack/trial with --episodes).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Where checkpoints are kept and looked for (default target/aerotrack).
    #[arg(long)]
    pub checkpoints: Option<PathBuf>,
    /// Root seed of the SRM, the agent and the evaluation episodes.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads of the evaluation (default: all cores). The results do not depend
    /// on it; training uses its config's own `threads`.
    #[arg(long)]
    pub threads: Option<usize>,
}

fn main() -> ExitCode {
    let cli: Cli = parse_args();
    match cli.command {
        Command::Reproduce(args) => match pipeline::Plan::new(&args) {
            Err(e) => usage_error(e),
            Ok(plan) => match pipeline::reproduce(&plan) {
                Ok(true) => ExitCode::SUCCESS,
                Ok(false) => ExitCode::FAILURE,
                Err(e) => {
                    eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
                    ExitCode::FAILURE
                }
            },
        },
    }
}
