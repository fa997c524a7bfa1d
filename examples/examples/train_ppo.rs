//! `train_ppo`: trains the paper's memory-enabled actor-critic with its improved PPO
//! (Algorithm 1; `--envs N` for the lock-step batched form), writing checkpoints, the
//! per-episode CSV and the learning curve to `--out`, and the best-validating segment end to
//! `--out/best` (the same code path as `cargo xtask reproduce`: `aerotrack_ppo::run`).
//!
//! `cargo run --release --example train_ppo -- [--config FILE.toml] [--episodes N]
//! [--envs N] [--seed S] [--srm DIR|teacher] [--out DIR] [--resume DIR] [--paper]
//! [--quick-eval N]`

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use aerotrack_examples::{controller_by_name, parse_args, progress_bar, usage_error};
use aerotrack_ppo::run::{self, SrmSource};
use aerotrack_ppo::{PpoController, PpoError, TrainConfig, Trainer, checkpoint};
use aerotrack_sim::{Controller, SimConfig};
use clap::Parser;

#[derive(Parser)]
#[command(about = "Train the PPO tracking agent (paper §3.3, Algorithm 1)")]
struct Args {
    /// A TOML file with any TrainConfig fields (unset fields take the defaults).
    #[arg(long, conflicts_with = "paper")]
    config: Option<PathBuf>,
    /// Start from the paper's Algorithm 1 exactly (`TrainConfig::paper()`: one environment,
    /// lr 1e-4/2e-4, two updates a point, raw inputs) instead of the tuned defaults.
    #[arg(long)]
    paper: bool,
    /// Episodes to train (default 8,000).
    #[arg(long)]
    episodes: Option<u64>,
    /// Environments in lock-step (1 = Algorithm 1 exactly; default 16).
    #[arg(long)]
    envs: Option<usize>,
    /// Root seed.
    #[arg(long)]
    seed: Option<u64>,
    /// The reward's recogniser: a trained SRM checkpoint directory, or `teacher` for the
    /// simulator's teacher p̄ (default: the SRM in OUT/srm, trained first if absent).
    #[arg(long)]
    srm: Option<PathBuf>,
    /// Output directory (checkpoints every `checkpoint_every` episodes; `best/` holds the
    /// segment end whose policy scored best on held-out validation episodes).
    #[arg(long, default_value = "target/aerotrack/ppo")]
    out: PathBuf,
    /// Continue the run in this checkpoint directory (writes back to `--out`).
    #[arg(long)]
    resume: Option<PathBuf>,
    /// After training, a quick evaluation with this many episodes per scenario (0 = none).
    #[arg(long, default_value_t = 0)]
    quick_eval: u64,
}

fn main() -> ExitCode {
    if let Some(code) = aerotrack_examples::single_threaded_candle() {
        return code;
    }
    let args: Args = parse_args();
    let source = match &args.srm {
        Some(d) if d.as_os_str() == "teacher" => SrmSource::Teacher,
        Some(d) => SrmSource::Dir(d.clone()),
        None => SrmSource::TrainIfMissing {
            dir: args.out.join("srm"),
            seed: args.seed.unwrap_or(0),
        },
    };
    let reward = match run::reward_model(&source) {
        Ok(r) => r,
        Err(e) => return usage_error(e),
    };
    let built = match &args.resume {
        Some(dir) => checkpoint::resume(dir, reward).and_then(|mut t| {
            t.config_mut().episodes = args.episodes.unwrap_or(t.config().episodes);
            Ok((t, run::load_best(dir)?))
        }),
        None => {
            let cfg = match &args.config {
                Some(p) => TrainConfig::load(p),
                None if args.paper => Ok(TrainConfig::paper()),
                None => Ok(TrainConfig::default()),
            };
            cfg.and_then(|mut c| {
                c.episodes = args.episodes.unwrap_or(c.episodes);
                c.envs = args.envs.unwrap_or(c.envs);
                c.seed = args.seed.unwrap_or(c.seed);
                Ok((Trainer::new(c, reward)?, None))
            })
        }
    };
    let (mut trainer, prior) = match built {
        Ok(t) => t,
        Err(e) => return usage_error(e),
    };
    let bar = progress_bar(trainer.config().episodes, "training", "episodes");
    bar.set_position(trainer.episodes_done());
    let (start, mut recent) = (Instant::now(), run::Recent::new(100));
    let result = run::train_and_select(
        &mut trainer,
        &args.out,
        run::VALIDATION_EPISODES,
        prior,
        &mut |r| {
            recent.push(r);
            bar.set_message(recent.message());
            bar.inc(1);
        },
    );
    bar.finish();
    let summary = match result {
        Ok(s) => s,
        Err(e @ PpoError::Invalid { .. }) => return usage_error(e),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!(
        "trained {} episodes ({} updates) in {:.1} s; checkpoint {}",
        summary.episodes,
        summary.updates,
        start.elapsed().as_secs_f64(),
        args.out.display()
    );
    if let Some(b) = summary.best {
        println!(
            "best validation score {:.3} at episode {}: {}",
            b.score,
            b.episode,
            args.out.join(run::BEST_DIR).display()
        );
    }
    if args.quick_eval > 0 {
        let world = SimConfig::default();
        let mut controllers: Vec<(String, Box<dyn Controller>)> = vec![(
            "ppo".into(),
            Box::new(PpoController::from_trainer(&trainer)),
        )];
        for name in ["pid", "ground-truth"] {
            if let Ok(c) = controller_by_name(name, &world) {
                controllers.push((name.into(), c));
            }
        }
        match run::quick_eval_lines(&mut controllers, args.quick_eval) {
            Ok(lines) => lines.iter().for_each(|l| println!("{l}")),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
