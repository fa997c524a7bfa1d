//! A whole training run, as `train_ppo` and `cargo xtask reproduce` do it: the reward's
//! recogniser, training with a checkpoint at each segment end, the choice of the segment
//! end whose policy validates best (held-out seeds) kept in `OUT/best`, reuse or resumption
//! of an earlier run of the same config, and the quick evaluation table.
//!
//! Both front ends call these functions, so the checkpoint that `train_ppo` writes is the
//! one `cargo xtask reproduce` evaluates.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use aerotrack_sim::{Controller, ROBUSTNESS_SCENARIO, STABILITY_SCENARIOS};
use serde::{Deserialize, Serialize};

use crate::checkpoint::{self, CheckpointState, fnv_hex, write_atomic};
use crate::config::TrainConfig;
use crate::error::{PpoError, Result, io};
use crate::quick_eval::{quick_eval, validation_score};
use crate::train::{EpisodeRecord, RewardModel, Trainer};

/// The sub-directory of a run's output that holds the best-validating checkpoint.
pub const BEST_DIR: &str = "best";

/// The file in a run's output that records the best validation score so far (so that a
/// resumed run selects as an uninterrupted one would).
pub const BEST_FILE: &str = "best.json";

/// A checkpoint's counters and log (the name `checkpoint::save` writes).
const STATE_FILE: &str = "state.json";

/// Validation episodes per scenario at each segment end (`train_ppo`'s default).
pub const VALIDATION_EPISODES: u64 = 10;

/// The root seed of the quick evaluation's episodes (`Scenario::episode_seed`).
pub const QUICK_EVAL_ROOT: u64 = 1;

/// Where the reward's recognition probability p_t comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SrmSource {
    /// The simulator's teacher p̄.
    Teacher,
    /// A trained SRM checkpoint directory (`train_srm`'s output).
    Dir(PathBuf),
    /// The SRM in this directory, trained there first with the paper's defaults (24,000
    /// samples, 30 epochs, this seed) when it holds none.
    TrainIfMissing {
        /// The checkpoint directory.
        dir: PathBuf,
        /// The SRM's root seed.
        seed: u64,
    },
}

/// The reward model of a source.
///
/// # Errors
/// A checkpoint that is missing or corrupt, or an SRM training that fails.
pub fn reward_model(source: &SrmSource) -> Result<RewardModel> {
    match source {
        SrmSource::Teacher => Ok(RewardModel::teacher()),
        SrmSource::Dir(dir) => RewardModel::srm(dir),
        SrmSource::TrainIfMissing { dir, seed } => RewardModel::srm_or_train(dir, *seed),
    }
}

/// The best segment end so far: its episode count and its validation score.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BestRecord {
    /// Episodes done at that segment end.
    pub episode: u64,
    /// The validation score (mean accumulated reward over the validation episodes).
    pub score: f64,
    /// `score`'s bits, so that the file reads back exactly.
    pub score_bits: u64,
}

impl BestRecord {
    fn new(episode: u64, score: f64) -> Self {
        Self {
            episode,
            score,
            score_bits: score.to_bits(),
        }
    }
}

/// Reads `DIR/best.json`; `None` when there is none.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a file that does not parse or whose score and bits differ.
pub fn load_best(dir: &Path) -> Result<Option<BestRecord>> {
    let path = dir.join(BEST_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let bad = |message: String| PpoError::Checkpoint {
        path: path.display().to_string(),
        message,
    };
    let text = std::fs::read(&path).map_err(|e| io(&path, e))?;
    let mut best: BestRecord =
        serde_json::from_slice(&text).map_err(|e| bad(format!("cannot parse: {e}")))?;
    let exact = f64::from_bits(best.score_bits);
    if !exact.is_finite() || (exact - best.score).abs() > 1e-9 * exact.abs().max(1.0) {
        return Err(bad(format!(
            "score {} and score_bits {:#x} disagree",
            best.score, best.score_bits
        )));
    }
    best.score = exact;
    Ok(Some(best))
}

fn save_best(dir: &Path, best: &BestRecord) -> Result<()> {
    let json = serde_json::to_vec(best).map_err(|e| PpoError::Other(e.to_string()))?;
    write_atomic(&dir.join(BEST_FILE), &json)
}

/// What [`train_and_select`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Episodes done.
    pub episodes: u64,
    /// Minibatch updates done.
    pub updates: u64,
    /// The best-validating segment end (`None` when validation is off).
    pub best: Option<BestRecord>,
}

/// Trains until the config's episodes are done. At each segment end it writes the
/// checkpoint to `out` and, when `validation_episodes > 0`, scores the greedy policy on the
/// held-out validation episodes ([`validation_score`]); the best-scoring segment end so far
/// goes to `out/best` and its score to `out/best.json`. `prior` is the best of the run this
/// one resumes (see [`load_best`]), so a resumed run selects as an uninterrupted one.
///
/// # Errors
/// As [`Trainer::train`] and [`checkpoint::save`].
pub fn train_and_select(
    trainer: &mut Trainer,
    out: &Path,
    validation_episodes: u64,
    prior: Option<BestRecord>,
    on_episode: &mut dyn FnMut(&EpisodeRecord),
) -> Result<RunSummary> {
    let mut best = prior;
    trainer.train(on_episode, &mut |t| {
        checkpoint::save(t, out)?;
        if validation_episodes == 0 {
            return Ok(());
        }
        let score = validation_score(t, validation_episodes)?;
        if best.is_none_or(|b| score > b.score) {
            let record = BestRecord::new(t.episodes_done(), score);
            checkpoint::save(t, &out.join(BEST_DIR))?;
            save_best(out, &record)?;
            best = Some(record);
        }
        Ok(())
    })?;
    Ok(RunSummary {
        episodes: trainer.episodes_done(),
        updates: trainer.state().updates,
        best,
    })
}

/// The identity of a run: FNV-1a 64 of the config's TOML, the reward model's hash and the
/// validation size. A directory named after it holds that run and no other.
///
/// # Errors
/// A config that cannot be written as TOML.
pub fn run_hash(
    cfg: &TrainConfig,
    reward: &RewardModel,
    validation_episodes: u64,
) -> Result<String> {
    let text = format!(
        "{}\nreward = {}\nvalidation_episodes = {validation_episodes}\n",
        cfg.to_toml()?,
        reward.hash()
    );
    Ok(fnv_hex(text.as_bytes()))
}

/// Reads a checkpoint's `state.json`: counters, the episode log, the hashes.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a missing or unreadable file or another format.
pub fn load_state(dir: &Path) -> Result<CheckpointState> {
    let path = dir.join(STATE_FILE);
    let bad = |message: String| PpoError::Checkpoint {
        path: path.display().to_string(),
        message,
    };
    let bytes = std::fs::read(&path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let state: CheckpointState =
        serde_json::from_slice(&bytes).map_err(|e| bad(format!("cannot parse: {e}")))?;
    if state.format != checkpoint::FORMAT {
        return Err(bad(format!(
            "format {} is not the supported {}",
            state.format,
            checkpoint::FORMAT
        )));
    }
    Ok(state)
}

/// What a directory holds of a run.
#[derive(Clone, Debug, PartialEq)]
pub enum Prior {
    /// Nothing usable: no checkpoint, or one of another config or reward model.
    None,
    /// The same run, stopped at a segment end before its last episode.
    Partial {
        /// Episodes done.
        episodes_done: u64,
    },
    /// The same run, finished (and its best checkpoint written, when validation is on).
    Complete,
}

/// Looks at `dir` for a checkpoint of the run `cfg` with `reward`. Anything that does not
/// load or does not match is [`Prior::None`] (the caller trains afresh over it).
pub fn prior_run(dir: &Path, cfg: &TrainConfig, reward: &RewardModel, validate: bool) -> Prior {
    let Ok(saved) = checkpoint::load_config(dir) else {
        return Prior::None;
    };
    let Ok(state) = load_state(dir) else {
        return Prior::None;
    };
    if saved != *cfg || state.srm_hash != reward.hash() {
        return Prior::None;
    }
    let done = state.train.episodes_done;
    let best_ok =
        !validate || (load_best(dir).ok().flatten().is_some() && dir.join(BEST_DIR).is_dir());
    if !best_ok {
        Prior::None
    } else if done >= cfg.episodes {
        Prior::Complete
    } else {
        Prior::Partial {
            episodes_done: done,
        }
    }
}

/// The mean return and p̄ of the last episodes, for a progress line.
#[derive(Clone, Debug)]
pub struct Recent {
    window: usize,
    values: VecDeque<(f64, f64)>,
}

impl Recent {
    /// Over the last `window` episodes (at least 1).
    pub fn new(window: usize) -> Self {
        Self {
            window: window.max(1),
            values: VecDeque::new(),
        }
    }

    /// Adds a finished episode.
    pub fn push(&mut self, record: &EpisodeRecord) {
        self.values.push_back((record.ret, record.mean_p));
        if self.values.len() > self.window {
            self.values.pop_front();
        }
    }

    /// `return R p P`: the means over the window (zeros before the first episode).
    pub fn message(&self) -> String {
        let n = self.values.len().max(1) as f64;
        let (ret, p) = self
            .values
            .iter()
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        format!("return {:.2} p {:.3}", ret / n, p / n)
    }
}

/// The scenarios of the quick evaluation: the seven stability scenarios and the
/// robustness scenario.
pub fn quick_eval_scenarios() -> Vec<&'static str> {
    let mut v = STABILITY_SCENARIOS.to_vec();
    v.push(ROBUSTNESS_SCENARIO);
    v
}

/// The quick evaluation ([`quick_eval`], root [`QUICK_EVAL_ROOT`]) of each named controller
/// over `episodes` episodes of every [`quick_eval_scenarios`] scenario, one line each.
///
/// # Errors
/// As [`quick_eval`].
pub fn quick_eval_lines(
    controllers: &mut [(String, Box<dyn Controller>)],
    episodes: u64,
) -> Result<Vec<String>> {
    let scenarios = quick_eval_scenarios();
    let mut lines = Vec::new();
    for (name, c) in controllers.iter_mut() {
        for s in quick_eval(c.as_mut(), &scenarios, episodes, QUICK_EVAL_ROOT)? {
            lines.push(s.line(name));
        }
    }
    Ok(lines)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> TrainConfig {
        TrainConfig {
            episodes: 4,
            max_steps: 30,
            envs: 2,
            hidden: 8,
            minibatch: 16,
            seq_len: 8,
            update_every: 10,
            checkpoint_every: 2,
            // the learning rates must not depend on the total, which a resume extends
            anneal_lr: false,
            ..TrainConfig::default()
        }
    }

    fn tmp(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("aerotrack-ppo-run-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn selection_writes_best_and_a_resumed_run_selects_the_same() -> Result<()> {
        let (full, part) = (tmp("full"), tmp("part"));
        let mut t = Trainer::new(tiny(), RewardModel::teacher())?;
        let a = train_and_select(&mut t, &full, 1, None, &mut |_| {})?;
        assert_eq!(a.episodes, 4);
        let best = a.best.expect("validation on");
        assert_eq!(load_best(&full)?, Some(best));
        assert!(full.join(BEST_DIR).join(checkpoint::WEIGHTS).exists());
        assert_eq!(
            prior_run(&full, &tiny(), &RewardModel::teacher(), true),
            Prior::Complete
        );

        // stop after the first segment, then resume with the recorded best
        let mut cfg = tiny();
        cfg.episodes = 2;
        let mut t = Trainer::new(cfg, RewardModel::teacher())?;
        train_and_select(&mut t, &part, 1, None, &mut |_| {})?;
        let mut t = checkpoint::resume(&part, RewardModel::teacher())?;
        t.config_mut().episodes = 4;
        let b = train_and_select(&mut t, &part, 1, load_best(&part)?, &mut |_| {})?;
        assert_eq!(b.best.map(|r| r.score_bits), Some(best.score_bits));
        assert_eq!(b.best.map(|r| r.episode), Some(best.episode));
        let w = |d: &Path| std::fs::read(d.join(BEST_DIR).join(checkpoint::WEIGHTS)).ok();
        assert_eq!(w(&full), w(&part), "the same best weights");
        let _ = (
            std::fs::remove_dir_all(&full),
            std::fs::remove_dir_all(&part),
        );
        Ok(())
    }

    #[test]
    fn prior_run_rejects_another_config_and_reward() -> Result<()> {
        let dir = tmp("prior");
        assert_eq!(
            prior_run(&dir, &tiny(), &RewardModel::teacher(), false),
            Prior::None
        );
        let mut cfg = tiny();
        cfg.episodes = 2;
        let mut t = Trainer::new(cfg.clone(), RewardModel::teacher())?;
        train_and_select(&mut t, &dir, 0, None, &mut |_| {})?;
        let teacher = RewardModel::teacher();
        assert_eq!(prior_run(&dir, &cfg, &teacher, false), Prior::Complete);
        // validation asked for, but this run kept no best checkpoint
        assert_eq!(prior_run(&dir, &cfg, &teacher, true), Prior::None);
        let mut longer = cfg.clone();
        longer.episodes = 4;
        assert_eq!(
            prior_run(&dir, &longer, &teacher, false),
            Prior::None,
            "another config"
        );
        let other = RewardModel::new(std::sync::Arc::new(Half), "half");
        assert_eq!(
            prior_run(&dir, &cfg, &other, false),
            Prior::None,
            "another reward"
        );
        assert_ne!(
            run_hash(&cfg, &teacher, 0)?,
            run_hash(&longer, &teacher, 0)?
        );
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    }

    #[test]
    fn a_corrupt_best_file_is_an_error() {
        let dir = tmp("corrupt");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(BEST_FILE), b"{\"episode\":1}").unwrap();
        assert!(matches!(load_best(&dir), Err(PpoError::Checkpoint { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }

    struct Half;
    impl aerotrack_sim::Recognizer for Half {
        fn probability(&self, _: &aerotrack_sim::RecognitionQuery) -> f64 {
            0.5
        }
    }
}
