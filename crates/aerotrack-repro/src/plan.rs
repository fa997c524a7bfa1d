//! What a reproduction runs, at which size, into which folders: the options of `cargo xtask
//! reproduce` ([`ReproduceArgs`]), checked once into a [`Plan`] (sizes, seeds, world,
//! output and checkpoint folders). The lowest layer of the crate: it looks at nothing above
//! it.

use std::path::{Component, Path, PathBuf};

use aerotrack_eval::EvalConfig;
use aerotrack_ppo::TrainConfig;
use aerotrack_ppo::run::{self};
use aerotrack_registry as registry;
use aerotrack_registry::error::{Result, ToolError};
use aerotrack_registry::recipes::Recipe;
use aerotrack_sim::World;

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
    /// 95 % bootstrap interval (the seeds resampled); the verdicts use the aggregate.
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// Checkpoint reuse and the evaluation's threads.
    #[command(flatten)]
    pub run: aerotrack_cli::options::RunOptions,
}

/// Agents trained by default per recipe (five seeds of `ours` and of `paper`; the whole run
/// stays ≤ 30 minutes on two cores, its cost recorded in `docs/results/RUN.md`).
pub const DEFAULT_SEEDS: u32 = 5;
/// Agents trained with `--quick` (two, so that the aggregation runs).
pub const QUICK_SEEDS: u32 = 2;

/// Robustness runs per agent on each cut held out of training (the study's confirmation and
/// the ablations, `recovery::HELD_OUT_CUTS`): 20 times the paper's 50, since a run out of
/// view when the signal returns is rare for a recovering agent (1 in 600 to 1 in 1,250 on
/// [250, 310)) and the target on those runs' pooled Ro cannot be measured on a handful of
/// them. `--quick` runs twice its own protocol's 10.
pub const HELD_OUT_RUNS: u32 = 1_000;
/// The baselines evaluated beside the agents, in the pages' order after `ppo`.
pub const BASELINES: [&str; 9] = [
    "pid",
    "ground-truth",
    "pid-reset",
    "pid-corner",
    "quantized-truth",
    "predictive",
    "ground-truth-hold",
    "pid-discrete",
    "pid-zoom",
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
    /// Its one-word name in the provenance records: `default`, `quick` or `trial`.
    pub fn key(self) -> &'static str {
        match self {
            Kind::Full => "default",
            Kind::Quick => "quick",
            Kind::Trial => "trial",
        }
    }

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
    /// Robustness runs per agent on each cut held out of training ([`HELD_OUT_RUNS`]).
    pub held_out_runs: u32,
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
        if let Some(n) = episodes {
            train.episodes = n;
        }
        if !full {
            // chosen: a few hundred episodes (or `--episodes N`) with three segment ends,
            // so that checkpoint selection runs; the rest of the config is the default
            train.episodes = episodes.unwrap_or(300);
            train.checkpoint_every = train.episodes.div_ceil(3).max(1);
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
                held_out_runs: HELD_OUT_RUNS,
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
                held_out_runs: 20,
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

pub(crate) fn recipe_or_err(name: &str) -> Result<Recipe> {
    aerotrack_registry::recipes::recipe(name)
        .ok_or_else(|| ToolError::Inconsistent(format!("no recipe named {name}")))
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
}
