//! The training configuration: every hyperparameter of Algorithm 1 and of the `--envs N`
//! lock-step form, loadable from TOML and validated. [`TrainConfig::paper`] is Algorithm 1
//! as printed; the defaults are the lock-step form (`docs/MODEL.md` §6).

use aerotrack_sim::geometry::Num;
use serde::{Deserialize, Serialize};

use crate::error::{PpoError, Result, invalid};

/// Everything a training run depends on (saved with every checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Root seed of the run: weights, scenarios, episodes, actions and minibatches derive
    /// from it.
    pub seed: u64,
    /// Episodes to train (the paper: 8,000).
    pub episodes: u64,
    /// Steps per episode at most (the paper: 400; ≤ the simulator's episode length).
    pub max_steps: u32,
    /// Environments in lock-step; 1 is Algorithm 1 exactly.
    pub envs: usize,
    /// Hidden width h (128, docs/MODEL.md §6).
    pub hidden: usize,
    /// Discount γ (the paper: 0.99).
    pub gamma: f64,
    /// GAE λ (the paper: 0.95).
    pub gae_lambda: f64,
    /// Surrogate clip ε (the paper: 0.2).
    pub clip: f64,
    /// Actor learning rate (the paper: 1e-4; default 5e-4, see [`TrainConfig::paper`]).
    pub lr_actor: f64,
    /// Critic learning rate (the paper: 2e-4; default 1e-3).
    pub lr_critic: f64,
    /// Adam β₁ (Adam's default 0.9).
    pub adam_beta1: f64,
    /// Adam β₂ (Adam's default 0.999).
    pub adam_beta2: f64,
    /// Adam ε (Adam's default 1e-8).
    pub adam_eps: f64,
    /// Minibatch size in samples (the paper: 256).
    pub minibatch: usize,
    /// Length of the replayed sequences (chunks) in steps; `minibatch / seq_len` chunks form
    /// a minibatch.
    pub seq_len: usize,
    /// Update period in steps (Algorithm 1: step % 50 == 0).
    pub update_every: u32,
    /// Minibatch updates at each update point (Algorithm 1: 2; default 4).
    pub updates_per_point: usize,
    /// Anneal both learning rates linearly to 0 over the run (by episodes done).
    pub anneal_lr: bool,
    /// Fixed scale of each observation entry before the networks ([x/w, y/h, z/z_max,
    /// area/(w·h), f]); see `docs/MODEL.md` §6.
    pub obs_scale: [f64; 5],
    /// Gradient-norm clip per network.
    pub max_grad_norm: f64,
    /// Entropy bonus coefficient of the actor's loss (the paper names none; default 0.003).
    pub entropy_coef: f64,
    /// Normalise advantages per minibatch.
    pub normalize_advantages: bool,
    /// r_sum accumulates min(cap, r) for r > 0 (Algorithm 1: 0.02).
    pub rsum_pos_cap: f64,
    /// r_sum accumulates max(−cap, r) for r ≤ 0 (Algorithm 1: 0.01).
    pub rsum_neg_cap: f64,
    /// The episode stops when r_sum falls below this (Algorithm 1: −2).
    pub rsum_stop: f64,
    /// Whether an r_sum stop bootstraps from the critic (a cut-off, not a terminal state).
    pub rsum_bootstrap: bool,
    /// The scenarios training episodes are drawn from (uniformly over the list, so a name
    /// listed twice is drawn twice as often).
    pub scenarios: Vec<String>,
    /// Episodes per segment: in-flight episodes finish, the pool is cleared and a checkpoint
    /// may be written at each segment's end.
    pub checkpoint_every: u64,
    /// Threads of an update: 1 steps the actor, then the critic; 2 or more steps them at
    /// once on two threads. Each network's arithmetic is single-threaded either way, so
    /// the results are the same bits.
    pub threads: usize,
    /// What the networks read each step: the paper's observation alone, or (ours) the
    /// observation and the action the agent took last (`docs/MODEL.md` §6).
    pub inputs: Inputs,
    /// The reward the agent is trained on: the simulator's (the paper's), or ours with the
    /// centring term in degrees (`docs/MODEL.md` §6). Evaluation always scores the paper's.
    pub reward: TrainReward,
    /// Weight of the centring term of [`TrainReward::Degrees`] (the paper's n is 0.1).
    pub centring_weight: f64,
    /// Scale θ of [`TrainReward::Degrees`]: the term is −w·e/(e + θ) for an observed centre
    /// e degrees off the optical axis, −w when the vehicle is not reported.
    pub centring_scale_deg: f64,
    /// Whether the reward keeps its recognition term m·p_t (false: the ablation without it).
    pub p_term: bool,
    /// Whether the recurrent state carries over between steps (false: the ablation without
    /// memory; the GRU block then sees a zero state at every step, a gated dense block of
    /// the same width).
    pub memory: bool,
    /// Ours: each training episode of a scenario with a signal cut has its cut drawn anew,
    /// its first step from 40, 60, …, 300 and its length from 5, 10, …, 40 steps
    /// (`train::CUT_STARTS`, `train::CUT_LENGTHS`); false keeps the scenario's own cut.
    pub random_cuts: bool,
    /// A warm start from demonstrations (a departure from the paper, issue 30): the first
    /// `demo_episodes` training episodes are acted by the `predictive` baseline on the
    /// agent's own observations, and their update points train the actor by behaviour
    /// cloning (the log-probability of the baseline's action, on the same replayed
    /// sequences, no entropy bonus) and the critic as always. 0: none. A multiple of
    /// `checkpoint_every`, so that a segment is all demonstrations or none.
    #[serde(skip_serializing_if = "is_zero")]
    pub demo_episodes: u64,
    /// With `random_cuts`, the cut's length is drawn from the longer set 5, 10, …, 40, 50,
    /// 65, 80, 100 steps (`train::LONG_CUT_LENGTHS`; a departure, issue 30) instead of
    /// 5, …, 40.
    #[serde(skip_serializing_if = "is_false")]
    pub long_cuts: bool,
}

/// Whether `n` is 0 (a field left at its default is not written, so configs from before
/// it existed keep their text).
#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// Whether `b` is false (as [`is_zero`]).
#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_false(b: &bool) -> bool {
    !*b
}

/// What the networks read each step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Inputs {
    /// The paper's s_t: the five observation entries, scaled by `obs_scale`.
    #[default]
    Observation,
    /// Ours: s_t and the four action values of the previous step, each divided by 2 (0 at
    /// an episode's start).
    ObservationAction,
    /// Ours with the line of sight filtered (a departure, issue 30): after s_t and the
    /// previous action, the four values of `crate::inputs::estimate_values` from a
    /// constant-velocity filter fed the same observations and the agent's own commands
    /// (`aerotrack_predictive::PredictiveController::estimate`).
    ObservationActionEstimate,
    /// The filtered line of sight without the previous action (the ablation
    /// `filter-no-prev-action` of the recovering agent's recipe): s_t and the filter's four
    /// values (9 inputs).
    ObservationEstimate,
}

impl Inputs {
    /// The widest input of any choice.
    pub const MAX: usize = 13;
    /// The values the filtered line of sight adds.
    pub const ESTIMATE: usize = 4;

    /// The input width.
    pub fn width(self) -> usize {
        let action = aerotrack_sim::Observation::DIM + aerotrack_sim::Action::AXES;
        match self {
            Inputs::Observation => aerotrack_sim::Observation::DIM,
            Inputs::ObservationAction => action,
            Inputs::ObservationActionEstimate => action + Self::ESTIMATE,
            Inputs::ObservationEstimate => aerotrack_sim::Observation::DIM + Self::ESTIMATE,
        }
    }

    /// Whether the inputs hold the previous action.
    pub fn has_action(self) -> bool {
        matches!(
            self,
            Inputs::ObservationAction | Inputs::ObservationActionEstimate
        )
    }

    /// Whether the inputs hold the filtered line of sight.
    pub fn has_estimate(self) -> bool {
        matches!(
            self,
            Inputs::ObservationActionEstimate | Inputs::ObservationEstimate
        )
    }
}

/// The training reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrainReward {
    /// The simulator's reward (§3.3): m·p_t − n·√((x/w)² + (y/h)²), −n when lost.
    #[default]
    Paper,
    /// Ours: m·p_t − w·e/(e + θ) with e the observed centre's angle off the optical axis
    /// in degrees, −w when lost.
    Degrees,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            episodes: 8_000,
            max_steps: 400,
            envs: 16,
            hidden: 128,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip: 0.2,
            // chosen (docs/MODEL.md §6): 5× the paper's rates, same ratio, for the
            // pooled form's fewer update points
            lr_actor: 5e-4,
            lr_critic: 1e-3,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            minibatch: 256,
            seq_len: 8,
            update_every: 50,
            updates_per_point: 4,
            anneal_lr: true,
            // chosen (docs/MODEL.md §6): x/w, y/h and the area fraction are small
            obs_scale: [10.0, 10.0, 1.0, 100.0, 1.0],
            max_grad_norm: 0.5,
            entropy_coef: 0.003,
            normalize_advantages: true,
            rsum_pos_cap: 0.02,
            rsum_neg_cap: 0.01,
            rsum_stop: -2.0,
            rsum_bootstrap: true,
            scenarios: default_scenarios(),
            checkpoint_every: 500,
            threads: 2,
            inputs: Inputs::Observation,
            reward: TrainReward::Paper,
            centring_weight: 0.1,
            centring_scale_deg: 0.25,
            p_term: true,
            memory: true,
            random_cuts: false,
            demo_episodes: 0,
            long_cuts: false,
        }
    }
}

impl TrainConfig {
    /// The paper's Algorithm 1 as printed (§3.3): one environment, lr 1e-4 (actor) and 2e-4
    /// (critic), two updates every 50 steps once the episode's D holds a 256-sample
    /// minibatch, no entropy bonus, no annealing, the observation unscaled; 8,000 episodes
    /// of ≤ 400 steps, γ 0.99, GAE λ 0.95, clip 0.2. What the paper leaves open (the
    /// replayed sequences' length, advantage normalisation, gradient clipping, the r_sum
    /// stop's bootstrap) is the default's, each choice in `docs/MODEL.md` §6.
    pub fn paper() -> Self {
        Self {
            envs: 1,
            lr_actor: 1e-4,
            lr_critic: 2e-4,
            updates_per_point: 2,
            entropy_coef: 0.0,
            anneal_lr: false,
            obs_scale: [1.0; 5],
            ..Self::default()
        }
    }
}

impl TrainConfig {
    /// Ours (`docs/MODEL.md` §6, "Ours"): the default run with the previous action among
    /// the inputs, the centring term of the reward in degrees, a third of the entropy
    /// bonus (0.001) and every robustness episode's signal cut drawn at random. Everything
    /// else is [`TrainConfig::default`], the paper's method in its lock-step form.
    pub fn ours() -> Self {
        Self {
            inputs: Inputs::ObservationAction,
            reward: TrainReward::Degrees,
            entropy_coef: 0.001,
            random_cuts: true,
            ..Self::default()
        }
    }
}

/// The seven stability scenarios once each and the robustness scenario three times (so
/// 3 episodes in 10 have the signal cut at [100, 120) and teach recovery; with it once, one
/// default run of two learned to search away from the vehicle after the cut).
pub fn default_scenarios() -> Vec<String> {
    let mut v: Vec<String> = aerotrack_sim::STABILITY_SCENARIOS
        .iter()
        .map(|s| s.to_string())
        .collect();
    for _ in 0..3 {
        v.push(aerotrack_sim::ROBUSTNESS_SCENARIO.to_string());
    }
    v
}

fn check_f(field: &str, v: f64, lo: f64, hi: f64, open_lo: bool) -> Result<()> {
    let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let b = if open_lo { "(" } else { "[" };
        Err(invalid(
            field,
            format!("in {b}{}, {}]", Num(lo), Num(hi)),
            Num(v),
        ))
    }
}

fn check_u(field: &str, v: u64, lo: u64, hi: u64) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(invalid(field, format!("in [{lo}, {hi}]"), v))
    }
}

impl TrainConfig {
    /// Parses TOML text (`path` names it in errors) and validates.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Self> {
        let cfg: Self = toml::from_str(text).map_err(|e| PpoError::Parse {
            path: path.to_string(),
            message: e.message().to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads and validates a TOML file.
    pub fn load(path: &std::path::Path) -> Result<Self> {
        let text = aerotrack_files::read_config(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::InvalidData {
                PpoError::Parse {
                    path: path.display().to_string(),
                    message: e.to_string(),
                }
            } else {
                crate::error::io(path, e)
            }
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// As TOML.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| PpoError::Other(format!("cannot write config: {e}")))
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_u("episodes", self.episodes, 1, 100_000_000)?;
        check_u("max_steps", u64::from(self.max_steps), 1, 400)?;
        check_u("envs", self.envs as u64, 1, 4096)?;
        check_u("hidden", self.hidden as u64, 1, 4096)?;
        check_f("gamma", self.gamma, 0.0, 1.0, false)?;
        check_f("gae_lambda", self.gae_lambda, 0.0, 1.0, false)?;
        check_f("clip", self.clip, 0.0, 1.0, true)?;
        check_f("lr_actor", self.lr_actor, 0.0, 1.0, true)?;
        check_f("lr_critic", self.lr_critic, 0.0, 1.0, true)?;
        check_f("adam_beta1", self.adam_beta1, 0.0, 0.999_999, false)?;
        check_f("adam_beta2", self.adam_beta2, 0.0, 0.999_999_9, false)?;
        check_f("adam_eps", self.adam_eps, 0.0, 1.0, true)?;
        check_u("minibatch", self.minibatch as u64, 1, 1 << 20)?;
        check_u("seq_len", self.seq_len as u64, 1, 400)?;
        if !self.minibatch.is_multiple_of(self.seq_len) {
            return Err(invalid(
                "minibatch",
                format!("a multiple of seq_len = {}", self.seq_len),
                self.minibatch,
            ));
        }
        check_u("update_every", u64::from(self.update_every), 1, 100_000)?;
        check_u("updates_per_point", self.updates_per_point as u64, 1, 1000)?;
        for (i, s) in self.obs_scale.iter().enumerate() {
            check_f(&format!("obs_scale[{i}]"), *s, 0.0, 1e6, true)?;
        }
        check_f("max_grad_norm", self.max_grad_norm, 0.0, 1e6, true)?;
        check_f("entropy_coef", self.entropy_coef, 0.0, 10.0, false)?;
        check_f("rsum_pos_cap", self.rsum_pos_cap, 0.0, 1e6, true)?;
        check_f("rsum_neg_cap", self.rsum_neg_cap, 0.0, 1e6, true)?;
        check_f("rsum_stop", self.rsum_stop, -1e9, 0.0, false)?;
        // the names are checked against the world the trainer runs in (`Trainer::new`)
        if self.scenarios.is_empty() {
            return Err(invalid("scenarios", "at least one scenario", "[]"));
        }
        check_u("checkpoint_every", self.checkpoint_every, 1, 100_000_000)?;
        check_u("threads", self.threads as u64, 1, 256)?;
        if self.demo_episodes > self.episodes
            || !self.demo_episodes.is_multiple_of(self.checkpoint_every)
        {
            return Err(invalid(
                "demo_episodes",
                format!(
                    "at most episodes = {} and a multiple of checkpoint_every = {}",
                    self.episodes, self.checkpoint_every
                ),
                self.demo_episodes,
            ));
        }
        if self.long_cuts && !self.random_cuts {
            return Err(invalid(
                "long_cuts",
                "false unless random_cuts is true (it lengthens the random cuts)",
                self.long_cuts,
            ));
        }
        check_f("centring_weight", self.centring_weight, 0.0, 1e3, false)?;
        check_f(
            "centring_scale_deg",
            self.centring_scale_deg,
            0.0,
            180.0,
            true,
        )?;
        if !self.memory && self.seq_len != 1 {
            return Err(invalid(
                "seq_len",
                "1 when memory = false (no state to replay)",
                self.seq_len,
            ));
        }
        Ok(())
    }
}
