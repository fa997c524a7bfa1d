//! Running episodes: one controller per episode from a factory, episodes in parallel on a
//! rayon pool, records collected in (scenario, episode) order so the result does not depend
//! on the number of threads.

use aerotrack_sim::{
    Controller, Env, ROBUSTNESS_SCENARIO, STABILITY_SCENARIOS, SimConfig, ValidConfig,
};
use rayon::prelude::*;

use crate::config::EvalConfig;
use crate::error::{EvalError, Result, invalid};
use crate::record::{EpisodeRecord, StepRecord};

/// Makes a fresh controller for an episode of a world. It is called inside the worker
/// threads, once per episode, so controllers need not be `Send`; the factory must be `Sync`.
pub type ControllerFactory<'a> =
    dyn Fn(&SimConfig) -> std::result::Result<Box<dyn Controller>, String> + Sync + 'a;

/// Called once after each finished episode (e.g. to advance a progress bar).
pub type Progress<'a> = dyn Fn() + Sync + 'a;

/// A progress callback that does nothing.
pub fn no_progress() {}

/// Runs `episodes` episodes of each named scenario with a fresh controller each, `steps`
/// steps after the reset frame, and returns the records in (scenario, episode) order.
///
/// # Errors
/// An invalid config, an unknown scenario, or a failing factory.
pub fn run_scenarios(
    config: &EvalConfig,
    scenarios: &[&str],
    episodes: u32,
    factory: &ControllerFactory,
    progress: &Progress,
) -> Result<Vec<EpisodeRecord>> {
    config.validate()?;
    if episodes == 0 {
        return Err(invalid("episodes", "at least 1", episodes));
    }
    let mut jobs = Vec::new();
    let mut worlds = Vec::new();
    for (i, name) in scenarios.iter().enumerate() {
        let scenario = config.world.scenario(name)?;
        worlds.push(config.scenario(name)?);
        for e in 0..episodes {
            jobs.push((i, e, scenario.episode_seed(config.root_seed, u64::from(e))));
        }
    }
    let work = || {
        jobs.par_iter()
            .map(|&(i, episode, seed)| {
                let record = run_episode(
                    &worlds[i],
                    scenarios[i],
                    episode,
                    seed,
                    config.steps,
                    factory,
                );
                progress();
                record
            })
            .collect::<Result<Vec<_>>>()
    };
    // our own pool either way, so `RAYON_NUM_THREADS` (set to 1 for candle's sake by the
    // binaries) never limits the evaluation
    let threads = config
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| EvalError::ThreadPool {
            threads,
            message: e.to_string(),
        })?
        .install(work)
}

/// The stability protocol (§4.2): [`EvalConfig::stability_episodes`] episodes of each of the
/// seven scenarios of [`STABILITY_SCENARIOS`], in the paper's order.
///
/// # Errors
/// As [`run_scenarios`].
pub fn run_stability(
    config: &EvalConfig,
    factory: &ControllerFactory,
    progress: &Progress,
) -> Result<Vec<EpisodeRecord>> {
    run_scenarios(
        config,
        &STABILITY_SCENARIOS,
        config.stability_episodes,
        factory,
        progress,
    )
}

/// The robustness protocol (§4.2): [`EvalConfig::robustness_runs`] runs of the robustness
/// scenario (random motion, the signal cut at frames 100..=119).
///
/// # Errors
/// As [`run_scenarios`], and [`EvalError::InvalidParameter`] when the episode ends before
/// there is a frame after the signal's return.
pub fn run_robustness(
    config: &EvalConfig,
    factory: &ControllerFactory,
    progress: &Progress,
) -> Result<Vec<EpisodeRecord>> {
    let back = config.return_frame();
    if config.steps <= back {
        return Err(invalid(
            "steps",
            &format!(
                "greater than {back} for the robustness protocol (the signal comes back at frame {back})"
            ),
            config.steps,
        ));
    }
    run_scenarios(
        config,
        &[ROBUSTNESS_SCENARIO],
        config.robustness_runs,
        factory,
        progress,
    )
}

/// One episode: reset with `seed`, then `steps` steps; records every frame.
fn run_episode(
    world: &ValidConfig,
    scenario: &str,
    episode: u32,
    seed: u64,
    steps: u32,
    factory: &ControllerFactory,
) -> Result<EpisodeRecord> {
    let mut controller = factory(world.get()).map_err(|message| EvalError::Controller {
        context: format!("controller for scenario '{scenario}'"),
        message,
    })?;
    let mut env = Env::new(world);
    let records = env
        .episode(controller.as_mut(), seed, steps)
        .map(|f| StepRecord::from_info(&f.info, f.reward))
        .collect();
    Ok(EpisodeRecord {
        controller: controller.name().to_string(),
        scenario: scenario.to_string(),
        episode,
        seed,
        steps: records,
    })
}
