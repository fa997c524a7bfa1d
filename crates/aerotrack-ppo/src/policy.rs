//! The frozen policy: the actor and the critic as [`FrozenNet`]s (the candle-free forward of
//! `aerotrack-kernels`), the four-head log-softmax, and action selection. Rollouts and the
//! [`crate::PpoController`] use it; the trainer rebuilds it from the candle weights after
//! each update, and it agrees with the candle forward to ≈ 1e-6 (tested to 1e-5).

use aerotrack_kernels::frozen::{FrozenNet, Scratch};
use aerotrack_kernels::math;

use crate::error::Result;
use crate::net::{CHOICES, HEADS};

/// Working memory for [`FrozenPolicy`]'s steps (up to its batch size), allocated once.
#[derive(Clone, Debug)]
pub struct PolicyScratch {
    net: Scratch,
    head_a: Vec<f32>,
    head_c: Vec<f32>,
    hp: Vec<f32>,
}

impl PolicyScratch {
    /// Scratch for width `hidden` and one sample at a time.
    pub fn new(hidden: usize) -> Self {
        Self::with_batch(hidden, 1)
    }

    /// Scratch for width `hidden` and batches of up to `batch` samples.
    pub fn with_batch(hidden: usize, batch: usize) -> Self {
        let b = batch.max(1);
        Self {
            net: Scratch::with_batch(hidden, b),
            head_a: vec![0.0; b * HEADS * CHOICES],
            head_c: vec![0.0; b],
            hp: vec![0.0; hidden],
        }
    }
}

/// Log-softmax of each head of five, in place on 20 logits, with the kernels' exponential
/// and libm's `logf` in plain Rust (the same bits on every machine, and the functions of
/// the update's `policy_terms`).
pub fn log_softmax_heads(logits: &mut [f32; HEADS * CHOICES]) {
    for head in logits.chunks_exact_mut(CHOICES) {
        let m = head.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let total: f32 = head.iter().map(|v| math::exp(v - m)).sum();
        let lse = m + libm::logf(total);
        for v in head.iter_mut() {
            *v -= lse;
        }
    }
}

/// The frozen actor and critic.
#[derive(Clone, Debug, PartialEq)]
pub struct FrozenPolicy {
    /// The policy.
    pub actor: FrozenNet,
    /// The value function.
    pub critic: FrozenNet,
}

/// The outcome of one frozen step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolicyOut {
    /// Log-probabilities, head-major (pitch, yaw, roll, zoom) × (−2..=2).
    pub log_probs: [f32; HEADS * CHOICES],
    /// The critic's value.
    pub value: f32,
}

impl FrozenPolicy {
    /// Frozen copies of both networks.
    pub fn from_nets(ac: &crate::net::ActorCritic) -> Result<Self> {
        Ok(Self {
            actor: ac.actor.frozen()?,
            critic: ac.critic.frozen()?,
        })
    }

    /// The hidden width.
    pub fn hidden(&self) -> usize {
        self.actor.hidden()
    }

    /// The input width (see [`crate::config::Inputs`]).
    pub fn input(&self) -> usize {
        self.actor.shape().input
    }

    /// Actor and critic on one input row (`self.input()` values); `ha`, `hc` are their
    /// hidden states (updated).
    pub fn step(
        &self,
        obs: &[f32],
        ha: &mut [f32],
        hc: &mut [f32],
        s: &mut PolicyScratch,
    ) -> PolicyOut {
        let mut log_probs = [0.0; HEADS * CHOICES];
        self.actor.step_rows(obs, ha, &mut s.net, &mut log_probs);
        log_softmax_heads(&mut log_probs);
        let mut v = [0.0];
        self.critic.step_rows(obs, hc, &mut s.net, &mut v);
        PolicyOut {
            log_probs,
            value: v[0],
        }
    }

    /// The actor alone on one observation (deployment needs no value): the log-probabilities,
    /// bitwise those of [`FrozenPolicy::step`], at half its cost.
    pub fn act(
        &self,
        obs: &[f32],
        ha: &mut [f32],
        s: &mut PolicyScratch,
    ) -> [f32; HEADS * CHOICES] {
        let mut log_probs = [0.0; HEADS * CHOICES];
        self.actor.step_rows(obs, ha, &mut s.net, &mut log_probs);
        log_softmax_heads(&mut log_probs);
        log_probs
    }

    /// Actor and critic on a batch of input rows laid out in one slice (≤ the scratch's
    /// batch, `self.input()` values a row): `ha`, `hc` hold the hidden states row by row
    /// (updated), `out[i]` receives sample i's result. Bitwise the same as
    /// [`FrozenPolicy::step`] per sample.
    pub fn step_batch(
        &self,
        obs: &[f32],
        ha: &mut [f32],
        hc: &mut [f32],
        s: &mut PolicyScratch,
        out: &mut [PolicyOut],
    ) {
        let b = obs.len() / self.input();
        let mut head_a = std::mem::take(&mut s.head_a);
        let mut head_c = std::mem::take(&mut s.head_c);
        self.actor.step_rows(obs, ha, &mut s.net, &mut head_a);
        self.critic.step_rows(obs, hc, &mut s.net, &mut head_c);
        for (i, o) in out.iter_mut().take(b).enumerate() {
            let mut lp = [0.0; HEADS * CHOICES];
            lp.copy_from_slice(&head_a[i * HEADS * CHOICES..(i + 1) * HEADS * CHOICES]);
            log_softmax_heads(&mut lp);
            *o = PolicyOut {
                log_probs: lp,
                value: head_c[i],
            };
        }
        s.head_a = head_a;
        s.head_c = head_c;
    }

    /// The actor alone on a batch of input rows: the log-probabilities of
    /// [`FrozenPolicy::step_batch`], bitwise, with every value left NaN, for a rollout
    /// whose critic runs later over the whole stretch at once ([`FrozenPolicy::values`]).
    pub fn act_batch(
        &self,
        obs: &[f32],
        ha: &mut [f32],
        s: &mut PolicyScratch,
        out: &mut [PolicyOut],
    ) {
        let b = obs.len() / self.input();
        let mut head_a = std::mem::take(&mut s.head_a);
        self.actor.step_rows(obs, ha, &mut s.net, &mut head_a);
        for (i, o) in out.iter_mut().take(b).enumerate() {
            let mut lp = [0.0; HEADS * CHOICES];
            lp.copy_from_slice(&head_a[i * HEADS * CHOICES..(i + 1) * HEADS * CHOICES]);
            log_softmax_heads(&mut lp);
            *o = PolicyOut {
                log_probs: lp,
                value: f32::NAN,
            };
        }
        s.head_a = head_a;
    }

    /// The critic over one sample's input rows in order (`self.input()` values a row) from
    /// the critic state `hc` (updated to the state after the last): `values[t]` is step
    /// t's value and `before(t, hc)` sees the state before it, bitwise what
    /// [`FrozenPolicy::step`] gives step by step. The scratch's batch is the block of
    /// steps whose input layers run together ([`FrozenNet::sequence`]).
    pub fn values(
        &self,
        rows: &[f32],
        hc: &mut [f32],
        s: &mut PolicyScratch,
        values: &mut [f32],
        before: &mut dyn FnMut(usize, &[f32]),
    ) {
        self.critic.sequence(rows, hc, &mut s.net, values, before);
    }

    /// The critic alone on one observation, leaving `hc` untouched (a bootstrap value).
    pub fn peek_value(&self, obs: &[f32], hc: &[f32], s: &mut PolicyScratch) -> f32 {
        let mut h = std::mem::take(&mut s.hp);
        h.copy_from_slice(hc);
        let mut v = [0.0];
        self.critic.step_rows(obs, &mut h, &mut s.net, &mut v);
        s.hp = h;
        v[0]
    }
}

/// The action indices 0..5 per head (see [`aerotrack_sim::Action::from_indices`]), greedy
/// (`u = None`) or sampled from four uniforms.
pub fn choose(log_probs: &[f32; HEADS * CHOICES], u: Option<[f64; HEADS]>) -> [u8; HEADS] {
    let mut a = [0u8; HEADS];
    for (k, head) in log_probs.chunks_exact(CHOICES).enumerate() {
        let pick = match u {
            None => {
                let mut best = 0;
                for (i, v) in head.iter().enumerate() {
                    if *v > head[best] {
                        best = i;
                    }
                }
                best
            }
            Some(u) => {
                let mut c = 0.0f64;
                let mut pick = CHOICES - 1;
                for (i, v) in head.iter().enumerate() {
                    c += f64::from(math::exp(*v));
                    if u[k] < c {
                        pick = i;
                        break;
                    }
                }
                pick
            }
        };
        // below CHOICES = 5, so the index fits
        a[k] = pick as u8;
    }
    a
}

/// The summed log-probability of the chosen indices.
pub fn log_prob_of(log_probs: &[f32; HEADS * CHOICES], a: &[u8; HEADS]) -> f32 {
    a.iter()
        .enumerate()
        .map(|(k, &i)| log_probs[k * CHOICES + usize::from(i)])
        .sum()
}
