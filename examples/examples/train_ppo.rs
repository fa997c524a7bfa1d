//! `train_ppo`: trains the paper's memory-enabled actor-critic with its improved PPO
//! (Algorithm 1; `--envs N` for the lock-step batched form), writing checkpoints, the world,
//! the per-episode CSV and the learning curve to `--out`, and the best-validating segment
//! end to `--out/best` (the same code path as `cargo xtask reproduce`:
//! `aerotrack_repro::train::train_agent` and `aerotrack_ppo::run::ensure`). Run the same
//! command again to resume an interrupted run; a finished one is reused; `--out` holding
//! another run is refused unless `--fresh`.
//!
//! `cargo run --release --example train_ppo -- [--config FILE.toml | --paper] [--episodes N]
//! [--envs N] [--seed 0] [--world FILE.toml] [--recognizer teacher|srm:DIR] [--out DIR]
//! [--fresh] [--quick-eval N] [--allow-other-world]`

use std::process::ExitCode;

use aerotrack_cli::cli::{exit_with, parse_args, say_raw};
use aerotrack_repro::train::{TrainArgs, train_agent};
use clap::Parser;

#[derive(Parser)]
#[command(about = "Train the PPO tracking agent (paper §3.3, Algorithm 1)")]
struct Args {
    #[command(flatten)]
    train: TrainArgs,
}

fn main() -> ExitCode {
    if let Some(code) = aerotrack_examples::single_threaded_candle() {
        return code;
    }
    let args: Args = parse_args();
    match train_agent(&args.train) {
        Ok(summary) => {
            say_raw(summary);
            ExitCode::SUCCESS
        }
        Err(e) => exit_with(&e),
    }
}
