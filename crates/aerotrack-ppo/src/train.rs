//! The training loop: Algorithm 1 for one environment, and its lock-step batched form for
//! `envs > 1` (see `docs/MODEL.md` §6).
//!
//! Every random draw derives from the run's seed by named sub-streams numbered by episode
//! or update point, so the "RNG state" of a run is its counters, and a run resumed from a
//! checkpoint continues bitwise as if it had never stopped.

use std::sync::Arc;
use std::time::Instant;

use aerotrack_predictive::PredictiveController;
use aerotrack_sim::seed::derive_seed;
use aerotrack_sim::{
    Action, Controller, Env, Observation, Recognizer, StepBuffers, StepInfo, VecEnv, World,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::config::{Inputs, TrainConfig};
use crate::error::{PpoError, Result, invalid};
use crate::inputs::{NO_ACTION, TrainingReward, estimator, input_row, observe};
use crate::net::{ActorCritic, HEADS};
use crate::policy::{FrozenPolicy, PolicyOut, PolicyScratch, choose};
use crate::ppo::{rsum_stops, rsum_update};
use crate::sight::{Sight, Timings, lap};
use crate::update::{Trajectory, UpdateStats, update_point};
use aerotrack_kernels::Adam;

/// Sub-stream tags of the run seed.
pub(crate) mod stream {
    /// Network initialisation.
    pub const INIT: u64 = 0x1417;
    /// The scenario of each training episode.
    pub const SCENARIO: u64 = 0x5CE7;
    /// The simulator seed of each training episode.
    pub const EPISODE: u64 = 0xE915;
    /// The action sampling of each training episode.
    pub const ACTION: u64 = 0xAC71;
    /// The minibatch draws of each update point.
    pub const UPDATE: u64 = 0x0BDA;
    /// The signal cut of each training episode with `random_cuts`.
    pub const CUT: u64 = 0xC07;
}

/// The first steps of a training episode's random signal cut (`random_cuts`): 40, 60, …,
/// 300.
pub const CUT_STARTS: [u32; 14] = [
    40, 60, 80, 100, 120, 140, 160, 180, 200, 220, 240, 260, 280, 300,
];
/// The lengths in steps of a training episode's random signal cut: 5, 10, …, 40.
pub const CUT_LENGTHS: [u32; 8] = [5, 10, 15, 20, 25, 30, 35, 40];
/// The lengths with `long_cuts`: those of [`CUT_LENGTHS`], then 50, 65, 80 and 100 steps.
pub const LONG_CUT_LENGTHS: [u32; 12] = [5, 10, 15, 20, 25, 30, 35, 40, 50, 65, 80, 100];

/// Where the reward's p_t comes from: the teacher, or a trained recogniser with a hash of
/// its checkpoint (stored in every checkpoint and checked on resume).
#[derive(Clone)]
pub struct RewardModel {
    recognizer: Option<Arc<dyn Recognizer>>,
    hash: String,
    world: Option<String>,
}

impl std::fmt::Debug for RewardModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RewardModel")
            .field("hash", &self.hash)
            .finish()
    }
}

impl RewardModel {
    /// The simulator's teacher p̄ (hash `"teacher"`).
    pub fn teacher() -> Self {
        Self {
            recognizer: None,
            hash: "teacher".to_string(),
            world: None,
        }
    }
    /// A trained recogniser (the SRM) identified by `hash`.
    pub fn new(recognizer: Arc<dyn Recognizer>, hash: impl Into<String>) -> Self {
        Self {
            recognizer: Some(recognizer),
            hash: hash.into(),
            world: None,
        }
    }
    /// The trained SRM in `dir` (an `aerotrack_recognition` checkpoint), identified by its
    /// weights' hash.
    pub fn srm(dir: &std::path::Path) -> Result<Self> {
        let (frozen, meta) = aerotrack_recognition::load_frozen(dir)?;
        Ok(Self {
            world: Some(meta.world_hash),
            ..Self::new(Arc::new(frozen), meta.weights_hash)
        })
    }

    /// The recogniser's identity.
    pub fn hash(&self) -> &str {
        &self.hash
    }

    /// The trained recogniser (`None` for the teacher: the simulator's own p̄).
    pub fn recognizer(&self) -> Option<Arc<dyn Recognizer>> {
        self.recognizer.clone()
    }

    /// The hash of the world a trained recogniser's data came from (`None` for the teacher
    /// and for a recogniser without a record of it).
    pub fn world_hash(&self) -> Option<&str> {
        self.world.as_deref()
    }
    fn env(&self, cfg: &aerotrack_sim::ValidConfig) -> Env {
        match &self.recognizer {
            None => Env::new(cfg),
            Some(r) => Env::with_recognizer(cfg, r.clone()),
        }
    }
}

/// One finished training episode, as the CSV logs it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Global episode index (0-based, in start order).
    pub episode: u64,
    /// Its scenario.
    pub scenario: String,
    /// Steps taken.
    pub steps: u32,
    /// Sum of rewards.
    pub ret: f64,
    /// Whether the r_sum rule stopped it.
    pub rsum_stop: bool,
    /// Mean teacher p̄ over its steps.
    pub mean_p: f64,
    /// Share of its frames with the vehicle in view (ground truth).
    pub visible: f64,
    /// Minibatch updates so far in the run.
    pub updates: u64,
    /// The latest update point's losses.
    pub policy_loss: f64,
    /// The latest value loss.
    pub value_loss: f64,
    /// The latest entropy.
    pub entropy: f64,
    /// The latest approximate KL.
    pub approx_kl: f64,
    /// The latest clip fraction.
    pub clip_fraction: f64,
}

impl EpisodeRecord {
    /// The CSV header.
    pub const CSV_HEADER: &'static str = "episode,scenario,steps,return,rsum_stop,mean_p,visible,updates,policy_loss,value_loss,entropy,approx_kl,clip_fraction";

    /// One CSV line.
    pub fn csv_line(&self) -> String {
        format!(
            "{},{},{},{:.6},{},{:.6},{:.6},{},{:.6e},{:.6e},{:.6},{:.6e},{:.6}",
            self.episode,
            self.scenario,
            self.steps,
            self.ret,
            u8::from(self.rsum_stop),
            self.mean_p,
            self.visible,
            self.updates,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clip_fraction
        )
    }
}

/// One environment slot of the lock-step loop (environment k of the segment's
/// [`VecEnv`] is slot k's).
struct Slot {
    episode: u64,
    scenario: usize,
    traj: Trajectory,
    ha: Vec<f32>,
    hc: Vec<f32>,
    pre_ha: Vec<f32>,
    pre_hc: Vec<f32>,
    obs: Observation,
    last: [u8; HEADS],
    rsum: f64,
    ret: f64,
    psum: f64,
    visible: u32,
    steps: u32,
    rng: Pcg64Mcg,
    active: bool,
    done: bool,
    stopped: bool,
    /// The demonstrator acting in this episode (a warm start's episodes only).
    expert: Option<PredictiveController>,
    /// The filter of the inputs with the line of sight filtered (`Inputs::has_estimate`).
    filter: Option<PredictiveController>,
}

impl Slot {
    /// A slot before its first episode (`Trainer::start` fills it) with hidden states of
    /// `h` values.
    fn idle(h: usize) -> Self {
        Slot {
            episode: 0,
            scenario: 0,
            traj: Trajectory::default(),
            ha: vec![0.0; h],
            hc: vec![0.0; h],
            pre_ha: vec![0.0; h],
            pre_hc: vec![0.0; h],
            obs: Observation::lost(0.0),
            last: NO_ACTION,
            rsum: 0.0,
            ret: 0.0,
            psum: 0.0,
            visible: 0,
            steps: 0,
            rng: Pcg64Mcg::seed_from_u64(0),
            active: false,
            done: false,
            stopped: false,
            expert: None,
            filter: None,
        }
    }
}

/// What every step of a segment reads: the config, the input scaling and row width, the
/// training reward, the zero critic state of the ablation without memory, and whether the
/// critic's rollout values wait for the update ([`DEFER_BLOCK`]).
struct Stepping {
    scale: [f32; 5],
    width: usize,
    reward: TrainingReward,
    zero_h: Vec<f32>,
    defer_critic: bool,
    cfg: TrainConfig,
}

/// With one environment (Algorithm 1) the rollout runs the actor alone, and the critic's
/// values of the steps since the last update point wait until a point needs them
/// ([`Trainer::critic_values`]); they then run as one sequence whose layers before the
/// recurrence take blocks of this many steps. The values are bitwise the step-by-step
/// ones (the critic changes only at update points), and the steps of an episode that
/// ends without another point are never valued: the one-environment pool holds only the
/// running episode. At batch 1 the actor's and the critic's weights together (≈ 0.9 MB
/// at width 128) exceed a core's L2 cache on many machines, and one alone fits.
const DEFER_BLOCK: usize = 64;

/// The lock-step buffers of a segment of `n` slots: the batched frozen forward's inputs
/// and outputs, one row per active slot (`active` lists their slots), and the batch
/// step's actions (HOLD for a slot whose last episode is over) and outputs, one per slot;
/// the deferred critic's input rows and values (`seq`, `values`).
struct Batch {
    scratch: PolicyScratch,
    active: Vec<usize>,
    rows: Vec<[f32; Inputs::MAX]>,
    obs: Vec<f32>,
    ha: Vec<f32>,
    hc: Vec<f32>,
    outs: Vec<PolicyOut>,
    actions: Vec<Action>,
    chosen: Vec<[u8; HEADS]>,
    obs_out: Vec<[f64; 5]>,
    rewards: Vec<f64>,
    truncated: Vec<bool>,
    seq: Vec<f32>,
    values: Vec<f32>,
}

impl Batch {
    /// The buffers for `n` slots with hidden states of `h` values and input rows of
    /// `width`, and scratch for the deferred critic's blocks when `defer`.
    fn new(n: usize, h: usize, width: usize, defer: bool) -> Self {
        let rows = if defer { n.max(DEFER_BLOCK) } else { n };
        Batch {
            scratch: PolicyScratch::with_batch(h, rows),
            active: Vec::with_capacity(n),
            rows: vec![[0.0f32; Inputs::MAX]; n],
            obs: vec![0.0f32; n * width],
            ha: vec![0.0f32; n * h],
            hc: vec![0.0f32; n * h],
            outs: vec![
                PolicyOut {
                    log_probs: [0.0; HEADS * crate::net::CHOICES],
                    value: 0.0
                };
                n
            ],
            actions: vec![Action::HOLD; n],
            chosen: vec![[0u8; HEADS]; n],
            obs_out: vec![[0.0f64; 5]; n],
            rewards: vec![0.0f64; n],
            truncated: vec![false; n],
            seq: Vec::new(),
            values: Vec::new(),
        }
    }
}

/// The trainer: networks, optimisers, counters and the world.
pub struct Trainer {
    cfg: TrainConfig,
    ac: ActorCritic,
    frozen: FrozenPolicy,
    adam_actor: Adam,
    adam_critic: Adam,
    episodes_done: u64,
    updates: u64,
    update_points: u64,
    last: UpdateStats,
    reward: RewardModel,
    world: World,
    code: String,
    protos: Vec<Env>,
    /// Per scenario of `cfg.scenarios`, the indices into `protos` of its worlds: one, or
    /// one per random signal cut.
    variants: Vec<Vec<usize>>,
    log: Vec<EpisodeRecord>,
    /// The observation source instead of the simulator's sensor, when there is one.
    sight: Option<Box<dyn Sight>>,
    timings: Timings,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("episodes_done", &self.episodes_done)
            .field("updates", &self.updates)
            .finish_non_exhaustive()
    }
}

/// The counters and optimiser steps that, with the weights, are a run's whole state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    /// Episodes finished (always at a segment boundary in a checkpoint).
    pub episodes_done: u64,
    /// Minibatch updates done.
    pub updates: u64,
    /// Update points done (numbers the minibatch streams).
    pub update_points: u64,
    /// The log so far.
    pub log: Vec<EpisodeRecord>,
}

impl Trainer {
    /// A fresh run in `world` (its scenarios named by `cfg.scenarios`).
    pub fn new(cfg: TrainConfig, reward: RewardModel, world: &World) -> Result<Self> {
        cfg.validate()?;
        let ac = ActorCritic::init_with(
            cfg.inputs.width(),
            cfg.hidden,
            derive_seed(cfg.seed, stream::INIT),
        )?;
        let adam_actor = Adam::new(
            ac.actor.vars(),
            cfg.lr_actor,
            cfg.adam_beta1,
            cfg.adam_beta2,
            cfg.adam_eps,
        );
        let adam_critic = Adam::new(
            ac.critic.vars(),
            cfg.lr_critic,
            cfg.adam_beta1,
            cfg.adam_beta2,
            cfg.adam_eps,
        );
        Self::assemble(
            cfg,
            ac,
            adam_actor,
            adam_critic,
            reward,
            world,
            TrainState {
                episodes_done: 0,
                updates: 0,
                update_points: 0,
                log: Vec::new(),
            },
        )
    }

    pub(crate) fn assemble(
        cfg: TrainConfig,
        ac: ActorCritic,
        adam_actor: Adam,
        adam_critic: Adam,
        reward: RewardModel,
        world: &World,
        state: TrainState,
    ) -> Result<Self> {
        if ac.input() != cfg.inputs.width() {
            return Err(invalid(
                "inputs",
                format!("networks of input width {}", ac.input()),
                cfg.inputs.width(),
            ));
        }
        let mut protos = Vec::with_capacity(cfg.scenarios.len());
        let mut variants = Vec::with_capacity(cfg.scenarios.len());
        for name in &cfg.scenarios {
            let valid = world.config(name).map_err(|_| {
                invalid(
                    "scenarios",
                    format!(
                        "names of the world's scenarios ({})",
                        world.scenario_names().join(", ")
                    ),
                    name,
                )
            })?;
            if cfg.random_cuts && valid.get().signal_cut.is_some() {
                let mut ids = Vec::new();
                let lengths: &[u32] = if cfg.long_cuts {
                    &LONG_CUT_LENGTHS
                } else {
                    &CUT_LENGTHS
                };
                for start in CUT_STARTS {
                    for &len in lengths {
                        let mut c = valid.get().clone();
                        c.signal_cut = Some(aerotrack_sim::SignalCut {
                            start_step: start,
                            end_step: start + len,
                        });
                        ids.push(protos.len());
                        protos.push(reward.env(&c.validate()?));
                    }
                }
                variants.push(ids);
            } else {
                variants.push(vec![protos.len()]);
                protos.push(reward.env(&valid));
            }
        }
        let frozen = FrozenPolicy::from_nets(&ac)?;
        Ok(Self {
            cfg,
            ac,
            frozen,
            adam_actor,
            adam_critic,
            episodes_done: state.episodes_done,
            updates: state.updates,
            update_points: state.update_points,
            last: UpdateStats::default(),
            reward,
            world: world.clone(),
            code: String::new(),
            protos,
            variants,
            log: state.log,
            sight: None,
            timings: Timings::default(),
        })
    }

    /// The run with `sight` as its environments' observation source from the next
    /// segment on (the simulator's sensor without one). A sight is not part of a
    /// checkpoint: a run resumed from one has none until it is given one again.
    #[must_use]
    pub fn with_sight(mut self, sight: Box<dyn Sight>) -> Self {
        self.sight = Some(sight);
        self
    }

    /// Where this trainer's segments spent their time so far (this process only).
    pub fn timings(&self) -> &Timings {
        &self.timings
    }

    /// The sight's own split of its time (empty without one).
    pub fn sight_seconds(&self) -> Vec<(&'static str, f64)> {
        self.sight.as_ref().map_or_else(Vec::new, |s| s.seconds())
    }

    /// The config.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }
    /// Mutable config (e.g. to extend `episodes` on resume); re-validated by [`Trainer::train`].
    pub fn config_mut(&mut self) -> &mut TrainConfig {
        &mut self.cfg
    }
    /// The networks.
    pub fn networks(&self) -> &ActorCritic {
        &self.ac
    }
    /// The frozen copy used by the rollouts.
    pub fn frozen(&self) -> &FrozenPolicy {
        &self.frozen
    }
    /// The two optimisers (actor, critic).
    pub fn optimisers(&self) -> (&Adam, &Adam) {
        (&self.adam_actor, &self.adam_critic)
    }
    /// The reward's recogniser.
    pub fn reward(&self) -> &RewardModel {
        &self.reward
    }
    /// The world it trains in.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// Records `code`, the fingerprint of the code that trains (written into every
    /// checkpoint, so that a run is resumed or reused only by the same code).
    pub fn with_code(mut self, code: impl Into<String>) -> Self {
        self.code = code.into();
        self
    }
    /// The code fingerprint ([`Trainer::with_code`]; empty when unknown).
    pub fn code(&self) -> &str {
        &self.code
    }
    /// Episodes finished.
    pub fn episodes_done(&self) -> u64 {
        self.episodes_done
    }
    /// The run's counters and log.
    pub fn state(&self) -> TrainState {
        TrainState {
            episodes_done: self.episodes_done,
            updates: self.updates,
            update_points: self.update_points,
            log: self.log.clone(),
        }
    }
    /// The episode log.
    pub fn log(&self) -> &[EpisodeRecord] {
        &self.log
    }
    /// The latest update point's statistics.
    pub fn last_update(&self) -> &UpdateStats {
        &self.last
    }

    /// Starts episode `episode` in slot `k` (environment `k` of `venv`).
    fn start(&mut self, slot: &mut Slot, k: usize, venv: &mut VecEnv, episode: u64) -> Result<()> {
        let seed = self.cfg.seed;
        let s = (derive_seed(derive_seed(seed, stream::SCENARIO), episode)
            % self.variants.len() as u64) as usize;
        let ids = &self.variants[s];
        let world = if ids.len() == 1 {
            ids[0]
        } else {
            ids[(derive_seed(derive_seed(seed, stream::CUT), episode) % ids.len() as u64) as usize]
        };
        let clock = Instant::now();
        let env_seed = derive_seed(derive_seed(seed, stream::EPISODE), episode);
        slot.obs = venv.reset_env(k, world, env_seed)?;
        lap(&mut self.timings.step, clock);
        if let Some(sight) = self.sight.as_mut() {
            let clock = Instant::now();
            slot.obs = sight
                .reset(
                    k,
                    world,
                    self.protos[world].config(),
                    env_seed,
                    venv.info(k),
                )
                .map_err(|e| PpoError::Other(format!("sight, episode {episode}: {e}")))?;
            lap(&mut self.timings.sight, clock);
        }
        slot.episode = episode;
        slot.scenario = s;
        slot.traj = Trajectory::default();
        slot.ha.fill(0.0);
        slot.hc.fill(0.0);
        slot.last = NO_ACTION;
        slot.rsum = 0.0;
        slot.ret = 0.0;
        slot.psum = 0.0;
        slot.visible = 0;
        slot.steps = 0;
        slot.rng = Pcg64Mcg::seed_from_u64(derive_seed(derive_seed(seed, stream::ACTION), episode));
        slot.expert = (episode < self.cfg.demo_episodes).then(|| {
            let mut expert = PredictiveController::new(self.protos[world].config());
            expert.reset(env_seed);
            expert
        });
        slot.filter = estimator(self.cfg.inputs, self.protos[world].config());
        if let Some(f) = slot.filter.as_mut() {
            f.reset(env_seed);
        }
        slot.active = true;
        slot.done = false;
        slot.stopped = false;
        Ok(())
    }

    /// Trains until `cfg.episodes` episodes are done, calling `on_episode` for each finished
    /// episode and `on_segment` at each segment's end (where checkpoints are written).
    pub fn train(
        &mut self,
        on_episode: &mut dyn FnMut(&EpisodeRecord),
        on_segment: &mut dyn FnMut(&Trainer) -> Result<()>,
    ) -> Result<()> {
        self.cfg.validate()?;
        while self.episodes_done < self.cfg.episodes {
            self.segment(on_episode)?;
            on_segment(self)?;
        }
        Ok(())
    }

    /// Runs one segment: episodes up to the next multiple of `checkpoint_every` (or the
    /// end), all in-flight episodes finished, the pool cleared.
    pub fn segment(&mut self, on_episode: &mut dyn FnMut(&EpisodeRecord)) -> Result<()> {
        let began = Instant::now();
        let cfg = self.cfg.clone();
        let seg_end = cfg.episodes.min(self.episodes_done + cfg.checkpoint_every);
        // the episodes not yet started
        let mut episodes = self.episodes_done..seg_end;
        let n = cfg.envs.min((seg_end - episodes.start) as usize);
        let mut venv = VecEnv::with_worlds(self.protos.clone(), n, 0)?;
        let mut slots: Vec<Slot> = (0..n).map(|_| Slot::idle(cfg.hidden)).collect();
        for (k, slot) in slots.iter_mut().enumerate() {
            self.start(slot, k, &mut venv, episodes.start)?;
            episodes.start += 1;
        }
        let defer_critic = cfg.envs == 1 && cfg.memory;
        let mut batch = Batch::new(n, cfg.hidden, cfg.inputs.width(), defer_critic);
        let rule = Stepping {
            scale: cfg.obs_scale.map(|v| v as f32),
            width: cfg.inputs.width(),
            reward: TrainingReward::new(&cfg, self.world.base()),
            zero_h: vec![0.0f32; cfg.hidden],
            defer_critic,
            cfg,
        };
        let mut waiting: Vec<Trajectory> = Vec::new();
        let mut clock: u64 = 0;
        while slots.iter().any(|s| s.active) {
            let at = Instant::now();
            self.act(&rule, &mut slots, &mut batch, &venv);
            lap(&mut self.timings.act, at);
            let at = Instant::now();
            venv.step(
                &batch.actions,
                &mut StepBuffers {
                    observations: &mut batch.obs_out,
                    rewards: &mut batch.rewards,
                    truncated: &mut batch.truncated,
                    final_observations: None,
                },
            )?;
            lap(&mut self.timings.step, at);
            self.timings.env_steps += batch.active.len() as u64;
            self.look(&mut venv, &mut batch)?;
            let at = Instant::now();
            let mut stopped_now = false;
            for r in 0..batch.active.len() {
                let k = batch.active[r];
                stopped_now |= self.collect(&rule, &mut slots[k], venv.info(k), &mut batch, r);
            }
            lap(&mut self.timings.collect, at);
            let cfg = &rule.cfg;
            clock = if cfg.envs == 1 {
                u64::from(slots[0].steps)
            } else {
                clock + 1
            };
            let skip = cfg.envs == 1 && stopped_now;
            if clock.is_multiple_of(u64::from(cfg.update_every)) && !skip {
                let at = Instant::now();
                self.update_if_full(&rule, &mut slots, &waiting, &mut batch)?;
                lap(&mut self.timings.update, at);
                waiting.clear();
            }
            self.finish_episodes(
                cfg,
                &mut slots,
                &mut venv,
                &mut waiting,
                &mut episodes,
                on_episode,
            )?;
        }
        lap(&mut self.timings.total, began);
        Ok(())
    }

    /// The sight's observation of every active environment's new frame in place of the
    /// simulator's (nothing without a sight).
    fn look(&mut self, venv: &mut VecEnv, b: &mut Batch) -> Result<()> {
        let Some(sight) = self.sight.as_mut() else {
            return Ok(());
        };
        let clock = Instant::now();
        for &k in &b.active {
            b.obs_out[k] = sight
                .see(k, venv.info(k))
                .map_err(|e| PpoError::Other(format!("sight, environment {k}: {e}")))?
                .0;
        }
        lap(&mut self.timings.sight, clock);
        Ok(())
    }

    /// Chooses the actions of one lock-step: every active slot's input row and hidden
    /// states into the batch, one batched frozen forward, and an action per active slot
    /// from its own stream (HOLD for a slot whose last episode is over).
    fn act(&self, rule: &Stepping, slots: &mut [Slot], b: &mut Batch, venv: &VecEnv) {
        let (cfg, width) = (&rule.cfg, rule.width);
        let (h, l) = (cfg.hidden, cfg.seq_len);
        b.active.clear();
        b.active
            .extend((0..slots.len()).filter(|&k| slots[k].active));
        for (r, &k) in b.active.iter().enumerate() {
            let slot = &mut slots[k];
            if !cfg.memory {
                // the ablation without memory: every step starts from a zero state
                slot.ha.fill(0.0);
                slot.hc.fill(0.0);
            }
            if slot.traj.len().is_multiple_of(l) {
                slot.pre_ha.copy_from_slice(&slot.ha);
                slot.pre_hc.copy_from_slice(&slot.hc);
            }
            let estimate = observe(slot.filter.as_mut(), &slot.obs);
            b.rows[r] = input_row(cfg.inputs, &slot.obs, &rule.scale, slot.last, estimate);
            b.obs[r * width..(r + 1) * width].copy_from_slice(&b.rows[r][..width]);
            b.ha[r * h..(r + 1) * h].copy_from_slice(&slot.ha);
            b.hc[r * h..(r + 1) * h].copy_from_slice(&slot.hc);
        }
        let na = b.active.len();
        if rule.defer_critic {
            let (obs, ha) = (&b.obs[..na * width], &mut b.ha[..na * h]);
            self.frozen
                .act_batch(obs, ha, &mut b.scratch, &mut b.outs[..na]);
        } else {
            self.frozen.step_batch(
                &b.obs[..na * width],
                &mut b.ha[..na * h],
                &mut b.hc[..na * h],
                &mut b.scratch,
                &mut b.outs[..na],
            );
        }
        for (r, &k) in b.active.iter().enumerate() {
            let slot = &mut slots[k];
            slot.ha.copy_from_slice(&b.ha[r * h..(r + 1) * h]);
            if !rule.defer_critic {
                slot.hc.copy_from_slice(&b.hc[r * h..(r + 1) * h]);
            }
            let u: [f64; HEADS] = std::array::from_fn(|_| slot.rng.random::<f64>());
            b.chosen[k] = choose(&b.outs[r].log_probs, Some(u));
            if let Some(expert) = slot.expert.as_mut() {
                // a warm start's episode: the demonstrator acts on the same observation
                let shown = expert.act(&slot.obs, venv.info(k)).indices();
                b.chosen[k] = shown.unwrap_or([Action::MAX as u8; HEADS]);
            }
            b.actions[k] = Action::from_indices(b.chosen[k]);
            if let Some(f) = slot.filter.as_mut() {
                f.commit(&b.actions[k]);
            }
        }
        for (k, slot) in slots.iter().enumerate() {
            if !slot.active {
                b.actions[k] = Action::HOLD;
            }
        }
    }

    /// Takes the step of `slot` (row `r` of the batch, environment `b.active[r]`, whose
    /// step left `info`): the training reward and the counters, then the transition into
    /// its trajectory unless the r_sum rule stops the episode first (Algorithm 1); true
    /// when that rule stopped it.
    fn collect(
        &self,
        rule: &Stepping,
        slot: &mut Slot,
        info: &StepInfo,
        b: &mut Batch,
        r: usize,
    ) -> bool {
        let cfg = &rule.cfg;
        let k = b.active[r];
        let (row, out, a) = (b.rows[r], b.outs[r], b.chosen[k]);
        let t = slot.traj.len();
        let observation = Observation(b.obs_out[k]);
        slot.steps += 1;
        let r = rule
            .reward
            .reward(b.rewards[k], info.reward_p, &observation);
        slot.ret += r;
        slot.psum += info.teacher_p;
        slot.visible += u32::from(info.visible);
        slot.rsum = rsum_update(slot.rsum, r, cfg.rsum_pos_cap, cfg.rsum_neg_cap);
        let stopped = rsum_stops(slot.rsum, cfg.rsum_stop);
        if stopped {
            // Algorithm 1: break before the transition is collected. A deferred critic has
            // no value here, and needs none: a stopped episode's trajectory never enters
            // the one-environment pool (no point at this step, and `finish_episodes` pools
            // finished ones only for `envs > 1`); were it used, the NaN would stop the
            // update as a non-finite loss.
            slot.traj.bootstrap = if cfg.rsum_bootstrap { out.value } else { 0.0 };
            slot.traj.finished = true;
            slot.done = true;
            slot.stopped = true;
        } else {
            if t.is_multiple_of(cfg.seq_len) {
                // a deferred critic fills in its state when it values the chunk
                let hc = if rule.defer_critic {
                    Vec::new()
                } else {
                    slot.pre_hc.clone()
                };
                slot.traj.chunk_hidden.push((slot.pre_ha.clone(), hc));
            }
            slot.traj.obs.push(row);
            slot.traj.actions.push(a);
            slot.traj.rewards.push(r as f32);
            if !rule.defer_critic {
                slot.traj.values.push(out.value);
            }
            if b.truncated[k] || slot.steps >= cfg.max_steps {
                self.critic_values(rule, slot, b);
                // the next row's filter values: a copy of the filter fed the next observation
                let estimate = observe(slot.filter.clone().as_mut(), &observation);
                slot.traj.bootstrap =
                    self.bootstrap(rule, (&observation, estimate), a, &slot.hc, &mut b.scratch);
                slot.traj.finished = true;
                slot.done = true;
            }
        }
        slot.obs = observation;
        slot.last = a;
        stopped
    }

    /// The critic's value of the input row of `obs` (with the filter's values, if any)
    /// after the action `last`, from the critic state `hc` (a zero state without memory):
    /// an unfinished trajectory's bootstrap.
    fn bootstrap(
        &self,
        rule: &Stepping,
        (obs, estimate): (&Observation, Option<[f32; Inputs::ESTIMATE]>),
        last: [u8; HEADS],
        hc: &[f32],
        scratch: &mut PolicyScratch,
    ) -> f32 {
        let next = input_row(rule.cfg.inputs, obs, &rule.scale, last, estimate);
        let hc = if rule.cfg.memory {
            hc
        } else {
            &rule.zero_h[..]
        };
        self.frozen.peek_value(&next[..rule.width], hc, scratch)
    }

    /// A deferred critic's values of the slot's steps not yet valued, from its critic
    /// state (advanced past them), and its states at the chunk starts among them; nothing
    /// when the critic is not deferred or every step has its value.
    fn critic_values(&self, rule: &Stepping, slot: &mut Slot, b: &mut Batch) {
        let (t0, t1) = (slot.traj.values.len(), slot.traj.obs.len());
        if !rule.defer_critic || t0 == t1 {
            return;
        }
        let (w, l) = (rule.width, rule.cfg.seq_len);
        b.seq.clear();
        for row in &slot.traj.obs[t0..t1] {
            b.seq.extend_from_slice(&row[..w]);
        }
        b.values.clear();
        b.values.resize(t1 - t0, 0.0);
        let chunks = &mut slot.traj.chunk_hidden;
        let mut at_chunk = |i: usize, hc: &[f32]| {
            if (t0 + i).is_multiple_of(l) {
                chunks[(t0 + i) / l].1 = hc.to_vec();
            }
        };
        self.frozen.values(
            &b.seq,
            &mut slot.hc,
            &mut b.scratch,
            &mut b.values,
            &mut at_chunk,
        );
        slot.traj.values.extend_from_slice(&b.values);
    }

    /// An update point: when the pool (the waiting trajectories and the active slots')
    /// holds at least a minibatch, every unfinished trajectory is bootstrapped from the
    /// critic and the networks are updated.
    fn update_if_full(
        &mut self,
        rule: &Stepping,
        slots: &mut [Slot],
        waiting: &[Trajectory],
        b: &mut Batch,
    ) -> Result<()> {
        let size: usize = waiting.iter().map(Trajectory::len).sum::<usize>()
            + slots
                .iter()
                .filter(|s| s.active)
                .map(|s| s.traj.len())
                .sum::<usize>();
        if size >= rule.cfg.minibatch {
            for slot in slots.iter_mut().filter(|s| s.active) {
                self.critic_values(rule, slot, b);
            }
            for slot in slots.iter_mut().filter(|s| s.active && !s.done) {
                // the filter sees the observation at the next step; a copy sees it now
                let estimate = observe(slot.filter.clone().as_mut(), &slot.obs);
                slot.traj.bootstrap = self.bootstrap(
                    rule,
                    (&slot.obs, estimate),
                    slot.last,
                    &slot.hc,
                    &mut b.scratch,
                );
            }
            self.run_update(slots, waiting)?;
        }
        Ok(())
    }

    /// Logs the episode of every slot that finished one, pools its trajectory
    /// (`envs > 1`) and starts the next of `episodes` in the slot, or retires the slot
    /// when none is left.
    fn finish_episodes(
        &mut self,
        cfg: &TrainConfig,
        slots: &mut [Slot],
        venv: &mut VecEnv,
        waiting: &mut Vec<Trajectory>,
        episodes: &mut std::ops::Range<u64>,
        on_episode: &mut dyn FnMut(&EpisodeRecord),
    ) -> Result<()> {
        for (k, slot) in slots.iter_mut().enumerate() {
            if !(slot.active && slot.done) {
                continue;
            }
            let steps = slot.steps.max(1);
            let rec = EpisodeRecord {
                episode: slot.episode,
                scenario: cfg.scenarios[slot.scenario].clone(),
                steps: slot.steps,
                ret: slot.ret,
                rsum_stop: slot.stopped,
                mean_p: slot.psum / f64::from(steps),
                visible: f64::from(slot.visible) / f64::from(steps),
                updates: self.updates,
                policy_loss: self.last.policy_loss,
                value_loss: self.last.value_loss,
                entropy: self.last.entropy,
                approx_kl: self.last.approx_kl,
                clip_fraction: self.last.clip_fraction,
            };
            on_episode(&rec);
            self.log.push(rec);
            self.episodes_done += 1;
            let traj = std::mem::take(&mut slot.traj);
            if cfg.envs > 1 && !traj.is_empty() {
                waiting.push(traj);
            }
            match episodes.next() {
                Some(e) => self.start(slot, k, venv, e)?,
                None => slot.active = false,
            }
        }
        Ok(())
    }

    fn run_update(&mut self, slots: &[Slot], waiting: &[Trajectory]) -> Result<()> {
        let pool: Vec<&Trajectory> = waiting
            .iter()
            .chain(slots.iter().filter(|s| s.active).map(|s| &s.traj))
            .filter(|t| !t.is_empty())
            .collect();
        let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(
            derive_seed(self.cfg.seed, stream::UPDATE),
            self.update_points,
        ));
        let frac = if self.cfg.anneal_lr {
            1.0 - self.episodes_done as f64 / self.cfg.episodes.max(1) as f64
        } else {
            1.0
        };
        self.adam_actor.lr = self.cfg.lr_actor * frac.max(0.0);
        self.adam_critic.lr = self.cfg.lr_critic * frac.max(0.0);
        let (ac, aa, acr, cfg) = (
            &self.ac,
            &mut self.adam_actor,
            &mut self.adam_critic,
            &self.cfg,
        );
        let clone = self.episodes_done < cfg.demo_episodes;
        let stats =
            update_point(ac, (aa, acr), &pool, (cfg, clone), &mut rng).map_err(|e| match e {
                PpoError::NonFinite { what, .. } => PpoError::NonFinite {
                    what,
                    update: self.updates,
                    episode: self.episodes_done,
                },
                other => other,
            })?;
        self.update_points += 1;
        self.updates += stats.minibatches as u64;
        self.last = stats;
        self.frozen = FrozenPolicy::from_nets(&self.ac)?;
        Ok(())
    }
}
