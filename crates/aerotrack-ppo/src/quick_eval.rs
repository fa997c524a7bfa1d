//! A quick look at controllers while training (not the paper's protocols at their full
//! size): a few episodes of each scenario through `aerotrack_eval`, summarised with its own
//! metrics, and the validation score that selects the best checkpoint.

use aerotrack_eval::{
    ControllerFactory, EvalConfig, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET, image_quality,
    no_progress, robustness, run_scenarios, summarize,
};
use aerotrack_sim::{Controller, World};

use crate::error::Result;

/// One scenario's summary.
#[derive(Clone, Debug, PartialEq)]
pub struct QuickSummary {
    /// Scenario name.
    pub scenario: String,
    /// Mean accumulated reward per episode (AR).
    pub reward: f64,
    /// Mean p̄ over the image-quality tail ([`IMAGE_QUALITY_TAIL`] frames).
    pub p_tail: f64,
    /// First frame at which the mean p̄ reaches [`IMAGE_QUALITY_TARGET`] (`None`: never).
    pub steps_to_target: Option<u32>,
    /// Share of frames with the vehicle in view.
    pub visible: f64,
    /// Mean CLE in degrees over visible frames (`None` when none is visible).
    pub cle_deg: Option<f64>,
    /// Mean Ro (%) after the robustness protocol's return frame.
    pub ro_pct: f64,
}

/// The quick evaluation's settings: `episodes` episodes of each scenario of `world` from
/// the seeds of `root`, on `threads` threads.
pub fn quick_config(world: &World, episodes: u32, root: u64, threads: usize) -> EvalConfig {
    EvalConfig {
        world: world.clone(),
        root_seed: root,
        stability_episodes: episodes,
        robustness_runs: episodes,
        threads: Some(threads),
        ..EvalConfig::paper()
    }
}

/// Runs the controllers `factory` makes for `config.stability_episodes` episodes of each
/// named scenario and summarises each scenario.
///
/// # Errors
/// An unknown scenario, a failing factory, or episodes too short for the metrics.
pub fn quick_eval(
    config: &EvalConfig,
    factory: &ControllerFactory,
    scenarios: &[&str],
) -> Result<Vec<QuickSummary>> {
    let mut out = Vec::with_capacity(scenarios.len());
    for name in scenarios {
        let records = run_scenarios(
            config,
            &[name],
            config.stability_episodes,
            factory,
            &no_progress,
        )?;
        let s = summarize(&records, name)?;
        let q = image_quality(&records, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET)?;
        let r = robustness(&records, config.return_frame())?;
        out.push(QuickSummary {
            scenario: name.to_string(),
            reward: s.accumulated_reward,
            p_tail: q.tail_mean,
            steps_to_target: q.step_to_target,
            visible: 1.0 - s.lost_share,
            cle_deg: s.cle_deg.map(|c| c.mean),
            ro_pct: r.total.ro_pct.unwrap_or(f64::NAN),
        });
    }
    Ok(out)
}

impl QuickSummary {
    /// One table line, prefixed by the controller's name.
    pub fn line(&self, controller: &str) -> String {
        format!(
            "{controller:<13} {:<12} AR {:>7.2} p(tail) {:.3} to{IMAGE_QUALITY_TARGET} {:>4} vis {:.3} CLE {} Ro {:.1} %",
            self.scenario,
            self.reward,
            self.p_tail,
            self.steps_to_target
                .map_or("-".to_string(), |v| v.to_string()),
            self.visible,
            self.cle_deg.map_or("-".to_string(), |c| format!("{c:.4}°")),
            self.ro_pct
        )
    }
}

/// The root of the validation episodes: [`aerotrack_sim::Scenario::episode_seed`] under it
/// never meets the evaluation's (root 0 by default) or the training streams.
pub const VALIDATION_ROOT: u64 = 0x7A11_DA7E;

/// The scenarios of the validation score: the robustness scenario (signal cut) and the
/// random motion.
pub const VALIDATION_SCENARIOS: [&str; 2] = ["robustness", "random"];

/// A validation score of a trainer's current greedy policy for checkpoint selection: the
/// mean accumulated reward over `episodes` episodes of each of
/// [`VALIDATION_SCENARIOS`] of the trainer's world, on the validation seeds.
///
/// # Errors
/// As [`quick_eval`].
pub fn validation_score(trainer: &crate::Trainer, episodes: u32) -> Result<f64> {
    let agent = crate::PpoController::from_trainer(trainer);
    let factory =
        move |c: &aerotrack_sim::SimConfig| Ok(Box::new(agent.for_world(c)) as Box<dyn Controller>);
    let config = quick_config(
        trainer.world(),
        episodes,
        VALIDATION_ROOT,
        trainer.config().threads,
    );
    let rows = quick_eval(&config, &factory, &VALIDATION_SCENARIOS)?;
    Ok(rows.iter().map(|r| r.reward).sum::<f64>() / rows.len().max(1) as f64)
}
