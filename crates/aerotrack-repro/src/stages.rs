//! The stages of a run, each trained or reused by fingerprint: the SRM, the agents of each
//! recipe over the seeds (side by side on the plan's threads), the evaluation of every agent
//! and baseline on the same episodes, and the simulator's speed. Above the plan; below the
//! analysis.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use aerotrack_cli::progress::Progress;
use aerotrack_eval::{
    ControllerFactory, EpisodeRecord, EvalConfig, Protocol, run_robustness, run_stability,
};
use aerotrack_files::{Reuse, fnv_hex};
use aerotrack_ppo::run::{self, BestRecord, RunSpec};
use aerotrack_ppo::{RewardModel, TrainConfig};
use aerotrack_recognition::PipelineConfig;
use aerotrack_registry as registry;
use aerotrack_registry::CODE_HASH;
use aerotrack_registry::error::{Result, ToolError, io};
use aerotrack_registry::recipes::Recipe;
use aerotrack_sim::{Action, Controller, Env, Observation, StepInfo, World};

use crate::plan::{BASELINES, Plan, ReproduceArgs};
pub use aerotrack_ppo::run::Provenance;

/// One line per stage, with its time.
pub(crate) struct Stages {
    pub(crate) total: usize,
    pub(crate) done: Vec<StageTime>,
}

/// A finished stage: its name, what it did, and its wall time.
#[derive(Clone, Debug)]
pub struct StageTime {
    /// The stage.
    pub name: String,
    /// One line on what it did.
    pub detail: String,
    /// Seconds.
    pub seconds: f64,
}

impl Stages {
    pub(crate) fn run<T>(
        &mut self,
        name: &str,
        f: impl FnOnce() -> Result<(T, String)>,
    ) -> Result<T> {
        let k = self.done.len() + 1;
        aerotrack_cli::cli::say(format_args!("[{k}/{}] {name} ...", self.total));
        let t0 = Instant::now();
        let (value, detail) = f().map_err(|e| ToolError::Stage {
            stage: name.to_string(),
            source: Box::new(e),
        })?;
        let seconds = t0.elapsed().as_secs_f64();
        aerotrack_cli::cli::say(format_args!(
            "[{k}/{}] {name}: {detail} ({seconds:.1} s)",
            self.total
        ));
        self.done.push(StageTime {
            name: name.to_string(),
            detail,
            seconds,
        });
        Ok(value)
    }
}

/// The SRM the agent was trained with.
#[derive(Clone, Debug)]
pub struct SrmOutcome {
    /// Its checkpoint directory.
    pub dir: PathBuf,
    /// Samples generated.
    pub samples: usize,
    /// Epochs trained.
    pub epochs: usize,
    /// Final validation MAE.
    pub val_mae: Option<f64>,
    /// Final training MAE.
    pub train_mae: Option<f64>,
    /// Its weights hash.
    pub weights_hash: String,
    /// Trained or reused.
    pub provenance: Provenance,
}

/// One trained agent.
#[derive(Clone, Debug)]
pub struct PpoOutcome {
    /// Its recipe ([`aerotrack_registry::recipes::RECIPES`]).
    pub recipe: &'static str,
    /// Its training seed (`TrainConfig::seed`).
    pub seed: u64,
    /// The run's checkpoint directory (the final weights).
    pub dir: PathBuf,
    /// The checkpoint evaluated as "ppo": `dir/best`, or `dir` without validation.
    pub selected: PathBuf,
    /// The best-validating segment end.
    pub best: Option<BestRecord>,
    /// The training config.
    pub config: TrainConfig,
    /// Episodes done.
    pub episodes: u64,
    /// Minibatch updates done.
    pub updates: u64,
    /// Simulator steps taken in training.
    pub steps: u64,
    /// Mean return and p̄ of the last 100 training episodes.
    pub last_return: f64,
    /// See `last_return`.
    pub last_p: f64,
    /// The run's identity ([`RunSpec::hash`]).
    pub hash: String,
    /// Trained, resumed or reused.
    pub provenance: Provenance,
    /// Wall seconds this run spent on it (training, resuming, or loading when reused).
    pub seconds: f64,
}

/// One agent's records beside every baseline's (the baselines' are shared between the
/// agents: they are evaluated once).
#[derive(Clone)]
pub struct Runs {
    /// The protocols' settings.
    pub config: EvalConfig,
    /// Controller names: ppo, then [`BASELINES`] (pid and ground-truth first), then
    /// ppo-final for the first seed when its selected checkpoint is not the final one.
    pub names: Vec<String>,
    /// Stability records per controller.
    pub stability: Vec<Arc<Vec<EpisodeRecord>>>,
    /// Robustness records per controller.
    pub robustness: Vec<Arc<Vec<EpisodeRecord>>>,
}

/// The simulator's measured speed (machine-dependent; RUN.md only).
#[derive(Clone, Debug)]
pub struct Speed {
    /// Steps per repetition.
    pub steps: u64,
    /// ns per step of each repetition, sorted.
    pub ns_per_step: Vec<f64>,
}

impl Speed {
    /// The median ns per step.
    pub fn median(&self) -> f64 {
        let v = &self.ns_per_step;
        if v.is_empty() {
            return f64::NAN;
        }
        let m = v.len() / 2;
        if v.len() % 2 == 1 {
            v[m]
        } else {
            0.5 * (v[m - 1] + v[m])
        }
    }
}

/// A checkpoint directory's name: `kind-` and the hash of the run's identity and the code.
fn checkpoint_dir(plan: &Plan, kind: &str, identity: &str) -> PathBuf {
    let h = fnv_hex(format!("{identity}\ncode {CODE_HASH}").as_bytes());
    plan.checkpoints.join(format!("{kind}-{h}"))
}

pub(crate) fn remove_dir(dir: &Path) -> Result<()> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| io(dir, e))?;
    }
    Ok(())
}

fn reuse(plan: &Plan) -> Reuse {
    if plan.fresh {
        Reuse::Fresh
    } else {
        Reuse::Matching
    }
}

/// The SRM of `plan`, in its checkpoint directory (named by its settings, world and code).
fn srm_config(plan: &Plan) -> Result<PipelineConfig> {
    let s = &plan.sizes;
    let base = PipelineConfig::new(s.srm_samples, s.srm_epochs, plan.seed, &plan.world, "");
    let identity = serde_json::to_string(&(&base.data, &base.train, plan.world.hash()))
        .map_err(|e| ToolError::Inconsistent(e.to_string()))?;
    Ok(PipelineConfig {
        out: checkpoint_dir(plan, "srm", &identity),
        ..base
    })
}

/// Stage 1: the SRM, trained or reused ([`aerotrack_recognition::pipeline::ensure`]).
pub(crate) fn stage_srm(plan: &Plan) -> Result<(SrmOutcome, String)> {
    let s = &plan.sizes;
    let cfg = srm_config(plan)?;
    let dir = cfg.out.clone();
    let bar = Progress::new(s.srm_epochs as u64 + 1, "SRM", "epochs");
    let ensured =
        aerotrack_recognition::pipeline::ensure(&cfg, CODE_HASH, reuse(plan), |_| bar.inc(1));
    bar.finish();
    let ensured = ensured.map_err(|e| ToolError::from(e).naming_folder("--checkpoints"))?;
    let meta = ensured.meta;
    let provenance = if ensured.trained.is_some() {
        Provenance::Trained
    } else {
        Provenance::Reused
    };
    let detail = format!(
        "{} ({} samples, {} epochs), validation MAE {} → {}",
        if provenance == Provenance::Reused {
            "reused"
        } else {
            "trained"
        },
        s.srm_samples,
        s.srm_epochs,
        meta.val_mae.map_or("—".into(), |v| format!("{v:.4}")),
        plan.show(&dir)
    );
    Ok((
        SrmOutcome {
            dir,
            samples: s.srm_samples,
            epochs: s.srm_epochs,
            val_mae: meta.val_mae,
            train_mae: meta.train_mae,
            weights_hash: meta.weights_hash,
            provenance,
        },
        detail,
    ))
}

/// The order the workers take the jobs in: the one-environment recipes' runs (Algorithm 1,
/// about twice an `ours` agent's time on the 2-core Zen 3, `docs/results/RUN.md`) before the
/// lock-step ones, each group in (recipe, seed) order, so that a long run does not start
/// last and leave the other workers idle. The order changes no result: each run's weights
/// are its own.
fn longest_first(plan: &Plan, recipes: &[Recipe], jobs: &[(usize, u64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&j| recipes[jobs[j].0].config(&plan.sizes.train).envs > 1);
    order
}

/// One training run: the plan whose sizes it trains with, its recipe and its training seed.
pub(crate) type Job<'a> = (&'a Plan, &'a Recipe, u64);

/// Every job of `jobs` trained, resumed or reused side by side on up to `threads` workers,
/// started in `order` (indices into `jobs`; each run's weights do not depend on what runs
/// beside it or when: its arithmetic is its own and single-threaded per network), returned
/// in job order.
pub(crate) fn stage_jobs(
    jobs: &[Job<'_>],
    order: &[usize],
    srm: &SrmOutcome,
    threads: usize,
) -> Result<Vec<(PpoOutcome, String)>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    type Slot = Option<Result<(PpoOutcome, String)>>;
    let done: std::sync::Mutex<Vec<Slot>> =
        std::sync::Mutex::new((0..jobs.len()).map(|_| None).collect());
    let workers = threads.clamp(1, jobs.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(&j) = order.get(i) else { break };
                    let (plan, recipe, seed) = jobs[j];
                    let out = stage_ppo(plan, srm, recipe, seed);
                    if let Ok((agent, detail)) = &out {
                        aerotrack_cli::cli::say(format_args!(
                            "  {} seed {}: {detail}",
                            recipe.name, agent.seed
                        ));
                    }
                    if let Ok(mut d) = done.lock() {
                        d[j] = Some(out);
                    }
                }
            });
        }
    });
    done.into_inner()
        .map_err(|_| ToolError::Inconsistent("a training worker panicked".into()))?
        .into_iter()
        .map(|r| r.ok_or_else(|| ToolError::Inconsistent("a training did not finish".into()))?)
        .collect()
}

/// Stage 2 for several recipes: every (recipe, seed) run of `recipes`, trained side by side
/// on up to `plan.threads` workers ([`stage_jobs`]), returned per recipe in seed order with
/// a detail line each.
pub(crate) fn stage_families(
    plan: &Plan,
    srm: &SrmOutcome,
    recipes: &[Recipe],
) -> Result<Vec<(Vec<PpoOutcome>, String)>> {
    let seeds = plan.sizes.seeds as usize;
    let pairs: Vec<(usize, u64)> = (0..recipes.len())
        .flat_map(|r| (0..seeds).map(move |k| (r, k as u64)))
        .collect();
    let order = longest_first(plan, recipes, &pairs);
    let jobs: Vec<Job<'_>> = pairs
        .iter()
        .map(|&(r, k)| (plan, &recipes[r], plan.seed + k))
        .collect();
    let mut results = stage_jobs(&jobs, &order, srm, plan.threads)?.into_iter();
    let mut families = Vec::new();
    for recipe in recipes {
        let mut agents = Vec::new();
        let mut details = Vec::new();
        for _ in 0..seeds {
            let (agent, _) = results
                .next()
                .ok_or_else(|| ToolError::Inconsistent("a training did not finish".into()))?;
            details.push(format!(
                "seed {}: {}",
                agent.seed,
                provenance_text(&agent.provenance)
            ));
            agents.push(agent);
        }
        let detail = format!(
            "{}: {} agents of {} episodes ({}); the first: {}",
            recipe.name,
            agents.len(),
            plan.sizes.train.episodes,
            details.join(", "),
            agents.first().map_or("—".into(), |a| plan.show(&a.dir))
        );
        families.push((agents, detail));
    }
    Ok(families)
}

/// `trained`, `resumed after N episodes` or `reused`.
pub(crate) fn provenance_text(p: &Provenance) -> String {
    match p {
        Provenance::Trained => "trained".to_string(),
        Provenance::Resumed(n) => format!("resumed after {n} episodes"),
        Provenance::Reused => "reused".to_string(),
    }
}

/// The run of `recipe` with training seed `seed` in `plan`, and its reward model.
fn agent_spec(
    plan: &Plan,
    srm_dir: &Path,
    recipe: &Recipe,
    seed: u64,
) -> Result<(RunSpec, RewardModel)> {
    let s = &plan.sizes;
    let reward = if recipe.teacher_p {
        RewardModel::teacher()
    } else {
        RewardModel::srm(srm_dir)?
    };
    let spec = RunSpec {
        config: recipe.config(&TrainConfig {
            seed,
            ..s.train.clone()
        }),
        world: plan.world.clone(),
        validation_episodes: s.validation_episodes,
    };
    Ok((spec, reward))
}

/// One agent of `recipe` with training seed `seed`, trained, resumed or reused
/// ([`aerotrack_ppo::run::ensure`]).
pub(crate) fn stage_ppo(
    plan: &Plan,
    srm: &SrmOutcome,
    recipe: &Recipe,
    seed: u64,
) -> Result<(PpoOutcome, String)> {
    let s = &plan.sizes;
    let (spec, reward) = agent_spec(plan, &srm.dir, recipe, seed)?;
    let hash = spec.hash(&reward)?;
    let dir = checkpoint_dir(plan, "ppo", &hash);
    let label = format!("PPO {} seed {seed}", recipe.name);
    let t0 = Instant::now();
    let outcome = crate::train::ensure_with_progress(&spec, reward, &dir, reuse(plan), &label)
        .map_err(|e| e.naming_folder("--checkpoints"))?;
    let validate = s.validation_episodes > 0;
    let log = &outcome.state.train.log;
    let tail = &log[log.len().saturating_sub(100)..];
    let n = tail.len().max(1) as f64;
    let outcome = PpoOutcome {
        recipe: recipe.name,
        seed,
        selected: if validate {
            dir.join(run::BEST_DIR)
        } else {
            dir.clone()
        },
        dir,
        best: outcome.best,
        config: spec.config,
        episodes: outcome.state.train.episodes_done,
        updates: outcome.state.train.updates,
        steps: log.iter().map(|r| u64::from(r.steps)).sum(),
        last_return: tail.iter().map(|r| r.ret).sum::<f64>() / n,
        last_p: tail.iter().map(|r| r.mean_p).sum::<f64>() / n,
        hash,
        provenance: outcome.provenance,
        seconds: t0.elapsed().as_secs_f64(),
    };
    let how = match &outcome.provenance {
        Provenance::Trained => "trained".to_string(),
        Provenance::Resumed(k) => format!("resumed after {k} episodes and trained"),
        Provenance::Reused => "reused".to_string(),
    };
    let detail = format!(
        "{how} {} episodes ({} updates), last 100 episodes: return {:.2}, p̄ {:.3}; selected {}{} → {}",
        outcome.episodes,
        outcome.updates,
        outcome.last_return,
        outcome.last_p,
        plan.show(&outcome.selected),
        outcome
            .best
            .map_or(String::new(), |b| format!(" (episode {})", b.episode)),
        plan.show(&outcome.dir)
    );
    Ok((outcome, detail))
}

type Factory<'a> = Box<ControllerFactory<'a>>;

/// Stage 3: every protocol for every baseline once and for every agent of every family
/// (a recipe's agents over the seeds); each agent's records go first in its [`Runs`], as
/// `ppo`, with the baselines' after them.
pub(crate) fn stage_eval(
    plan: &Plan,
    families: &[&[PpoOutcome]],
) -> Result<(Vec<Vec<Runs>>, String)> {
    let config = plan.sizes.eval.clone();
    let agent = |dir: &Path, name: &str| registry::agent_factory(dir, &plan.world, false, name);
    let mut baselines: Vec<(String, Factory)> = Vec::new();
    for name in BASELINES {
        baselines.push((
            name.to_string(),
            registry::controller_factory(name, &plan.world, false)?,
        ));
    }
    let first = &families[0][0];
    let final_too = first.best.is_some_and(|b| b.episode != first.episodes);
    let per = Protocol::All.episodes(&config);
    let agents_n: usize = families.iter().map(|f| f.len()).sum();
    let total = baselines.len() + agents_n + usize::from(final_too);
    let bar = Progress::new(per * total as u64, "evaluation", "episodes");
    type Records = (Arc<Vec<EpisodeRecord>>, Arc<Vec<EpisodeRecord>>);
    let run = |name: &str, factory: &Factory| -> Result<Records> {
        bar.set_message(name.to_string());
        let st = run_stability(&config, factory.as_ref(), &|| bar.inc(1))?;
        let ro = run_robustness(&config, factory.as_ref(), &|| bar.inc(1))?;
        Ok((Arc::new(st), Arc::new(ro)))
    };
    let mut shared = Vec::new();
    for (name, factory) in &baselines {
        shared.push((name.clone(), run(name, factory)?));
    }
    let mut every = Vec::new();
    for (f, agents) in families.iter().enumerate() {
        let mut all = Vec::new();
        for (k, a) in agents.iter().enumerate() {
            let mut names = vec!["ppo".to_string()];
            let (st, ro) = run("ppo", &agent(&a.selected, "ppo")?)?;
            let (mut stability, mut robustness) = (vec![st], vec![ro]);
            for (name, (st, ro)) in &shared {
                names.push(name.clone());
                stability.push(st.clone());
                robustness.push(ro.clone());
            }
            if f == 0 && k == 0 && final_too {
                let (st, ro) = run("ppo-final", &agent(&a.dir, "ppo-final")?)?;
                names.push("ppo-final".into());
                stability.push(st);
                robustness.push(ro);
            }
            all.push(Runs {
                config: config.clone(),
                names,
                stability,
                robustness,
            });
        }
        every.push(all);
    }
    bar.finish();
    let detail = format!(
        "{} agents ({}); {} ({} episodes per stability scenario, {} robustness runs, {} steps, {} threads)",
        agents_n,
        families
            .iter()
            .map(|f| format!("{} × {}", f.len(), f[0].recipe))
            .collect::<Vec<_>>()
            .join(", "),
        every[0][0].names.join(", "),
        config.stability_episodes,
        config.robustness_runs,
        config.steps,
        plan.threads
    );
    Ok((every, detail))
}

/// A controller that cycles through a fixed list of discrete actions (the simulator
/// timing's: it exercises every axis and zoom direction at no cost of its own).
struct Cycle(Vec<Action>, usize);

impl Controller for Cycle {
    fn name(&self) -> &str {
        "cycle"
    }
    fn reset(&mut self, _seed: u64) {}
    fn act(&mut self, _: &Observation, _: &StepInfo) -> Action {
        self.1 += 1;
        self.0[(self.1 - 1) % self.0.len()]
    }
}

/// Stage 5: a short in-process timing of the simulator: episodes of the world's random
/// scenario (teacher included, one thread) through the episode driver, with a fixed cycle of
/// discrete actions as in `cargo bench -p aerotrack-sim`; each repetition runs whole
/// episodes until `steps` steps are done and reports ns per step.
pub(crate) fn measure_speed(world: &World, steps: u64, reps: usize) -> Result<Speed> {
    let cfg = world.config("random")?;
    let actions: Vec<Action> = (0..400)
        .map(|i| {
            let a = (i * 7 % 5) as i8 - 2;
            Action::Discrete([a, -a / 2, 0, ((i / 40) % 3) as i8 - 1])
        })
        .collect();
    let mut env = Env::new(&cfg);
    let mut cycle = Cycle(actions, 0);
    let per_episode = cfg.get().episode_steps;
    let mut seed = 0;
    let mut sink = 0.0;
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps.max(1) {
        let t0 = Instant::now();
        let mut done = 0u64;
        while done < steps.max(1) {
            let n = per_episode.min(u32::try_from(steps - done).unwrap_or(u32::MAX));
            for frame in env.episode(&mut cycle, seed, n) {
                sink += frame.reward.unwrap_or(0.0);
            }
            done += u64::from(n);
            seed += 1;
        }
        times.push(t0.elapsed().as_secs_f64() * 1e9 / done as f64);
    }
    std::hint::black_box(sink);
    times.sort_by(f64::total_cmp);
    Ok(Speed {
        steps,
        ns_per_step: times,
    })
}

/// The selected agent of the default `cargo xtask reproduce` run (root seed 0) in `world`
/// for the workspace at `root`, when that run has finished: `None` otherwise.
pub fn reproduction_agent(root: &Path, world: &World) -> Option<PathBuf> {
    let plan = Plan::new(&ReproduceArgs::default(), root).ok()?;
    let plan = Plan {
        world: world.clone(),
        ..plan
    };
    let ours = aerotrack_registry::recipes::recipe(aerotrack_registry::recipes::OURS)?;
    let (spec, reward) = agent_spec(&plan, &srm_config(&plan).ok()?.out, &ours, plan.seed).ok()?;
    let dir = checkpoint_dir(&plan, "ppo", &spec.hash(&reward).ok()?);
    let state = aerotrack_ppo::checkpoint::load_state(&dir).ok()?;
    let best = dir.join(run::BEST_DIR);
    (state.train.episodes_done >= spec.config.episodes && aerotrack_ppo::checkpoint::exists(&best))
        .then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_environment_runs_are_dispatched_first_in_seed_order() {
        let args = crate::plan::ReproduceArgs {
            quick: true,
            ..Default::default()
        };
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let plan = Plan::new(&args, &root).unwrap();
        let recipes = [
            registry::recipes::recipe(registry::recipes::OURS).unwrap(),
            registry::recipes::recipe(registry::recipes::PAPER).unwrap(),
        ];
        let jobs: Vec<(usize, u64)> = (0..2).flat_map(|r| (0..3).map(move |k| (r, k))).collect();
        let order = longest_first(&plan, &recipes, &jobs);
        let taken: Vec<(usize, u64)> = order.iter().map(|&j| jobs[j]).collect();
        assert_eq!(taken, vec![(1, 0), (1, 1), (1, 2), (0, 0), (0, 1), (0, 2)]);
    }

    #[test]
    fn speed_is_measured_over_whole_episodes() {
        let s = measure_speed(&World::paper(), 1000, 3).unwrap();
        assert_eq!(s.ns_per_step.len(), 3);
        assert!(s.median() > 0.0);
    }
}
