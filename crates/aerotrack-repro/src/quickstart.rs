//! The first contact: one episode of the PPO agent against PID and the ground-truth upper
//! bound, as a small table (`quickstart`). The agent is the one asked for, else the agent of
//! the default `cargo xtask reproduce` run, else `train_ppo`'s default output, else a tiny
//! agent trained on the spot; the table always says which, and how long it trained.

use std::path::Path;

use aerotrack_eval::table::markdown_table;
use aerotrack_eval::{EvalConfig, image_quality, no_progress, run_scenarios, summarize};
use aerotrack_ppo::{PpoController, RewardModel, TrainConfig, Trainer};
use aerotrack_sim::{Controller, World};

use aerotrack_registry as registry;
use aerotrack_registry::error::Result;

/// Where `train_ppo` writes by default; its `best/` is the second choice of agent.
pub const TRAIN_PPO_DEFAULT: &str = "target/aerotrack/ppo";

/// The agent of the quick start and one line on what it is.
pub fn agent(
    asked: Option<&Path>,
    root: &Path,
    world: &World,
    allow_other_world: bool,
) -> Result<(PpoController, String)> {
    let found = match asked {
        Some(d) => Some((d.to_path_buf(), "the checkpoint asked for")),
        None => crate::stages::reproduction_agent(root, world)
            .map(|d| (d, "the default `cargo xtask reproduce` agent"))
            .or_else(|| {
                let d = root
                    .join(TRAIN_PPO_DEFAULT)
                    .join(aerotrack_ppo::run::BEST_DIR);
                aerotrack_ppo::checkpoint::exists(&d).then_some((d, "`train_ppo`'s default output"))
            }),
    };
    if let Some((dir, what)) = found {
        let agent = registry::load_agent(&dir, world, allow_other_world)?;
        let state = aerotrack_ppo::checkpoint::load_state(&dir)?;
        let total = aerotrack_ppo::checkpoint::load_config(&dir)?.episodes;
        let line = format!(
            "{what}, {} (trained {} of {total} episodes)",
            dir.display(),
            state.train.episodes_done
        );
        return Ok((agent, line));
    }
    // chosen: a few seconds of training, enough to zoom in, not to track well
    let cfg = TrainConfig {
        episodes: 300,
        hidden: 64,
        checkpoint_every: 300,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(cfg, RewardModel::teacher(), world)?;
    trainer.train(&mut |_| {}, &mut |_| Ok(()))?;
    let line = "a tiny agent trained just now (300 episodes, h = 64, the teacher's p̄ as the \
                reward; no trained agent found: run `cargo xtask reproduce` for the real one)"
        .to_string();
    Ok((PpoController::from_trainer(&trainer), line))
}

/// The table of one episode (`Scenario::episode_seed(seed, 0)` of `scenario`) for the agent,
/// PID and the ground truth.
pub fn table(world: &World, scenario: &str, seed: u64, agent: PpoController) -> Result<String> {
    let config = EvalConfig {
        world: world.clone(),
        root_seed: seed,
        ..EvalConfig::paper()
    };
    let ppo: Box<aerotrack_eval::ControllerFactory> =
        Box::new(move |c| Ok(Box::new(agent.for_world(c)) as Box<dyn Controller>));
    let mut rows = Vec::new();
    for name in ["ppo", "pid", "ground-truth"] {
        let factory = match name {
            "ppo" => None,
            other => Some(registry::controller_factory(other, world, false)?),
        };
        let f = factory.as_deref().unwrap_or(ppo.as_ref());
        let records = run_scenarios(&config, &[scenario], 1, f, &no_progress)?;
        let s = summarize(&records, scenario)?;
        let q = image_quality(&records, 100, 0.9)?;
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
    let headers = [
        "controller",
        "CLE px",
        "CLE °",
        "lost %",
        "zoom",
        "p̄ last 100",
        "AR",
    ];
    Ok(format!(
        "scenario {scenario}, seed {seed}, {} steps, world {}\n\n{}",
        config.steps,
        world.hash(),
        markdown_table(&headers, &rows)
    ))
}
