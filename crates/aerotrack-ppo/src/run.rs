//! A whole training run, and the one owner of "train, resume or reuse" for the agent
//! ([`ensure`]): training with a checkpoint at each segment end, the choice of the segment
//! end whose policy validates best (held-out seeds) kept in `OUT/best`, and the decision,
//! by config, world, reward model and code fingerprint, whether a directory's run is
//! reused, resumed or trained afresh.
//!
//! At each segment end the run's folder is committed as a whole
//! ([`aerotrack_files::Staging`]): the checkpoint, `best.json` and `best/` are written
//! into a fresh generation and made live by one atomic pointer write, after the segment's
//! validation score is known; so a run killed at any instant resumes from a complete
//! checkpoint whose selection is the uninterrupted run's, and gives its bits. [`ensure`]
//! holds the folder's lock ([`aerotrack_files::lock_dir`]) for the whole run: a
//! second run into the same folder fails at once. `train_ppo`, `cargo xtask reproduce` and every other
//! caller go through [`ensure`], so the checkpoint `train_ppo` writes is the one `cargo
//! xtask reproduce` evaluates.

use std::collections::VecDeque;
use std::path::Path;

use aerotrack_eval::ControllerFactory;
use aerotrack_files::{Resolved, Reuse, Staging, fnv_hex, lock_dir, resolve};
use aerotrack_sim::{ROBUSTNESS_SCENARIO, STABILITY_SCENARIOS, World};
use serde::{Deserialize, Serialize};

use crate::checkpoint::{self, CheckpointState};
use crate::config::TrainConfig;
use crate::error::{PpoError, Result, io, write_atomic};
use crate::quick_eval::{quick_config, quick_eval, validation_score};
use crate::train::{EpisodeRecord, RewardModel, Trainer};

/// The sub-directory of a run's output that holds the best-validating checkpoint.
pub const BEST_DIR: &str = "best";

/// The file in a run's output that records the best validation score so far (so that a
/// resumed run selects as an uninterrupted one would).
pub const BEST_FILE: &str = "best.json";

/// Validation episodes per scenario at each segment end (the default).
pub const VALIDATION_EPISODES: u32 = 10;

/// The root seed of the quick evaluation's episodes (`Scenario::episode_seed`).
pub const QUICK_EVAL_ROOT: u64 = 1;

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
    /// Validation episodes per scenario that scored it.
    pub validation_episodes: u32,
}

impl BestRecord {
    fn new(episode: u64, score: f64, validation_episodes: u32) -> Self {
        Self {
            episode,
            score,
            score_bits: score.to_bits(),
            validation_episodes,
        }
    }
}

/// Reads `DIR/best.json` (through [`resolve`]: a run's folder reads as its live
/// generation); `None` when there is none.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a file that does not parse or whose score and bits differ.
pub fn load_best(dir: &Path) -> Result<Option<BestRecord>> {
    let r = resolve(dir).map_err(|e| PpoError::Checkpoint {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    best_of(&r)
}

fn best_of(r: &Resolved) -> Result<Option<BestRecord>> {
    let path = r.dir.join(BEST_FILE);
    if !r.has(BEST_FILE) {
        return Ok(None);
    }
    let bad = |message: String| PpoError::Checkpoint {
        path: path.display().to_string(),
        message,
    };
    let text = r.read(BEST_FILE).map_err(|e| bad(e.to_string()))?;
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

/// Commits the segment end of `t` into the run folder `out` as a whole: the checkpoint,
/// `best` as `best.json`, and `best/` — `t` itself when `improved`, else the live
/// generation's `best/`, copied with its hashes checked.
fn commit_segment(
    t: &Trainer,
    out: &Path,
    best: Option<&BestRecord>,
    improved: bool,
) -> Result<()> {
    let stage = Staging::new(out).map_err(|e| io(out, e))?;
    let root = stage.path();
    checkpoint::save(t, root)?;
    if let Some(b) = best {
        save_best(root, b)?;
        let into = root.join(BEST_DIR);
        if improved {
            checkpoint::save(t, &into)?;
        } else {
            let live = resolve(&out.join(BEST_DIR)).map_err(|e| io(out, e))?;
            let names: Vec<String> = live.hashes.iter().flat_map(|h| h.keys().cloned()).collect();
            if names.is_empty() {
                return Err(PpoError::Checkpoint {
                    path: out.join(BEST_DIR).display().to_string(),
                    message: "the best checkpoint to carry over is missing".into(),
                });
            }
            for name in names {
                let bytes = live.read(&name).map_err(|e| io(&live.dir.join(&name), e))?;
                write_atomic(&into.join(&name), &bytes)?;
            }
        }
    }
    stage.commit().map_err(|e| io(out, e))?;
    Ok(())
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

/// Trains until the config's episodes are done. At each segment end, when
/// `validation_episodes > 0`, it scores the greedy policy on the held-out validation
/// episodes ([`validation_score`]), then commits the run folder `out` as a whole: the
/// checkpoint, the best-scoring segment end so far in `out/best` and its score in
/// `out/best.json`. `prior` is the best of the run this one resumes (see [`load_best`]), so
/// a resumed run selects as an uninterrupted one. The caller holds `out`'s lock (as
/// [`ensure`] does).
///
/// # Errors
/// As [`Trainer::train`] and [`checkpoint::save`].
pub fn train_and_select(
    trainer: &mut Trainer,
    out: &Path,
    validation_episodes: u32,
    prior: Option<BestRecord>,
    on_episode: &mut dyn FnMut(&EpisodeRecord),
) -> Result<RunSummary> {
    let mut best = prior;
    trainer.train(on_episode, &mut |t| {
        let mut improved = false;
        if validation_episodes > 0 {
            let score = validation_score(t, validation_episodes)?;
            if best.is_none_or(|b| score > b.score) {
                best = Some(BestRecord::new(
                    t.episodes_done(),
                    score,
                    validation_episodes,
                ));
                improved = true;
            }
        }
        commit_segment(t, out, best.as_ref(), improved)
    })?;
    Ok(RunSummary {
        episodes: trainer.episodes_done(),
        updates: trainer.state().updates,
        best,
    })
}

/// Everything that identifies a training run besides its reward model and code.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// The training config.
    pub config: TrainConfig,
    /// The world it trains in.
    pub world: World,
    /// Validation episodes per scenario at each segment end (0: no checkpoint selection).
    pub validation_episodes: u32,
}

impl RunSpec {
    /// The identity of the run with `reward`: FNV-1a 64 of the config's TOML, the reward
    /// model's hash, the world's hash and the validation size. A directory named after it
    /// holds that run and no other.
    ///
    /// # Errors
    /// A config that cannot be written as TOML.
    pub fn hash(&self, reward: &RewardModel) -> Result<String> {
        let text = format!(
            "{}\nreward = {}\nworld = {}\nvalidation_episodes = {}\n",
            self.config.to_toml()?,
            reward.hash(),
            self.world.hash(),
            self.validation_episodes
        );
        Ok(fnv_hex(text.as_bytes()))
    }
}

/// How [`ensure`] came by its run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Provenance {
    /// Trained in this call from the start.
    Trained,
    /// Resumed from a checkpoint of the same run after this many episodes.
    Resumed(u64),
    /// A finished run of the same spec, reward and code was reused.
    Reused,
}

/// What [`ensure`] found or did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// Trained, resumed or reused.
    pub provenance: Provenance,
    /// The run's final checkpoint state (counters, log, identities).
    pub state: CheckpointState,
    /// The best-validating segment end (`None` without validation).
    pub best: Option<BestRecord>,
}

/// What a directory holds of a run.
#[derive(Clone, Debug, PartialEq)]
enum Prior {
    /// No checkpoint at all.
    Empty,
    /// Another run (or a checkpoint that does not load); the reason.
    Other(String),
    /// The same run, stopped at a segment end before its last episode.
    Partial(u64),
    /// The same run, finished (and its best checkpoint written, when validation is on).
    Complete,
}

fn prior_run(dir: &Path, spec: &RunSpec, reward: &RewardModel, code: &str) -> Prior {
    if !aerotrack_files::is_committed(dir) {
        if RUN_FILES.iter().any(|f| dir.join(f).exists()) || dir.join(BEST_DIR).exists() {
            return Prior::Other(
                "it holds a checkpoint of an older layout (files beside no CHECKPOINT pointer)"
                    .into(),
            );
        }
        return Prior::Empty;
    }
    let r = match resolve(dir) {
        Ok(r) => r,
        Err(e) => return Prior::Other(format!("its checkpoint pointer cannot be read ({e})")),
    };
    if let Err(e) = r.verify_all() {
        return Prior::Other(format!("its files do not match their manifest ({e})"));
    }
    let state = match checkpoint::load_state(dir) {
        Ok(s) => s,
        Err(e) => return Prior::Other(format!("its state cannot be read ({e})")),
    };
    let saved = match checkpoint::load_config(dir) {
        Ok(c) => c,
        Err(e) => return Prior::Other(format!("its config cannot be read ({e})")),
    };
    if saved != spec.config {
        return Prior::Other(format!(
            "its training config differs ({})",
            config_difference(&saved, &spec.config)
        ));
    }
    if state.srm_hash != reward.hash() {
        return Prior::Other(format!(
            "it was trained with recogniser {}, not {}",
            state.srm_hash,
            reward.hash()
        ));
    }
    if state.world_hash != spec.world.hash() {
        return Prior::Other(format!(
            "it was trained in world {}, not {}",
            state.world_hash,
            spec.world.hash()
        ));
    }
    if state.code != code {
        return Prior::Other(format!(
            "it was trained by other code ({}, this build is {code})",
            if state.code.is_empty() {
                "unknown"
            } else {
                &state.code
            }
        ));
    }
    let validate = spec.validation_episodes > 0;
    let best = match best_of(&r) {
        Ok(b) => b,
        Err(e) => return Prior::Other(format!("its best record cannot be read ({e})")),
    };
    let done = state.train.episodes_done;
    let selection_ok = match (validate && done > 0, best) {
        (false, b) => b.is_none() || !validate,
        (true, None) => false,
        (true, Some(b)) => {
            b.validation_episodes == spec.validation_episodes
                && b.episode <= done
                && checkpoint::load_state(&dir.join(BEST_DIR))
                    .is_ok_and(|s| s.train.episodes_done == b.episode)
        }
    };
    if !selection_ok {
        return Prior::Other("its checkpoint selection is not this run's".into());
    }
    if state.train.episodes_done >= spec.config.episodes {
        Prior::Complete
    } else {
        Prior::Partial(state.train.episodes_done)
    }
}

/// The fields in which the config `there` (a checkpoint's) differs from `here` (the one
/// asked for), as `field: there -> here`, the first few.
fn config_difference(there: &TrainConfig, here: &TrainConfig) -> String {
    let table = |c: &TrainConfig| {
        c.to_toml()
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .unwrap_or_default()
    };
    let (a, b) = (table(there), table(here));
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    let show = |v: Option<&toml::Value>| {
        let s = v.map_or("unset".to_string(), |v| v.to_string());
        match s.char_indices().nth(60) {
            Some((cut, _)) => format!("{}…", &s[..cut]),
            None => s,
        }
    };
    let diffs: Vec<String> = keys
        .into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| format!("{k}: {} there, {} asked", show(a.get(k)), show(b.get(k))))
        .collect();
    match diffs.len() {
        0 => "in a value that reads the same".into(),
        n if n <= 4 => diffs.join("; "),
        n => format!("{} and {} more", diffs[..4].join("; "), n - 4),
    }
}

/// The files a run writes into its directory (removed before training afresh over it).
const RUN_FILES: [&str; 8] = [
    checkpoint::WEIGHTS,
    "optimizer.safetensors",
    "config.toml",
    checkpoint::WORLD,
    "state.json",
    checkpoint::CSV,
    checkpoint::CURVE,
    BEST_FILE,
];

/// Removes the files of the older layout (written straight into the folder); a committed
/// run stays live until the fresh run's first commit replaces it.
fn clear_run(dir: &Path) -> Result<()> {
    for name in RUN_FILES {
        let p = dir.join(name);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| io(&p, e))?;
        }
    }
    let best = dir.join(BEST_DIR);
    if best.exists() {
        std::fs::remove_dir_all(&best).map_err(|e| io(&best, e))?;
    }
    Ok(())
}

/// The one owner of "train, resume or reuse" for the agent. With [`Reuse::Matching`], the
/// run in `dir` of this `spec`, `reward` and `code` (the fingerprint of the code that
/// trains, e.g. a hash of its sources) is reused when finished and resumed when stopped at
/// a segment end; an empty directory is trained into; a directory holding another run is an
/// error (nothing is overwritten). With [`Reuse::Fresh`] it trains from the start over
/// whatever the directory holds. `on_episode` sees every episode trained in this call.
///
/// # Errors
/// [`PpoError::Checkpoint`] for a directory holding another run; else as
/// [`train_and_select`] and [`checkpoint::resume`].
pub fn ensure(
    spec: &RunSpec,
    reward: RewardModel,
    dir: &Path,
    code: &str,
    reuse: Reuse,
    on_start: &mut dyn FnMut(u64),
    on_episode: &mut dyn FnMut(&EpisodeRecord),
) -> Result<RunOutcome> {
    spec.config.validate()?;
    let _lock = lock_dir(dir).map_err(|e| io(dir, e))?;
    let prior = match reuse {
        Reuse::Fresh => Prior::Empty,
        Reuse::Matching => prior_run(dir, spec, &reward, code),
    };
    let provenance = match prior {
        Prior::Other(why) => {
            return Err(PpoError::OtherRun {
                path: dir.display().to_string(),
                message: why,
            });
        }
        Prior::Complete => Provenance::Reused,
        Prior::Partial(done) => {
            let mut trainer = checkpoint::resume(dir, reward)?;
            let best = load_best(dir)?;
            on_start(done);
            train_and_select(
                &mut trainer,
                dir,
                spec.validation_episodes,
                best,
                on_episode,
            )?;
            Provenance::Resumed(done)
        }
        Prior::Empty => {
            clear_run(dir)?;
            let mut trainer =
                Trainer::new(spec.config.clone(), reward, &spec.world)?.with_code(code);
            on_start(0);
            train_and_select(
                &mut trainer,
                dir,
                spec.validation_episodes,
                None,
                on_episode,
            )?;
            Provenance::Trained
        }
    };
    Ok(RunOutcome {
        provenance,
        state: checkpoint::load_state(dir)?,
        best: if spec.validation_episodes > 0 {
            load_best(dir)?
        } else {
            None
        },
    })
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
/// over `episodes` episodes of every [`quick_eval_scenarios`] scenario of `world`, one line
/// each.
///
/// # Errors
/// As [`quick_eval`].
pub fn quick_eval_lines(
    world: &World,
    controllers: &[(String, Box<ControllerFactory<'_>>)],
    episodes: u32,
    threads: usize,
) -> Result<Vec<String>> {
    let scenarios = quick_eval_scenarios();
    let config = quick_config(world, episodes, QUICK_EVAL_ROOT, threads);
    let mut lines = Vec::new();
    for (name, factory) in controllers {
        for s in quick_eval(&config, factory.as_ref(), &scenarios)? {
            lines.push(s.line(name));
        }
    }
    Ok(lines)
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;

    fn tiny(episodes: u64) -> RunSpec {
        RunSpec {
            config: TrainConfig {
                episodes,
                max_steps: 30,
                envs: 2,
                hidden: 8,
                minibatch: 16,
                seq_len: 8,
                update_every: 10,
                checkpoint_every: 2,
                // the learning rates must not depend on the total
                anneal_lr: false,
                ..TrainConfig::default()
            },
            world: World::paper(),
            validation_episodes: 1,
        }
    }

    fn tmp(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("aerotrack-ppo-run-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn go(spec: &RunSpec, dir: &Path, code: &str, reuse: Reuse) -> Result<RunOutcome> {
        ensure(
            spec,
            RewardModel::teacher(),
            dir,
            code,
            reuse,
            &mut |_| {},
            &mut |_| {},
        )
    }

    /// Every file of the run's live content, by name, with its bytes.
    fn content(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
        resolve(dir).and_then(|r| r.read_all()).unwrap()
    }

    #[test]
    fn ensure_trains_then_reuses_and_a_run_killed_at_any_commit_step_resumes_bitwise() -> Result<()>
    {
        let full = tmp("full");
        let a = go(&tiny(4), &full, "c", Reuse::Matching)?;
        assert_eq!(a.provenance, Provenance::Trained);
        assert_eq!(a.state.train.episodes_done, 4);
        let best = a.best.expect("validation on");
        assert_eq!(load_best(&full)?, Some(best));
        assert!(checkpoint::exists(&full.join(BEST_DIR)));
        assert_eq!(
            checkpoint::load_state(&full.join(BEST_DIR))?
                .train
                .episodes_done,
            best.episode
        );
        assert_eq!(
            go(&tiny(4), &full, "c", Reuse::Matching)?.provenance,
            Provenance::Reused
        );
        let want = content(&full);
        assert!(
            want.contains_key("best/weights.safetensors"),
            "{:?}",
            want.keys()
        );

        // a kill at each step of the run's writes (every file write and every step of the
        // two commits): the folder holds the old or the new content, and the rerun gives
        // the uninterrupted run's bits
        let part = tmp("part");
        let mut step = 0;
        loop {
            let _ = std::fs::remove_dir_all(&part);
            aerotrack_files::fault::arm(Some(step));
            let killed = go(&tiny(4), &part, "c", Reuse::Matching);
            aerotrack_files::fault::disarm();
            if killed.is_ok() {
                break;
            }
            let resumed = go(&tiny(4), &part, "c", Reuse::Matching)?;
            assert!(
                matches!(
                    resumed.provenance,
                    Provenance::Trained | Provenance::Resumed(2) | Provenance::Reused
                ),
                "step {step}: {:?}",
                resumed.provenance
            );
            assert_eq!(resumed.best, Some(best), "step {step}");
            assert!(content(&part) == want, "step {step}: other bits");
            step += 1;
        }
        assert!(step > 20, "only {step} fault points");
        let _ = (
            std::fs::remove_dir_all(&full),
            std::fs::remove_dir_all(&part),
        );
        Ok(())
    }

    #[test]
    fn a_second_run_into_a_locked_folder_fails_at_once() -> Result<()> {
        let dir = tmp("locked");
        let held = lock_dir(&dir).unwrap();
        let t0 = std::time::Instant::now();
        let e = go(&tiny(2), &dir, "c", Reuse::Matching).unwrap_err();
        assert!(e.to_string().contains("another run is writing"), "{e}");
        assert!(t0.elapsed().as_secs_f64() < 1.0);
        assert!(!aerotrack_files::is_committed(&dir), "nothing written");
        drop(held);
        assert_eq!(
            go(&tiny(2), &dir, "c", Reuse::Matching)?.provenance,
            Provenance::Trained
        );
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    }

    #[test]
    fn edited_checkpoint_files_are_refused() -> Result<()> {
        let dir = tmp("edited");
        go(&tiny(2), &dir, "c", Reuse::Matching)?;
        let live = resolve(&dir).unwrap().dir;
        let names: Vec<String> = content(&dir).into_keys().collect();
        for name in &names {
            let path = live.join(name);
            let bytes = std::fs::read(&path).unwrap();
            let mut edited = bytes.clone();
            edited.push(b'\n');
            std::fs::write(&path, &edited).unwrap();
            let e = go(&tiny(2), &dir, "c", Reuse::Matching).unwrap_err();
            assert!(
                e.to_string().contains("holds another run") && e.to_string().contains("manifest"),
                "{name}: {e}"
            );
            std::fs::write(&path, &bytes).unwrap();
        }
        assert_eq!(
            go(&tiny(2), &dir, "c", Reuse::Matching)?.provenance,
            Provenance::Reused
        );
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    }

    #[test]
    fn ensure_refuses_another_run_and_trains_afresh_when_told() -> Result<()> {
        let dir = tmp("other");
        go(&tiny(2), &dir, "c", Reuse::Matching)?;
        let refused = |spec: &RunSpec, code: &str, want: &str| {
            let e = go(spec, &dir, code, Reuse::Matching)
                .unwrap_err()
                .to_string();
            assert!(e.contains("holds another run") && e.contains(want), "{e}");
        };
        refused(&tiny(4), "c", "training config differs");
        refused(&tiny(2), "d", "other code (c, this build is d)");
        let k10 = World::from_toml_str("[camera]\nk = 10.0\n", "k10")?;
        refused(
            &RunSpec {
                world: k10,
                ..tiny(2)
            },
            "c",
            "trained in world",
        );
        let other = ensure(
            &tiny(2),
            RewardModel::new(std::sync::Arc::new(Half), "half"),
            &dir,
            "c",
            Reuse::Matching,
            &mut |_| {},
            &mut |_| {},
        )
        .unwrap_err();
        assert!(
            other.to_string().contains("recogniser teacher, not half"),
            "{other}"
        );
        let fresh = go(&tiny(4), &dir, "c", Reuse::Fresh)?;
        assert_eq!(fresh.provenance, Provenance::Trained);
        assert_eq!(fresh.state.train.episodes_done, 4);
        let t = RewardModel::teacher();
        assert_ne!(tiny(2).hash(&t)?, tiny(4).hash(&t)?);
        assert_eq!(checkpoint::load_world(&dir)?, World::paper());
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    }

    #[test]
    fn a_corrupt_best_file_is_an_error() {
        let dir = tmp("corrupt");
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(load_best(&dir).ok(), Some(None));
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
