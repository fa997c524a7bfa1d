//! N environments stepped together, writing into buffers the caller owns.
//!
//! This is the one vector environment: the trainer steps its lock-step episodes with it
//! (resetting each environment itself, into any of several worlds), and a binding exposes
//! it with its own auto-reset rule. Each environment is independent and owns its random
//! streams, so the results are those of N separate [`Env`]s, whatever the thread count. A
//! step writes each environment's observation, reward and time-limit flag into the
//! caller's [`StepBuffers`]; the ground truth stays in the environments, read with
//! [`VecEnv::info`].
//!
//! With `threads > 1` the environments are cut into that many contiguous parts (at most one
//! per environment): the caller's thread steps the first, straight into the caller's
//! buffers, and each of `threads − 1` worker threads of the `VecEnv`'s own steps one other.
//! A worker's part travels to it and back with its own copy of the part's actions and
//! output rows, which the step copies in and out. After handing its part back, a worker
//! spins for at most 50 µs waiting for the next batch and then sleeps; the caller, done
//! with its own part, spins for at most 50 µs waiting for a worker and then sleeps. So
//! back-to-back batches pay no wake-up (24–40 µs for a thread asleep for 100 µs on the
//! 2-core KVM guest of `docs/PERFORMANCE.md`), and once the caller has spent longer than
//! 50 µs between batches its workers are asleep: no core spins while the caller works
//! beyond that, and the next batch pays one wake-up.

use std::sync::Arc;

use crate::config::ValidConfig;
use crate::env::Env;
use crate::error::{Result, SimError, invalid};
use crate::handoff::Worker;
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

/// A contiguous run of environments, from `first` on. A part stepped by a worker travels
/// to it with its own copy of the actions and its own output rows (`io`), which the caller
/// copies in and out: the worker owns everything it touches.
#[derive(Debug, Default)]
struct Part {
    first: usize,
    slots: Vec<Slot>,
    io: PartIo,
}

/// A worker part's inputs and outputs for one step.
#[derive(Debug, Default)]
struct PartIo {
    root: u64,
    mode: AutoReset,
    actions: Vec<Action>,
    observations: Vec<[f64; 5]>,
    rewards: Vec<f64>,
    truncated: Vec<bool>,
    /// Written only where a same-step reset ended an episode.
    finals: Vec<[f64; 5]>,
}

/// A worker's job: step its part into the part's own rows.
fn step_part(part: &mut Part) {
    let io = &mut part.io;
    let finals = (io.mode == AutoReset::SameStep).then_some(&mut io.finals[..]);
    Shard {
        first: part.first,
        slots: &mut part.slots,
        actions: &io.actions,
        observations: &mut io.observations,
        rewards: &mut io.rewards,
        truncated: &mut io.truncated,
        finals,
    }
    .run(io.root, io.mode);
}

/// N environments in lock-step.
pub struct VecEnv {
    protos: Vec<Env>,
    /// The environments in `parts.len()` contiguous parts: part 0 is stepped on the
    /// caller's thread, part s > 0 on `workers[s - 1]`.
    parts: Vec<Part>,
    len: usize,
    root: u64,
    autoreset: AutoReset,
    threads: usize,
    workers: Vec<Worker<Part>>,
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("len", &self.len)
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
            parts: vec![Part {
                first: 0,
                slots: vec![slot; n],
                io: PartIo::default(),
            }],
            len: n,
            protos: worlds,
            root,
            autoreset: AutoReset::Off,
            threads: 1,
            workers: Vec::new(),
        };
        v.reset_all();
        Ok(v)
    }

    /// Steps on `threads` threads: the caller's and `threads − 1` workers of its own, or
    /// one thread per environment when there are fewer environments (1 = the caller's
    /// thread only). The results do not depend on it.
    ///
    /// # Errors
    /// [`SimError::Invalid`] outside [1, 1024]; [`SimError::Model`] when the threads cannot
    /// start.
    pub fn with_threads(mut self, threads: usize) -> Result<Self> {
        if !(1..=1024).contains(&threads) {
            return Err(invalid("threads", "in [1, 1024]", threads));
        }
        // Stop the old workers first, then cut the environments anew.
        self.workers.clear();
        let mut slots: Vec<Slot> = Vec::with_capacity(self.len);
        for p in self.parts.drain(..) {
            slots.extend(p.slots);
        }
        let n = self.len;
        let k = threads.min(n);
        let mut parts: Vec<Part> = (0..k)
            .rev()
            .map(|s| Part {
                first: s * n / k,
                slots: slots.split_off(s * n / k),
                io: PartIo::default(),
            })
            .collect();
        parts.reverse();
        self.parts = parts;
        self.threads = threads;
        for s in 1..k {
            let w = Worker::spawn(format!("vec-env-{s}"), step_part)
                .map_err(|e| SimError::Model(format!("cannot start {threads} threads: {e}")))?;
            self.workers.push(w);
        }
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
        self.len
    }

    /// Always false: a `VecEnv` has at least one environment.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The threads a step uses, as set by [`VecEnv::with_threads`] (a step uses at most
    /// one per environment).
    pub fn threads(&self) -> usize {
        self.threads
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
        &self.slot(index).env
    }

    /// Environment `index`'s slot; panics when `index >= self.len()`.
    fn slot(&self, index: usize) -> &Slot {
        let p = &self.parts[self.parts.partition_point(|p| p.first <= index) - 1];
        &p.slots[index - p.first]
    }

    /// The latest ground truth of environment `index` ([`Env::info`]).
    ///
    /// # Panics
    /// When `index >= self.len()`.
    pub fn info(&self, index: usize) -> &crate::types::StepInfo {
        self.slot(index).env.info()
    }

    /// Puts environment `index` into world `world` (an index into the worlds it was built
    /// with) at a new episode of `seed`, and returns its first observation.
    ///
    /// # Errors
    /// [`SimError::Invalid`] for an index out of range.
    pub fn reset_env(&mut self, index: usize, world: usize, seed: u64) -> Result<Observation> {
        let n = self.len;
        let proto = self
            .protos
            .get(world)
            .ok_or_else(|| invalid("world", &format!("below {}", self.protos.len()), world))?;
        if index >= n {
            return Err(invalid("index", &format!("below {n}"), index));
        }
        let p = self.parts.partition_point(|p| p.first <= index) - 1;
        let part = &mut self.parts[p];
        let slot = &mut part.slots[index - part.first];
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
        check_len("observations", observations.len(), self.len)?;
        self.reset_all();
        let slots = self.parts.iter().flat_map(|p| &p.slots);
        for (o, s) in observations.iter_mut().zip(slots) {
            *o = s.env.observation().0;
        }
        Ok(())
    }

    fn reset_all(&mut self) {
        let root = self.root;
        for p in &mut self.parts {
            for (k, s) in p.slots.iter_mut().enumerate() {
                s.episode = 0;
                s.ended = false;
                s.env.reset(Self::episode_seed(root, p.first + k, 0));
            }
        }
    }

    /// Steps every environment with its action (one per environment), applying the
    /// auto-reset rule, and writes the outcome into `out`.
    ///
    /// # Errors
    /// [`SimError::Invalid`] when `actions` or a buffer has the wrong length (nothing is
    /// stepped then).
    pub fn step(&mut self, actions: &[Action], out: &mut StepBuffers<'_>) -> Result<()> {
        let n = self.len;
        check_len("actions", actions.len(), n)?;
        check_len("observations", out.observations.len(), n)?;
        check_len("rewards", out.rewards.len(), n)?;
        check_len("truncated", out.truncated.len(), n)?;
        if let Some(f) = out.final_observations.as_deref() {
            check_len("final_observations", f.len(), n)?;
        }
        let (root, mode) = (self.root, self.autoreset);
        // Hand each worker its part with a copy of its actions (it starts at once if it is
        // still spinning after the last batch), step part 0 here, then collect the parts in
        // order and copy their rows out.
        for (part, worker) in self.parts[1..].iter_mut().zip(&self.workers) {
            let mut job = std::mem::take(part);
            let (lo, hi) = (job.first, job.first + job.slots.len());
            let io = &mut job.io;
            io.root = root;
            io.mode = mode;
            io.actions.clear();
            io.actions.extend_from_slice(&actions[lo..hi]);
            let rows = hi - lo;
            io.observations.resize(rows, [0.0; 5]);
            io.rewards.resize(rows, 0.0);
            io.truncated.resize(rows, false);
            io.finals
                .resize(if mode == AutoReset::SameStep { rows } else { 0 }, [0.0; 5]);
            worker.post(job);
        }
        let own = &mut self.parts[0];
        let len = own.slots.len();
        let mine = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            Shard {
                first: 0,
                slots: &mut own.slots,
                actions: &actions[..len],
                observations: &mut out.observations[..len],
                rewards: &mut out.rewards[..len],
                truncated: &mut out.truncated[..len],
                finals: out.final_observations.as_deref_mut().map(|f| &mut f[..len]),
            }
            .run(root, mode);
        }));
        let mut panic = mine.err();
        let mut lost = false;
        for (part, worker) in self.parts[1..].iter_mut().zip(&self.workers) {
            let (job, p) = worker.collect();
            panic = panic.or(p);
            let Some(job) = job else {
                lost = true;
                continue;
            };
            *part = job;
            let (lo, hi) = (part.first, part.first + part.slots.len());
            let io = &part.io;
            out.observations[lo..hi].copy_from_slice(&io.observations);
            out.rewards[lo..hi].copy_from_slice(&io.rewards);
            out.truncated[lo..hi].copy_from_slice(&io.truncated);
            if let (AutoReset::SameStep, Some(f)) = (mode, out.final_observations.as_deref_mut()) {
                for ((row, &t), fin) in f[lo..hi].iter_mut().zip(&io.truncated).zip(&io.finals) {
                    if t {
                        *row = *fin;
                    }
                }
            }
        }
        if let Some(p) = panic {
            std::panic::resume_unwind(p);
        }
        if lost {
            return Err(SimError::Model(
                "a vector environment's worker lost its environments".into(),
            ));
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
