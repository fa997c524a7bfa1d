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

/// One episode of a world, by name: the world file, the episode's seed and length, and the
/// controller that plays it (`trace`, `render`). The scenario is each tool's own option,
/// since their defaults differ.
#[derive(clap::Args, Clone, Debug)]
pub struct EpisodeOptions {
    /// The world file (as configs/world.toml; default: the paper's world).
    #[arg(long, value_name = "FILE.toml")]
    pub world: Option<PathBuf>,
    /// Episode seed (with `render`, it draws the scene too).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steps after the reset frame.
    #[arg(long, default_value_t = 400)]
    pub steps: u32,
    /// The controller that plays the episode, by name (aerotrack_registry::CONTROLLERS).
    #[arg(long, default_value = "ground-truth", help = format!("Controller: {}", aerotrack_registry::CONTROLLERS))]
    pub controller: String,
}
