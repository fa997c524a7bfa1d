//! N environments stepped together, writing into buffers the caller owns.
//!
//! This is the one vector environment: the trainer steps its lock-step episodes with it
//! (resetting each environment itself, into any of several worlds), and a binding exposes
//! it with its own auto-reset rule. Each environment is independent and owns its random
//! streams, so the results are those of N separate [`Env`]s, whatever the thread count. A
//! step writes each environment's observation, reward and time-limit flag into the
//! caller's [`StepBuffers`] (no copy of results per batch); the ground truth stays in the
//! environments, read with [`VecEnv::info`]. With `threads > 1` the environments are cut
//! into contiguous shards stepped on a pool of their own; between batches its threads
//! sleep, so no core spins while the caller works.

use std::sync::Arc;

use rayon::prelude::*;

use crate::config::ValidConfig;
use crate::env::Env;
use crate::error::{Result, SimError, invalid};
use crate::seed::derive_seed;
use crate::types::{Action, Observation, Recognizer};

/// What happens when an environment's episode reaches its time limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AutoReset {
    /// Nothing: the caller resets it ([`VecEnv::reset_env`]); until then it steps on past
    /// the limit. The trainer's mode (it stops episodes early and picks each one's world).
    #[default]
    Off,
    /// The next step resets it instead of stepping: that step ignores its action and
    /// reports the first observation of the next episode with reward 0 and no time limit
    /// (Gymnasium's `NEXT_STEP`).
    NextStep,
    /// The step that reaches the limit resets it at once: it reports the reward and the
    /// limit of the last transition, the next episode's first observation in
    /// `observations`, and the last one in `final_observations` (Gymnasium's `SAME_STEP`,
    /// what Stable-Baselines3 expects).
    SameStep,
}

/// The caller's output buffers of one [`VecEnv::step`], one row per environment.
#[derive(Debug)]
pub struct StepBuffers<'a> {
    /// s_{t+1} of each environment (the paper's five values).
    pub observations: &'a mut [[f64; 5]],
    /// r_t of each environment.
    pub rewards: &'a mut [f64],
    /// Whether each environment's episode reached its time limit in this step.
    pub truncated: &'a mut [bool],
    /// With [`AutoReset::SameStep`], the last observation of each episode that ended in
    /// this step (other rows are left as they were); ignored otherwise.
    pub final_observations: Option<&'a mut [[f64; 5]]>,
}

/// One environment and the state the auto-reset needs.
#[derive(Clone, Debug)]
struct Slot {
    env: Env,
    episode: u64,
    ended: bool,
}

/// A contiguous run of environments and their rows of the buffers.
struct Shard<'a> {
    first: usize,
    slots: &'a mut [Slot],
    actions: &'a [Action],
    observations: &'a mut [[f64; 5]],
    rewards: &'a mut [f64],
    truncated: &'a mut [bool],
    finals: Option<&'a mut [[f64; 5]]>,
}

impl Shard<'_> {
    fn run(&mut self, root: u64, mode: AutoReset) {
        // A step in four passes over the shard (see `Env::move_vehicle`); an environment
        // that the next-step rule resets skips the first three.
        let resets = |slot: &Slot| mode == AutoReset::NextStep && slot.ended;
        for (slot, action) in self.slots.iter_mut().zip(self.actions) {
            if !resets(slot) {
                slot.env.move_vehicle(action);
            }
        }
        for slot in self.slots.iter_mut() {
            if !resets(slot) {
                slot.env.move_uav();
            }
        }
        for slot in self.slots.iter_mut() {
            if !resets(slot) {
                slot.env.observe_geometry();
            }
        }
        for (k, slot) in self.slots.iter_mut().enumerate() {
            let index = self.first + k;
            if mode == AutoReset::NextStep && slot.ended {
                slot.episode += 1;
                let obs = slot
                    .env
                    .reset(VecEnv::episode_seed(root, index, slot.episode));
                slot.ended = false;
                self.observations[k] = obs.0;
                self.rewards[k] = 0.0;
                self.truncated[k] = false;
                continue;
            }
            let (observation, reward, truncated) = slot.env.observe_report();
            self.rewards[k] = reward;
            self.truncated[k] = truncated;
            self.observations[k] = observation.0;
            match mode {
                AutoReset::Off => {}
                AutoReset::NextStep => slot.ended = truncated,
                AutoReset::SameStep if truncated => {
                    if let Some(f) = self.finals.as_deref_mut() {
                        f[k] = observation.0;
                    }
                    slot.episode += 1;
                    let obs = slot
                        .env
                        .reset(VecEnv::episode_seed(root, index, slot.episode));
                    self.observations[k] = obs.0;
                }
                AutoReset::SameStep => {}
            }
        }
    }
}

/// N environments in lock-step.
pub struct VecEnv {
    protos: Vec<Env>,
    slots: Vec<Slot>,
    root: u64,
    autoreset: AutoReset,
    pool: Option<rayon::ThreadPool>,
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("len", &self.slots.len())
            .field("worlds", &self.protos.len())
            .field("threads", &self.threads())
            .field("root", &self.root)
            .field("autoreset", &self.autoreset)
            .finish_non_exhaustive()
    }
}

impl VecEnv {
    /// `n` environments of `config` (reward from the teacher), each at its episode 0 of
    /// [`VecEnv::episode_seed`] under `root`, stepped on the caller's thread, no
    /// auto-reset.
    ///
    /// # Errors
    /// [`SimError::Invalid`] for `n` = 0.
    pub fn new(config: &ValidConfig, n: usize, root: u64) -> Result<Self> {
        Self::with_worlds(vec![Env::new(config)], n, root)
    }

    /// As [`VecEnv::new`] with the reward's p_t from `recognizer`.
    ///
    /// # Errors
    /// As [`VecEnv::new`].
    pub fn with_recognizer(
        config: &ValidConfig,
        n: usize,
        root: u64,
        recognizer: Arc<dyn Recognizer>,
    ) -> Result<Self> {
        Self::with_worlds(vec![Env::with_recognizer(config, recognizer)], n, root)
    }

    /// `n` environments that [`VecEnv::reset_env`] can put into any of `worlds` (an
    /// environment of each, e.g. one per scenario); all start in world 0 at episode 0.
    ///
    /// # Errors
    /// [`SimError::Invalid`] for `n` = 0 or no world.
    pub fn with_worlds(worlds: Vec<Env>, n: usize, root: u64) -> Result<Self> {
        if n == 0 {
            return Err(invalid("envs", "at least 1", n));
        }
        let Some(first) = worlds.first() else {
            return Err(invalid("worlds", "at least 1", 0));
        };
        let slot = Slot {
            env: first.clone(),
            episode: 0,
            ended: false,
        };
        let mut v = Self {
            slots: vec![slot; n],
            protos: worlds,
            root,
            autoreset: AutoReset::Off,
            pool: None,
        };
        v.reset_all();
        Ok(v)
    }

    /// Steps on `threads` threads (1 = the caller's thread only); the results do not
    /// depend on it.
    ///
    /// # Errors
    /// [`SimError::Invalid`] outside [1, 1024]; [`SimError::Model`] when the threads cannot
    /// start.
    pub fn with_threads(mut self, threads: usize) -> Result<Self> {
        if !(1..=1024).contains(&threads) {
            return Err(invalid("threads", "in [1, 1024]", threads));
        }
        self.pool = if threads == 1 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|k| format!("vec-env-{k}"))
                    .build()
                    .map_err(|e| SimError::Model(format!("cannot start {threads} threads: {e}")))?,
            )
        };
        Ok(self)
    }

    /// Resets ended episodes by `mode` from now on.
    pub fn with_autoreset(mut self, mode: AutoReset) -> Self {
        self.autoreset = mode;
        self
    }

    /// The seed of episode `episode` of environment `index` under `root`.
    pub fn episode_seed(root: u64, index: usize, episode: u64) -> u64 {
        derive_seed(derive_seed(root, index as u64), episode)
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Always false: a `VecEnv` has at least one environment.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The threads a step uses.
    pub fn threads(&self) -> usize {
        self.pool
            .as_ref()
            .map_or(1, rayon::ThreadPool::current_num_threads)
    }

    /// The auto-reset rule.
    pub fn autoreset(&self) -> AutoReset {
        self.autoreset
    }

    /// Environment `index`.
    ///
    /// # Panics
    /// When `index >= self.len()`.
    pub fn env(&self, index: usize) -> &Env {
        &self.slots[index].env
    }

    /// The latest ground truth of environment `index` ([`Env::info`]).
    ///
    /// # Panics
    /// When `index >= self.len()`.
    pub fn info(&self, index: usize) -> &crate::types::StepInfo {
        self.slots[index].env.info()
    }

    /// Puts environment `index` into world `world` (an index into the worlds it was built
    /// with) at a new episode of `seed`, and returns its first observation.
    ///
    /// # Errors
    /// [`SimError::Invalid`] for an index out of range.
    pub fn reset_env(&mut self, index: usize, world: usize, seed: u64) -> Result<Observation> {
        let n = self.slots.len();
        let proto = self
            .protos
            .get(world)
            .ok_or_else(|| invalid("world", &format!("below {}", self.protos.len()), world))?;
        let slot = self
            .slots
            .get_mut(index)
            .ok_or_else(|| invalid("index", &format!("below {n}"), index))?;
        slot.env = proto.clone();
        slot.ended = false;
        Ok(slot.env.reset(seed))
    }

    /// Restarts every environment at its episode 0 ([`VecEnv::episode_seed`]) in its
    /// current world and writes the first observations into `observations` (one row per
    /// environment).
    ///
    /// # Errors
    /// [`SimError::Invalid`] when `observations` has the wrong length.
    pub fn reset(&mut self, observations: &mut [[f64; 5]]) -> Result<()> {
        check_len("observations", observations.len(), self.slots.len())?;
        self.reset_all();
        for (o, s) in observations.iter_mut().zip(&self.slots) {
            *o = s.env.observation().0;
        }
        Ok(())
    }

    fn reset_all(&mut self) {
        let root = self.root;
        for (i, s) in self.slots.iter_mut().enumerate() {
            s.episode = 0;
            s.ended = false;
            s.env.reset(Self::episode_seed(root, i, 0));
        }
    }

    /// Steps every environment with its action (one per environment), applying the
    /// auto-reset rule, and writes the outcome into `out`.
    ///
    /// # Errors
    /// [`SimError::Invalid`] when `actions` or a buffer has the wrong length (nothing is
    /// stepped then).
    pub fn step(&mut self, actions: &[Action], out: &mut StepBuffers<'_>) -> Result<()> {
        let n = self.slots.len();
        check_len("actions", actions.len(), n)?;
        check_len("observations", out.observations.len(), n)?;
        check_len("rewards", out.rewards.len(), n)?;
        check_len("truncated", out.truncated.len(), n)?;
        if let Some(f) = out.final_observations.as_deref() {
            check_len("final_observations", f.len(), n)?;
        }
        let (root, mode) = (self.root, self.autoreset);
        let shards = match &self.pool {
            None => 1,
            Some(p) => p.current_num_threads().min(n),
        };
        let mut parts = Vec::with_capacity(shards);
        let (mut slots, mut acts) = (&mut self.slots[..], actions);
        let (mut obs, mut rew, mut trunc) = (
            &mut out.observations[..],
            &mut out.rewards[..],
            &mut out.truncated[..],
        );
        let mut finals = out.final_observations.as_deref_mut();
        let mut first = 0;
        for s in 0..shards {
            let len = (s + 1) * n / shards - s * n / shards;
            let (a, b) = std::mem::take(&mut slots).split_at_mut(len);
            slots = b;
            let (aa, ab) = acts.split_at(len);
            acts = ab;
            let (oa, ob) = std::mem::take(&mut obs).split_at_mut(len);
            obs = ob;
            let (ra, rb) = std::mem::take(&mut rew).split_at_mut(len);
            rew = rb;
            let (ta, tb) = std::mem::take(&mut trunc).split_at_mut(len);
            trunc = tb;
            let fa = match finals.take() {
                Some(f) => {
                    let (fa, fb) = f.split_at_mut(len);
                    finals = Some(fb);
                    Some(fa)
                }
                None => None,
            };
            parts.push(Shard {
                first,
                slots: a,
                actions: aa,
                observations: oa,
                rewards: ra,
                truncated: ta,
                finals: fa,
            });
            first += len;
        }
        match &self.pool {
            Some(pool) if parts.len() > 1 => {
                pool.install(|| parts.par_iter_mut().for_each(|p| p.run(root, mode)));
            }
            _ => parts.iter_mut().for_each(|p| p.run(root, mode)),
        }
        Ok(())
    }
}

fn check_len(field: &str, got: usize, n: usize) -> Result<()> {
    if got == n {
        Ok(())
    } else {
        Err(invalid(
            field,
            &format!("one row per environment ({n})"),
            format!("{got} rows"),
        ))
    }
}
