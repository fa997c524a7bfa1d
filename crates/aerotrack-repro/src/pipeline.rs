//! The reproduction pipeline: what to run at which size, and the stages — the SRM, the PPO
//! agent, the evaluation of every controller, the statistics, the simulator's speed, and
//! the files.

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use aerotrack_eval::{
    ControllerFactory, EpisodeRecord, EvalConfig, Protocol, run_robustness, run_stability,
};
use aerotrack_files::{Reuse, fnv_hex};
use aerotrack_ppo::run::{self, BestRecord, RunSpec};
use aerotrack_ppo::{RewardModel, TrainConfig};
use aerotrack_recognition::PipelineConfig;
use aerotrack_registry::CODE_HASH;
use aerotrack_sim::{Action, Controller, Env, Observation, StepInfo, World};

use crate::claims::Analysis;
use crate::targets::{SeedTargets, seed_targets};
use aerotrack_cli::progress::Progress;
use aerotrack_registry as registry;
use aerotrack_registry::error::{Result, ToolError, io};
use aerotrack_registry::recipes::Recipe;

/// The options of `cargo xtask reproduce` (and of any front end of [`reproduce`]).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ReproduceArgs {
    /// The same pipeline at small sizes (300 training episodes, 4 episodes per scenario,
    /// 10 robustness runs; about a minute). Writes under target/, never docs/results.
    #[arg(long)]
    pub quick: bool,
    /// Regenerate into target/ and fail with a diff when a file in the output directory
    /// (default docs/results) would change. RUN.md is not compared.
    #[arg(long)]
    pub check: bool,
    /// PPO training episodes instead of the default (8,000; --quick: 300), for trial runs;
    /// writes under target/ unless --out is given.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// The world file (the simulator's fields and the scenarios, as configs/world.toml;
    /// default: the paper's world). Another world writes under target/ unless --out is
    /// given.
    #[arg(long, value_name = "FILE.toml")]
    pub world: Option<PathBuf>,
    /// Output directory (default docs/results; target/aerotrack/quick with --quick,
    /// target/aerotrack/trial with --episodes or --world).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Root seed of the SRM, the agent and the evaluation episodes.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Agents trained, with the training seeds seed, seed + 1, …, seed + N − 1 (default 5;
    /// --quick: 2). Every PPO figure is given per seed and as the interquartile mean with a
    /// 95 % stratified-bootstrap interval; the verdicts use the aggregate.
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// Checkpoint reuse and the evaluation's threads.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// Agents trained by default (issue: five seeds; the whole run stays ≤ 15 minutes on two
/// cores, `docs/results/RUN.md`).
pub const DEFAULT_SEEDS: u32 = 5;
/// Agents trained with `--quick` (two, so that the aggregation runs).
pub const QUICK_SEEDS: u32 = 2;
/// Bootstrap replicates of the seed aggregates' intervals.
pub const BOOTSTRAP_REPS: usize = 2000;
/// The baselines evaluated beside the agents, in the pages' order after `ppo`.
pub const BASELINES: [&str; 7] = [
    "pid",
    "ground-truth",
    "pid-reset",
    "pid-corner",
    "quantized-truth",
    "predictive",
    "ground-truth-hold",
];

/// Which settings a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The default settings: the committed `docs/results/`.
    Full,
    /// `--quick`: small sizes, for CI.
    Quick,
    /// `--episodes N`, `--world FILE` or `--seeds N` (N ≠ 5) without `--quick`: the full
    /// sizes with another training length, world or number of agents.
    Trial,
}

impl Kind {
    /// How the pages name it.
    pub fn describe(self) -> &'static str {
        match self {
            Kind::Full => "the default settings",
            Kind::Quick => "`--quick`, small sizes",
            Kind::Trial => {
                "`--episodes`, `--world` or `--seeds`, another training length, world or number of agents"
            }
        }
    }
}

/// Every size of a run.
#[derive(Clone, Debug)]
pub struct Sizes {
    /// SRM samples (the paper: 24,000).
    pub srm_samples: usize,
    /// SRM epochs (the paper: 30).
    pub srm_epochs: usize,
    /// The agent's training config.
    pub train: TrainConfig,
    /// Validation episodes per scenario at each segment end (checkpoint selection).
    pub validation_episodes: u32,
    /// The protocols' sizes and seed (threads set from the plan).
    pub eval: EvalConfig,
    /// Agents trained (training seeds root, root + 1, …).
    pub seeds: u32,
    /// Simulator steps per timing repetition.
    pub speed_steps: u64,
    /// Timing repetitions.
    pub speed_reps: usize,
}

impl Sizes {
    fn new(kind: Kind, seed: u64, episodes: Option<u64>, world: &World) -> Self {
        let full = kind == Kind::Full || kind == Kind::Trial;
        let mut train = TrainConfig {
            seed,
            ..TrainConfig::default()
        };
        if !full {
            // chosen: a few hundred episodes with three segment ends, so that checkpoint
            // selection runs; the rest of the config is the default
            train.episodes = 300;
            train.checkpoint_every = 100;
        }
        if let Some(n) = episodes {
            train.episodes = n;
        }
        let eval = EvalConfig {
            world: world.clone(),
            root_seed: seed,
            ..EvalConfig::paper()
        };
        if full {
            Self {
                srm_samples: 24_000,
                srm_epochs: 30,
                train,
                validation_episodes: run::VALIDATION_EPISODES,
                eval,
                seeds: DEFAULT_SEEDS,
                speed_steps: 200_000,
                speed_reps: 7,
            }
        } else {
            Self {
                srm_samples: 4_800,
                srm_epochs: 10,
                train,
                validation_episodes: 2,
                seeds: QUICK_SEEDS,
                eval: EvalConfig {
                    stability_episodes: 4,
                    robustness_runs: 10,
                    ..eval
                },
                speed_steps: 20_000,
                speed_reps: 3,
            }
        }
    }
}

/// A checked command line.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The workspace root.
    pub root: PathBuf,
    /// The settings.
    pub kind: Kind,
    /// The results directory (written, or compared against with `--check`).
    pub out: PathBuf,
    /// Where this run writes its files (`out`, or a directory under target/ with `--check`).
    pub write_dir: PathBuf,
    /// `--check`.
    pub check: bool,
    /// `--fresh`.
    pub fresh: bool,
    /// Checkpoint directory.
    pub checkpoints: PathBuf,
    /// Root seed.
    pub seed: u64,
    /// The world every stage runs in.
    pub world: World,
    /// Evaluation threads.
    pub threads: usize,
    /// Every size.
    pub sizes: Sizes,
    /// Whether the README's results block is written (or checked): only for the default
    /// run into `docs/results`.
    pub readme: bool,
}

/// `path` made absolute against the current directory, with `.` and `..` removed.
pub(crate) fn absolute(path: &Path) -> PathBuf {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

impl Plan {
    /// Checks the options for the workspace at `root` (where `docs/results`, the README
    /// and `target/` are); the error ([`ToolError::Usage`]) is one line naming the option
    /// and what it expects.
    pub fn new(args: &ReproduceArgs, root: &Path) -> Result<Self> {
        let usage = |m: String| ToolError::Usage(m);
        let root = absolute(root);
        let world = match &args.world {
            None => World::paper(),
            Some(p) => registry::world(Some(p), "default")?,
        };
        let other_seeds = args.seeds.is_some_and(|n| n != DEFAULT_SEEDS);
        let kind = match (
            args.quick,
            args.episodes.is_some() || !world.is_paper() || other_seeds,
        ) {
            (true, _) => Kind::Quick,
            (false, true) => Kind::Trial,
            (false, false) => Kind::Full,
        };
        if args.episodes == Some(0) {
            return Err(usage("--episodes must be at least 1, got 0".into()));
        }
        let threads = match args.run.threads {
            Some(t) if !(1..=1024).contains(&t) => {
                return Err(usage(format!("--threads must be in [1, 1024], got {t}")));
            }
            Some(t) => t,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let checkpoints = args
            .run
            .checkpoints
            .as_deref()
            .map_or_else(|| root.join("target/aerotrack"), absolute);
        let committed = root.join("docs/results");
        let out = match (&args.out, kind) {
            (Some(p), _) => absolute(p),
            (None, Kind::Full) => committed.clone(),
            (None, Kind::Quick) => root.join("target/aerotrack/quick"),
            (None, Kind::Trial) => root.join("target/aerotrack/trial"),
        };
        if kind != Kind::Full && out == committed {
            return Err(usage(format!(
                "--out {} holds the committed results, which only the default run writes; \
                 with --quick, --episodes or --world pass another --out",
                out.display()
            )));
        }
        if out.is_file() {
            return Err(usage(format!(
                "--out {} is a file, expected a directory",
                out.display()
            )));
        }
        if checkpoints.is_file() {
            return Err(usage(format!(
                "--checkpoints {} is a file, expected a directory",
                checkpoints.display()
            )));
        }
        let mut sizes = Sizes::new(kind, args.seed, args.episodes, &world);
        match args.seeds {
            Some(n) if !(1..=64).contains(&n) => {
                return Err(usage(format!("--seeds must be in [1, 64], got {n}")));
            }
            Some(n) => sizes.seeds = n,
            None => {}
        }

        sizes
            .train
            .validate()
            .map_err(|e| usage(format!("training config: {e}")))?;
        let mut eval = sizes.eval.clone();
        eval.threads = Some(threads);
        eval.validate()
            .map_err(|e| usage(format!("evaluation: {e}")))?;
        let write_dir = if args.check {
            checkpoints.join("check")
        } else {
            out.clone()
        };
        Ok(Self {
            readme: kind == Kind::Full && out == committed,
            root,
            kind,
            out,
            write_dir,
            check: args.check,
            fresh: args.run.fresh,
            checkpoints,
            seed: args.seed,
            world,
            threads,
            sizes: Sizes { eval, ..sizes },
        })
    }

    /// A path for the pages: relative to the workspace root when inside it.
    pub fn show(&self, path: &Path) -> String {
        path.strip_prefix(&self.root)
            .unwrap_or(path)
            .display()
            .to_string()
    }
}

/// One line per stage, with its time.
struct Stages {
    total: usize,
    done: Vec<StageTime>,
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
    fn run<T>(&mut self, name: &str, f: impl FnOnce() -> Result<(T, String)>) -> Result<T> {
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

pub use aerotrack_ppo::run::Provenance;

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

/// Everything a run produced, for the pages.
pub struct Outcome<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// The SRM.
    pub srm: SrmOutcome,
    /// Every seed's agent, the first one first (its training is what the pages describe in
    /// full: [`Outcome::ppo`]).
    pub agents: Vec<PpoOutcome>,
    /// Every seed's records beside the baselines', the first seed's first
    /// ([`Outcome::runs`]).
    pub seed_runs: Vec<Runs>,
    /// The statistics over the seeds: every PPO figure the interquartile mean of the
    /// seeds' ([`Analysis::aggregate`]); the verdicts are judged on these.
    pub analysis: Analysis,
    /// Every seed's statistics and verdicts.
    pub per_seed: Vec<Analysis>,
    /// Every seed's targets ([`crate::targets`]).
    pub targets: Vec<SeedTargets>,
    /// The paper's training over the same seeds, evaluated on the same episodes, beside
    /// ours (whose agents are `agents`).
    pub paper: Family,
    /// The simulator's speed.
    pub speed: Speed,
}

/// One recipe's agents over the seeds, their records beside the baselines' (each agent
/// as `ppo`), and their statistics.
pub struct Family {
    /// The recipe's name.
    pub recipe: &'static str,
    /// Its agents, one per training seed.
    pub agents: Vec<PpoOutcome>,
    /// Per seed, the agent's records beside the baselines'.
    pub seed_runs: Vec<Runs>,
    /// Per seed, the statistics and verdicts.
    pub per_seed: Vec<Analysis>,
    /// The interquartile means over the seeds, with the verdicts judged on them.
    pub analysis: Analysis,
    /// Per seed, the agent's targets ([`crate::targets`]).
    pub targets: Vec<SeedTargets>,
}

impl Family {
    /// The statistics of `seed_runs`, per seed and aggregated.
    pub(crate) fn new(
        recipe: &'static str,
        agents: Vec<PpoOutcome>,
        seed_runs: Vec<Runs>,
    ) -> Result<Self> {
        let per_seed = seed_runs
            .iter()
            .map(Analysis::new)
            .collect::<Result<Vec<_>>>()?;
        let analysis = Analysis::aggregate(&per_seed)?;
        let targets = seed_runs
            .iter()
            .zip(&per_seed)
            .map(|(r, a)| seed_targets(r, a))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            recipe,
            agents,
            seed_runs,
            per_seed,
            analysis,
            targets,
        })
    }
}

impl Outcome<'_> {
    /// The first seed's agent.
    pub fn ppo(&self) -> &PpoOutcome {
        &self.agents[0]
    }

    /// The first seed's records beside the baselines' (the figures and CSV files).
    pub fn runs(&self) -> &Runs {
        &self.seed_runs[0]
    }
}

/// A checkpoint directory's name: `kind-` and the hash of the run's identity and the code.
fn checkpoint_dir(plan: &Plan, kind: &str, identity: &str) -> PathBuf {
    let h = fnv_hex(format!("{identity}\ncode {CODE_HASH}").as_bytes());
    plan.checkpoints.join(format!("{kind}-{h}"))
}

fn remove_dir(dir: &Path) -> Result<()> {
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

/// Stage 2 for several recipes: every (recipe, seed) run of `recipes`, trained side by side
/// on up to `plan.threads` workers (each run's weights do not depend on what runs beside
/// it: its arithmetic is its own and single-threaded per network), returned per recipe in
/// seed order with a detail line each.
pub(crate) fn stage_families(
    plan: &Plan,
    srm: &SrmOutcome,
    recipes: &[Recipe],
) -> Result<Vec<(Vec<PpoOutcome>, String)>> {
    let seeds = plan.sizes.seeds as usize;
    let jobs: Vec<(usize, u64)> = (0..recipes.len())
        .flat_map(|r| (0..seeds).map(move |k| (r, k as u64)))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    type Slot = Option<Result<(PpoOutcome, String)>>;
    let done: std::sync::Mutex<Vec<Slot>> =
        std::sync::Mutex::new((0..jobs.len()).map(|_| None).collect());
    let workers = plan.threads.clamp(1, jobs.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let j = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(&(r, k)) = jobs.get(j) else { break };
                    let out = stage_ppo(plan, srm, &recipes[r], plan.seed + k);
                    if let Ok((agent, detail)) = &out {
                        aerotrack_cli::cli::say(format_args!(
                            "  {} seed {}: {detail}",
                            recipes[r].name, agent.seed
                        ));
                    }
                    if let Ok(mut d) = done.lock() {
                        d[j] = Some(out);
                    }
                }
            });
        }
    });
    let done = done
        .into_inner()
        .map_err(|_| ToolError::Inconsistent("a training worker panicked".into()))?;
    let mut results = done.into_iter();
    let mut families = Vec::new();
    for recipe in recipes {
        let mut agents = Vec::new();
        let mut details = Vec::new();
        for _ in 0..seeds {
            let (agent, _) = results
                .next()
                .flatten()
                .ok_or_else(|| ToolError::Inconsistent("a training did not finish".into()))??;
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
fn stage_ppo(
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
fn measure_speed(world: &World, steps: u64, reps: usize) -> Result<Speed> {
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

/// `base` moved into `world` (a trial of the same sizes there).
pub(crate) fn plan_in_world(base: &Plan, world: World) -> Plan {
    let mut p = base.clone();
    if !world.is_paper() && p.kind == Kind::Full {
        p.kind = Kind::Trial;
    }
    p.sizes.eval.world = world.clone();
    p.world = world;
    p.readme = false;
    p
}

/// The SRM and one agent of `recipe` (training seed `plan.seed`) of `plan`'s world,
/// trained or reused, every protocol for it and every baseline, and the analysis; with the
/// agent's selected checkpoint. The claims map's per-world step (with the paper's
/// training).
pub(crate) fn train_and_analyse(
    plan: &Plan,
    recipe: &str,
) -> Result<(Analysis, PathBuf, Provenance)> {
    let recipe = recipe_or_err(recipe)?;
    let (srm, _) = stage_srm(plan)?;
    let (agent, detail) = stage_ppo(plan, &srm, &recipe, plan.seed)?;
    aerotrack_cli::cli::say(format_args!("  {detail}"));
    let (mut runs, _) = stage_eval(plan, &[std::slice::from_ref(&agent)])?;
    let runs = runs
        .pop()
        .and_then(|mut r| r.pop())
        .ok_or_else(|| ToolError::Inconsistent("the evaluation returned no records".into()))?;
    Ok((Analysis::new(&runs)?, agent.selected, agent.provenance))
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

/// The results directory of a tool beside the reproduction (the sweep, the ablations):
/// `out` when given, else `target/aerotrack/{quick_dir}` for a small run (`committed` false)
/// or `docs/results`; a small run may not write `docs/results`, which holds the committed
/// `what`, and a file is not a directory.
pub(crate) fn tool_out_dir(
    root: &Path,
    out: Option<&Path>,
    committed: bool,
    quick_dir: &str,
    what: &str,
) -> Result<PathBuf> {
    let results = root.join("docs/results");
    let dir = match (out, committed) {
        (Some(p), _) => absolute(p),
        (None, false) => root.join("target/aerotrack").join(quick_dir),
        (None, true) => results.clone(),
    };
    if !committed && dir == results {
        return Err(ToolError::Usage(format!(
            "--out docs/results holds the committed {what}, which only the default run writes"
        )));
    }
    if dir.is_file() {
        return Err(ToolError::Usage(format!(
            "--out {} is a file, expected a directory",
            dir.display()
        )));
    }
    Ok(dir)
}

fn recipe_or_err(name: &str) -> Result<Recipe> {
    aerotrack_registry::recipes::recipe(name)
        .ok_or_else(|| ToolError::Inconsistent(format!("no recipe named {name}")))
}

/// Runs the plan. `Ok(false)`: `--check` found differences.
pub fn reproduce(plan: &Plan) -> Result<bool> {
    let start = Instant::now();
    // before any work: both output folders must be writable (exit 2 naming the option),
    // and the results folder is locked and staged (replaced as a whole at the end)
    aerotrack_cli::cli::writable_dir(&plan.checkpoints, "--checkpoints")?;
    if plan.check {
        remove_dir(&plan.write_dir)?;
    }
    aerotrack_cli::cli::writable_dir(&plan.write_dir, "--out")?;
    let folder = crate::folder::begin(&plan.write_dir, "--out", crate::folder::Tool::Reproduce)?;
    aerotrack_cli::cli::say(format_args!(
        "cargo xtask reproduce: {} (seed {}, {} evaluation threads) → {}",
        plan.kind.describe(),
        plan.seed,
        plan.threads,
        plan.show(&plan.write_dir)
    ));
    let mut stages = Stages {
        total: 6,
        done: Vec::new(),
    };
    let srm = stages.run("state recognition model", || stage_srm(plan))?;
    let ours = recipe_or_err(aerotrack_registry::recipes::OURS)?;
    let paper = recipe_or_err(aerotrack_registry::recipes::PAPER)?;
    let (agents, paper_agents) = stages.run("PPO agents", || {
        let mut f = stage_families(plan, &srm, &[ours, paper])?;
        let (b, db) = f.pop().unwrap_or_default();
        let (a, da) = f.pop().unwrap_or_default();
        Ok(((a, b), format!("{da}; {db}")))
    })?;
    let mut families = stages.run("evaluation", || stage_eval(plan, &[&agents, &paper_agents]))?;
    let paper_runs = families.pop().unwrap_or_default();
    let seed_runs = families.pop().unwrap_or_default();
    let (ours, paper) = stages.run("statistics", || {
        let ours = Family::new(ours.name, agents, seed_runs)?;
        let paper = Family::new(paper.name, paper_agents, paper_runs)?;
        let a = &ours.analysis;
        let detail = format!(
            "{} seeds of ours and of the paper's training; per seed {} comparisons, Scott-Knott ESD for {} controllers, {} claims",
            ours.per_seed.len(),
            a.comparisons.len(),
            a.ranks.len(),
            a.claims.len()
        );
        Ok(((ours, paper), detail))
    })?;
    let Family {
        agents,
        seed_runs,
        per_seed,
        analysis,
        targets,
        ..
    } = ours;
    let speed = stages.run("simulator speed", || {
        let s = measure_speed(&plan.world, plan.sizes.speed_steps, plan.sizes.speed_reps)?;
        let detail = format!(
            "median {:.0} ns a step ({} × {} steps of whole episodes, in-process; `cargo bench -p aerotrack-sim` for criterion)",
            s.median(),
            s.ns_per_step.len(),
            s.steps
        );
        Ok((s, detail))
    })?;
    let outcome = Outcome {
        plan,
        srm,
        agents,
        seed_runs,
        analysis,
        per_seed,
        targets,
        paper,
        speed,
    };
    let files = stages.run("writing results", || {
        let files = crate::report::write_results(&outcome, folder.path())?;
        let detail = format!("{} files → {}", files.len(), plan.show(&plan.write_dir));
        Ok((files, detail))
    })?;
    let total = start.elapsed().as_secs_f64();
    crate::report::write_run_page(&outcome, &stages.done, total, folder.path())?;
    crate::folder::commit(folder, &plan.write_dir)?;
    let readme = plan.readme.then(|| crate::report::readme_block(&outcome));
    if plan.check {
        let ok = crate::check::run(plan, &files, readme.as_deref())?;
        aerotrack_cli::cli::say(format_args!("total {total:.1} s"));
        return Ok(ok);
    }
    if let Some(block) = readme {
        crate::report::update_readme(&plan.root.join("README.md"), &block)?;
        aerotrack_cli::cli::say(format_args!("updated the results block of README.md"));
    }
    aerotrack_cli::cli::say(format_args!("total {total:.1} s"));
    if plan.kind != Kind::Full {
        aerotrack_cli::cli::say(format_args!(
            "note: {} — not the committed results",
            plan.kind.describe()
        ));
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    /// The code fingerprint was taken over this checkout's training sources: as many files
    /// as are there now (every `src` file and `Cargo.toml` of the training crates).
    fn plan(extra: &[&str]) -> Result<Plan> {
        use clap::Parser;
        #[derive(Parser)]
        struct A {
            #[command(flatten)]
            r: ReproduceArgs,
        }
        let mut v = vec!["reproduce"];
        v.extend_from_slice(extra);
        Plan::new(&A::try_parse_from(v).expect("parses").r, &root())
    }

    #[test]
    fn quick_never_writes_the_committed_results() {
        let p = plan(&["--quick"]).unwrap();
        assert_eq!(p.kind, Kind::Quick);
        assert!(p.out.starts_with(p.root.join("target")));
        assert!(!p.readme);
        let committed = p.root.join("docs/results");
        let e = plan(&["--quick", "--out", committed.to_str().unwrap()]).unwrap_err();
        assert!(e.is_usage() && e.to_string().starts_with("--out"), "{e}");
        let full = plan(&[]).unwrap();
        assert_eq!(full.out, committed);
        assert!(full.readme);
        assert_eq!(full.sizes.train, TrainConfig::default());
        assert!(full.world.is_paper());
    }

    #[test]
    fn another_world_is_a_trial_and_a_bad_world_file_names_the_option() {
        let world = root().join("target/aerotrack-repro-test-world.toml");
        std::fs::create_dir_all(world.parent().unwrap()).unwrap();
        std::fs::write(&world, "[camera]\nk = 10.0\n").unwrap();
        let p = plan(&["--world", world.to_str().unwrap()]).unwrap();
        assert_eq!(p.kind, Kind::Trial);
        assert!(!p.readme && !p.world.is_paper());
        assert_eq!(p.sizes.eval.world, p.world);
        std::fs::write(&world, "[camera]\nk = -1.0\n").unwrap();
        let e = plan(&["--world", world.to_str().unwrap()]).unwrap_err();
        let text = e.to_string();
        assert!(e.is_usage() && text.starts_with("--world: "), "{e}");
        assert!(
            text.contains("k must be in (0, 1000], got -1 in `camera`"),
            "{e}"
        );
        let _ = std::fs::remove_file(&world);
    }

    #[test]
    fn check_regenerates_under_the_checkpoints_dir() {
        let p = plan(&["--check"]).unwrap();
        assert_eq!(p.write_dir, p.checkpoints.join("check"));
        assert_eq!(p.out, p.root.join("docs/results"));
    }

    #[test]
    fn bad_values_name_the_option() {
        let e = plan(&["--threads", "0"]).unwrap_err().to_string();
        assert!(e.starts_with("--threads"), "{e}");
        let e = plan(&["--episodes", "0"]).unwrap_err().to_string();
        assert!(e.starts_with("--episodes"), "{e}");
    }

    #[test]
    fn speed_is_measured_over_whole_episodes() {
        let s = measure_speed(&World::paper(), 1000, 3).unwrap();
        assert_eq!(s.ns_per_step.len(), 3);
        assert!(s.median() > 0.0);
    }
}
