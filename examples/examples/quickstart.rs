//! `quickstart`: one episode of the PPO agent against PID (and the ground-truth upper bound)
//! in one scenario, as a small table. The agent is `--agent DIR`, else the agent of the
//! default `cargo xtask reproduce` run, else `train_ppo`'s default output, else a tiny agent
//! trained on the spot (a few seconds; it zooms in but tracks poorly). The first line says
//! which, and how long it trained.
//!
//! `cargo run --release --example quickstart -- [--scenario s-curve] [--seed 0]
//! [--agent DIR] [--world FILE.toml] [--allow-other-world]`

use std::path::PathBuf;
use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, parse_args, say};
use aerotrack_registry as registry;
use aerotrack_repro::quickstart;
use clap::Parser;

#[derive(Parser)]
#[command(about = "One episode of the PPO agent against PID, as a table")]
struct Args {
    /// A scenario of the world: rectilinear, s-curve, random, normal, speed, direction,
    /// vibration or robustness.
    #[arg(long, default_value = "s-curve")]
    scenario: String,
    /// Root seed of the episode (`Scenario::episode_seed(seed, 0)`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A checkpoint directory of the agent (`train_ppo`'s `--out` or its `best/`).
    #[arg(long)]
    agent: Option<PathBuf>,
    /// The world file (as configs/world.toml; default: the paper's world).
    #[arg(long, value_name = "FILE.toml")]
    world: Option<PathBuf>,
    /// Use an agent trained in another world.
    #[arg(long)]
    allow_other_world: bool,
}

fn main() -> ExitCode {
    if let Some(code) = aerotrack_examples::single_threaded_candle() {
        return code;
    }
    let a: Args = parse_args();
    let run = registry::world(a.world.as_deref(), "default").and_then(|world| {
        world.config(&a.scenario)?;
        let root = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        let (agent, what) =
            quickstart::agent(a.agent.as_deref(), &root, &world, a.allow_other_world)?;
        Ok((what, quickstart::table(&world, &a.scenario, a.seed, agent)?))
    });
    match run {
        Ok((what, table)) => {
            say(format_args!("PPO agent: {what}\n{table}"));
            ExitCode::SUCCESS
        }
        Err(e) => exit_with(&e),
    }
}
