//! Option groups that several tools share, each written once and flattened into the tools'
//! own clap structs (`#[command(flatten)]`), so that an option means the same and reads the
//! same in every `--help`.

use std::path::PathBuf;

/// How a tool that trains finds and reuses its checkpoints, and how many threads it
/// evaluates on: `cargo xtask reproduce`, `sweep` and `ablations`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RunOptions {
    /// Train again even when matching checkpoints exist (a checkpoint matches when its
    /// config, its world and the code that trained it are this run's).
    #[arg(long)]
    pub fresh: bool,
    /// Where checkpoints are kept and looked for (default target/aerotrack).
    #[arg(long)]
    pub checkpoints: Option<PathBuf>,
    /// Worker threads of the evaluation (default: all cores). The results do not depend on
    /// it; training uses its config's own `threads`.
    #[arg(long)]
    pub threads: Option<usize>,
}
