//! Training the agent from a command line or a binding: the options of `train_ppo`
//! ([`TrainArgs`]) and [`train_agent`], which composes the SRM's and the agent's one owners
//! of "train, resume or reuse" ([`aerotrack_recognition::pipeline::ensure`],
//! [`aerotrack_ppo::run::ensure`]) with the world and recogniser by name.

use std::path::PathBuf;

use aerotrack_files::Reuse;
use aerotrack_ppo::run::{self, BestRecord, Provenance, RunSpec};
use aerotrack_ppo::{PpoController, TrainConfig};

use aerotrack_cli::progress::Progress;
use aerotrack_registry::CODE_HASH;
use aerotrack_registry::error::Result;
use aerotrack_registry::{self as registry, RECOGNIZERS};

/// The options of a training run (`train_ppo`).
#[derive(clap::Args, Clone, Debug)]
pub struct TrainArgs {
    /// A TOML file with any TrainConfig fields (unset fields take the defaults).
    #[arg(long, conflicts_with = "paper")]
    pub config: Option<PathBuf>,
    /// Start from the paper's Algorithm 1 exactly (`TrainConfig::paper()`).
    #[arg(long)]
    pub paper: bool,
    /// Episodes to train (default 8,000).
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Environments in lock-step (1 = Algorithm 1 exactly; default 16).
    #[arg(long)]
    pub envs: Option<usize>,
    /// Root seed of the run (and of the SRM trained for it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The world file (as configs/world.toml; default: the paper's world).
    #[arg(long, value_name = "FILE.toml")]
    pub world: Option<PathBuf>,
    /// The reward's recogniser by name (see [`RECOGNIZERS`]).
    #[arg(long, help = format!("The reward's recognizer: {RECOGNIZERS} (default: the SRM in OUT/srm, trained there first with the paper's settings)"))]
    pub recognizer: Option<String>,
    /// Output directory (checkpoints every `checkpoint_every` episodes; `best/` holds the
    /// segment end whose policy scored best on held-out validation episodes).
    #[arg(long, default_value = "target/aerotrack/ppo")]
    pub out: PathBuf,
    /// Train from the start even when --out holds this run, and replace another one.
    #[arg(long)]
    pub fresh: bool,
    /// After training, a quick evaluation with this many episodes per scenario (0 = none).
    #[arg(long, default_value_t = 0)]
    pub quick_eval: u32,
    /// Use an SRM trained in another world.
    #[arg(long)]
    pub allow_other_world: bool,
}

/// [`aerotrack_ppo::run::ensure`] with this build's code fingerprint and a progress
/// report under `label` (the episodes, the mean return and p̄ of the last 100).
///
/// # Errors
/// As [`aerotrack_ppo::run::ensure`].
pub fn ensure_with_progress(
    spec: &RunSpec,
    reward: aerotrack_ppo::RewardModel,
    dir: &std::path::Path,
    reuse: Reuse,
    label: &str,
) -> Result<run::RunOutcome> {
    let bar = Progress::new(spec.config.episodes, label, "episodes");
    let mut recent = run::Recent::new(100);
    let outcome = run::ensure(
        spec,
        reward,
        dir,
        CODE_HASH,
        reuse,
        &mut |done| bar.set_position(done),
        &mut |r| {
            recent.push(r);
            bar.set_message(recent.message());
            bar.inc(1);
        },
    );
    bar.finish();
    Ok(outcome?)
}

/// What [`train_agent`] did.
#[derive(Clone, Debug)]
pub struct TrainSummary {
    /// Trained, resumed or reused.
    pub provenance: Provenance,
    /// Episodes done.
    pub episodes: u64,
    /// Minibatch updates done.
    pub updates: u64,
    /// Wall time of this call (s).
    pub seconds: f64,
    /// The run's directory.
    pub out: PathBuf,
    /// The best-validating segment end.
    pub best: Option<BestRecord>,
    /// The quick evaluation's lines (empty without `--quick-eval`).
    pub quick_eval: Vec<String>,
}

impl std::fmt::Display for TrainSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let how = match self.provenance {
            Provenance::Trained => "trained".to_string(),
            Provenance::Resumed(k) => format!("resumed after {k} episodes, trained"),
            Provenance::Reused => "reused (the same run was finished already)".to_string(),
        };
        writeln!(
            f,
            "{how}: {} episodes ({} updates) in {:.1} s; checkpoint {}",
            self.episodes,
            self.updates,
            self.seconds,
            self.out.display()
        )?;
        if let Some(b) = self.best {
            let best = self.out.join(run::BEST_DIR);
            writeln!(
                f,
                "best validation score {:.3} at episode {}: {}",
                b.score,
                b.episode,
                best.display()
            )?;
        }
        for line in &self.quick_eval {
            writeln!(f, "{line}")?;
        }
        Ok(())
    }
}

/// Trains (or resumes, or reuses) the agent `args` describe, with a progress report.
///
/// # Errors
/// Bad options or files ([`crate::ToolError::is_usage`]), an output directory holding
/// another run, or a failure of the training.
pub fn train_agent(args: &TrainArgs) -> Result<TrainSummary> {
    let a = args;
    aerotrack_cli::cli::writable_dir(&a.out, "--out")?;
    let world = registry::world(a.world.as_deref(), "default")?;
    let mut config = match (&a.config, a.paper) {
        (Some(p), _) => {
            TrainConfig::load(p).map_err(|e| crate::ToolError::Usage(format!("--config: {e}")))?
        }
        (None, true) => TrainConfig::paper(),
        (None, false) => TrainConfig::default(),
    };
    config.episodes = a.episodes.unwrap_or(config.episodes);
    config.envs = a.envs.unwrap_or(config.envs);
    config.seed = a.seed;
    let reuse = if a.fresh {
        Reuse::Fresh
    } else {
        Reuse::Matching
    };
    let reward = match &a.recognizer {
        Some(name) => registry::recognizer(name, &world, a.allow_other_world)?,
        None => registry::ensure_srm(&a.out.join("srm"), a.seed, &world, reuse)
            .map_err(|e| e.naming_folder("--out"))?,
    };
    let spec = RunSpec {
        config,
        world,
        validation_episodes: run::VALIDATION_EPISODES,
    };
    let start = std::time::Instant::now();
    let outcome = ensure_with_progress(&spec, reward, &a.out, reuse, "training")
        .map_err(|e| e.naming_folder("--out"))?;
    let mut summary = TrainSummary {
        provenance: outcome.provenance,
        episodes: outcome.state.train.episodes_done,
        updates: outcome.state.train.updates,
        seconds: start.elapsed().as_secs_f64(),
        out: a.out.clone(),
        best: outcome.best,
        quick_eval: Vec::new(),
    };
    if a.quick_eval > 0 {
        let agent = PpoController::load(&a.out)?;
        let mut controllers = vec![(
            "ppo".to_string(),
            Box::new(move |c: &aerotrack_sim::SimConfig| {
                Ok(Box::new(agent.for_world(c)) as Box<dyn aerotrack_sim::Controller>)
            }) as Box<aerotrack_eval::ControllerFactory>,
        )];
        for name in ["pid", "ground-truth"] {
            controllers.push((
                name.into(),
                registry::controller_factory(name, &spec.world, false)?,
            ));
        }
        let threads = spec.config.threads;
        summary.quick_eval =
            run::quick_eval_lines(&spec.world, &controllers, a.quick_eval, threads)?;
    }
    Ok(summary)
}
