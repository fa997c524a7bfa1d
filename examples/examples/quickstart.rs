//! `quickstart`: one episode of the PPO agent against PID (and the ground-truth upper bound)
//! in one scenario, as a small table.
//!
//! The agent is the checkpoint in `--agent DIR` (default `target/aerotrack/ppo/best`, then
//! `target/aerotrack/ppo`: what `train_ppo` writes; then the newest `cargo xtask reproduce`
//! agent, `target/aerotrack/ppo-<hash>/best`). When there is none, it trains a tiny
//! agent first (300 episodes, h = 64, the teacher's p̄ as the reward; a few seconds), which
//! zooms in but tracks poorly: train a real one with `train_ppo` or `cargo xtask reproduce`.
//!
//! `cargo run --release --example quickstart -- [--scenario s-curve] [--seed 7] [--agent DIR]`

use std::path::PathBuf;
use std::process::ExitCode;

use aerotrack_eval::table::markdown_table;
use aerotrack_eval::{EvalConfig, image_quality, no_progress, run_scenarios, summarize};
use aerotrack_examples::{controller_factory, parse_args, usage_error};
use aerotrack_ppo::{PpoController, RewardModel, TrainConfig, Trainer};
use aerotrack_sim::{Controller, Scenario};
use clap::Parser;

#[derive(Parser)]
#[command(about = "One episode of the PPO agent against PID, as a table")]
struct Args {
    /// Scenario: rectilinear, s-curve, random, normal, speed, direction, vibration or
    /// robustness.
    #[arg(long, default_value = "s-curve")]
    scenario: String,
    /// Root seed of the episode (`Scenario::episode_seed(seed, 0)`).
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// A `train_ppo` checkpoint directory (default: target/aerotrack/ppo/best, then
    /// target/aerotrack/ppo, then the newest `cargo xtask reproduce` agent,
    /// target/aerotrack/ppo-<hash>/best; a tiny agent is trained when none exists).
    #[arg(long)]
    agent: Option<PathBuf>,
}

/// The selected agent of the newest `cargo xtask reproduce` run
/// (`target/aerotrack/ppo-<hash>/best`), if any.
fn newest_reproduction_agent() -> Option<PathBuf> {
    std::fs::read_dir("target/aerotrack")
        .ok()?
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().starts_with("ppo-"))
        .map(|e| e.path().join("best"))
        .filter(|d| d.join("weights.safetensors").exists())
        .max_by_key(|d| {
            std::fs::metadata(d.join("weights.safetensors"))
                .and_then(|m| m.modified())
                .ok()
        })
}

fn agent(dir: Option<PathBuf>) -> Result<(PpoController, String), String> {
    let defaults = [
        PathBuf::from("target/aerotrack/ppo/best"),
        PathBuf::from("target/aerotrack/ppo"),
    ];
    let found = match dir {
        Some(d) => Some(d),
        None => defaults
            .into_iter()
            .find(|d| d.join("weights.safetensors").exists())
            .or_else(newest_reproduction_agent),
    };
    if let Some(d) = found {
        let agent = PpoController::load(&d).map_err(|e| e.to_string())?;
        return Ok((agent, format!("the checkpoint in {}", d.display())));
    }
    let cfg = TrainConfig {
        episodes: 300,
        hidden: 64,
        checkpoint_every: 300,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(cfg, RewardModel::teacher()).map_err(|e| e.to_string())?;
    trainer
        .train(&mut |_| {}, &mut |_| Ok(()))
        .map_err(|e| e.to_string())?;
    let what =
        "a tiny agent trained just now (300 episodes, h = 64; no checkpoint found)".to_string();
    Ok((PpoController::from_trainer(&trainer), what))
}

fn main() -> ExitCode {
    if let Some(code) = aerotrack_examples::single_threaded_candle() {
        return code;
    }
    let args: Args = parse_args();
    if let Err(e) = Scenario::builtin(&args.scenario) {
        return usage_error(e);
    }
    let (ppo, what) = match agent(args.agent) {
        Ok(a) => a,
        Err(e) => return usage_error(e),
    };
    let config = EvalConfig {
        root_seed: args.seed,
        ..EvalConfig::paper()
    };
    let ppo_factory =
        move |_: &aerotrack_sim::SimConfig| Ok(Box::new(ppo.clone()) as Box<dyn Controller>);
    let mut rows = Vec::new();
    for name in ["ppo", "pid", "ground-truth"] {
        let result = match name {
            "ppo" => run_scenarios(&config, &[&args.scenario], 1, &ppo_factory, &no_progress),
            other => controller_factory(other)
                .map_err(|message| aerotrack_eval::EvalError::Controller {
                    context: other.into(),
                    message,
                })
                .and_then(|f| run_scenarios(&config, &[&args.scenario], 1, &f, &no_progress)),
        };
        let summary =
            result.and_then(|r| Ok((summarize(&r, &args.scenario)?, image_quality(&r, 100, 0.9)?)));
        let (s, q) = match summary {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        let opt = |v: Option<f64>, d: usize| v.map_or("—".into(), |v| format!("{v:.d$}"));
        rows.push(vec![
            name.to_string(),
            opt(s.cle_px.map(|c| c.mean), 2),
            opt(s.cle_deg.map(|c| c.mean), 4),
            format!("{:.1}", 100.0 * s.lost_share),
            format!("{:.0}", s.mean_zoom),
            format!("{:.3}", q.tail_mean),
            format!("{:.2}", s.accumulated_reward),
        ]);
    }
    println!("PPO agent: {what}");
    println!(
        "scenario {}, seed {}, 400 steps\n",
        args.scenario, args.seed
    );
    print!(
        "{}",
        markdown_table(
            &[
                "controller",
                "CLE px",
                "CLE °",
                "lost %",
                "zoom",
                "p̄ last 100",
                "AR"
            ],
            &rows
        )
    );
    ExitCode::SUCCESS
}
