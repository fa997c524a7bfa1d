//! The replay buffer of recurrent trajectories and one PPO update point: GAE over the
//! pooled episodes, minibatches of sequences replayed from their stored initial hidden
//! states (the CleanRL recurrent scheme), the clipped surrogate for the actor and the value
//! loss for the critic, each with its own Adam.

use std::collections::{HashMap, HashSet};

use candle_core::{Device, Tensor};
use rand::Rng;

use crate::config::TrainConfig;
use crate::error::{PpoError, Result};
use crate::inputs::InputRow;
use crate::net::{ActorCritic, CHOICES, HEADS};
use aerotrack_kernels::Adam;

/// One episode's trajectory D (Algorithm 1), with the hidden states at each chunk start.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// The input rows (`crate::inputs::input_row`, as wide as the run's inputs).
    pub obs: Vec<InputRow>,
    /// Action indices 0..5 per head.
    pub actions: Vec<[u8; HEADS]>,
    /// r_t.
    pub rewards: Vec<f32>,
    /// V(s_t) from the rollout's critic.
    pub values: Vec<f32>,
    /// (actor, critic) hidden states before s_t for t = 0, L, 2L, …
    pub chunk_hidden: Vec<(Vec<f32>, Vec<f32>)>,
    /// The value after the last reward: set when the episode ended (0 for a terminal stop),
    /// or peeked from the critic for an episode still running.
    pub bootstrap: f32,
    /// Whether the episode has ended.
    pub finished: bool,
}

impl Trajectory {
    /// Number of stored transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }
    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }
}

/// What one update point measured (means over its minibatch updates).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// Clipped-surrogate loss (negated objective, entropy bonus included).
    pub policy_loss: f64,
    /// ½ MSE of the critic.
    pub value_loss: f64,
    /// Mean entropy of the policy (summed over the four heads).
    pub entropy: f64,
    /// Approximate KL, mean of (ρ − 1) − ln ρ.
    pub approx_kl: f64,
    /// Share of samples with |ρ − 1| > ε.
    pub clip_fraction: f64,
    /// max |ρ − 1| on the first minibatch (0 exactly: its θ_old is the forward pass it
    /// differentiates, which the replay makes bitwise deterministic).
    pub first_ratio_dev: f64,
    /// Samples in the pool.
    pub pool: usize,
    /// Minibatch updates done.
    pub minibatches: usize,
}

/// A minibatch of sequences as tensors.
struct Batch {
    obs: Tensor,
    ha: Tensor,
    hc: Tensor,
    actions: Tensor,
    mask: Vec<f32>,
    mask_t: Tensor,
    adv: Tensor,
    ret: Tensor,
    count: f32,
}

fn build_batch(
    pool: &[&Trajectory],
    chunks: &[(usize, usize)],
    adv: &[Vec<f32>],
    ret: &[Vec<f32>],
    cfg: &TrainConfig,
    hidden: usize,
) -> Result<Batch> {
    let (b, l, w) = (chunks.len(), cfg.seq_len, cfg.inputs.width());
    let mut obs = vec![0.0f32; b * l * w];
    let mut acts = vec![0u32; b * l * HEADS];
    let mut mask = vec![0.0f32; b * l];
    let mut a = vec![0.0f32; b * l];
    let mut r = vec![0.0f32; b * l];
    let mut ha = Vec::with_capacity(b * hidden);
    let mut hc = Vec::with_capacity(b * hidden);
    for (i, &(e, c)) in chunks.iter().enumerate() {
        let tr = pool[e];
        let start = c * l;
        let end = (start + l).min(tr.len());
        for (k, t) in (start..end).enumerate() {
            let s = i * l + k;
            obs[s * w..(s + 1) * w].copy_from_slice(&tr.obs[t][..w]);
            for h in 0..HEADS {
                acts[s * HEADS + h] = u32::from(tr.actions[t][h]);
            }
            mask[s] = 1.0;
            a[s] = adv[e][t];
            r[s] = ret[e][t];
        }
        ha.extend_from_slice(&tr.chunk_hidden[c].0);
        hc.extend_from_slice(&tr.chunk_hidden[c].1);
    }
    let count: f32 = mask.iter().sum();
    if cfg.normalize_advantages && count > 1.0 {
        let mean = a.iter().zip(&mask).map(|(x, m)| x * m).sum::<f32>() / count;
        let var = a
            .iter()
            .zip(&mask)
            .map(|(x, m)| m * (x - mean) * (x - mean))
            .sum::<f32>()
            / (count - 1.0);
        let sd = var.sqrt() + 1e-8;
        for (x, m) in a.iter_mut().zip(&mask) {
            *x = m * (*x - mean) / sd;
        }
    }
    let dev = Device::Cpu;
    Ok(Batch {
        obs: Tensor::from_vec(obs, (b, l, w), &dev)?,
        ha: Tensor::from_vec(ha, (b, hidden), &dev)?,
        hc: Tensor::from_vec(hc, (b, hidden), &dev)?,
        actions: Tensor::from_vec(acts, (b * l, HEADS), &dev)?,
        mask_t: Tensor::from_vec(mask.clone(), b * l, &dev)?,
        mask,
        adv: Tensor::from_vec(a, b * l, &dev)?,
        ret: Tensor::from_vec(r, b * l, &dev)?,
        count,
    })
}

/// Summed log-probabilities of the taken actions `(N)` and entropies `(N)` of the actor on
/// a batch.
fn actor_eval(ac: &ActorCritic, batch: &Batch) -> Result<(Tensor, Tensor)> {
    let (logits, _) = ac.actor.forward_seq(&batch.obs, &batch.ha)?;
    let terms = aerotrack_kernels::ops::policy_terms::<HEADS, CHOICES>(&logits, &batch.actions)?; // (N, 2)
    let taken = terms.narrow(1, 0, 1)?.squeeze(1)?;
    let ent = terms.narrow(1, 1, 1)?.squeeze(1)?;
    Ok((taken, ent))
}

/// The mean over the real samples, summed in the kernels' fixed order (candle's own sum
/// picks an AVX2 kernel at run time, so its bits depend on the machine).
fn masked_mean(x: &Tensor, batch: &Batch) -> Result<Tensor> {
    Ok(
        (aerotrack_kernels::ops::sum_all(&(x * &batch.mask_t)?)?
            / f64::from(batch.count.max(1.0)))?,
    )
}

fn finite(x: f64, what: &str) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(PpoError::NonFinite {
            what: what.to_string(),
            update: 0,
            episode: 0,
        })
    }
}

/// The persistent thread the critic's steps of the calling thread's updates run on (started
/// on its first update; `None` if it cannot start, and the steps then run one after the
/// other). One per calling thread, so that trainings side by side in one process (the
/// reproduction's workers) each have their own: a single one shared by all would queue
/// every training's critic behind the others'. Persistent, so its allocator heap and
/// scratch buffers stay warm across updates.
fn critic_pool<R>(f: impl FnOnce(Option<&rayon::ThreadPool>) -> R) -> R {
    thread_local! {
        static POOL: std::cell::OnceCell<Option<rayon::ThreadPool>> =
            const { std::cell::OnceCell::new() };
    }
    POOL.with(|p| {
        let pool = p.get_or_init(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(|_| "aerotrack-critic".into())
                .build()
                .ok()
        });
        f(pool.as_ref())
    })
}

/// What the actor's step measured.
struct ActorStep {
    loss: f64,
    ratio: Vec<f32>,
    log_ratio: Vec<f32>,
    entropy: f64,
    /// The taken log-probabilities of the forward it differentiated, when that forward was
    /// θ_old's (the first minibatch: no `old` given); empty otherwise.
    old: Vec<f32>,
}

/// The actor's clipped-surrogate step on one minibatch (θ_old from `old`, or, for the
/// first minibatch, from this very forward); with `clone`, behaviour cloning instead: the
/// negated mean log-probability of the minibatch's actions (a demonstrator's).
fn actor_step(
    ac: &ActorCritic,
    adam: &mut Adam,
    batch: &Batch,
    old: Option<&Tensor>,
    (cfg, clone): (&TrainConfig, bool),
) -> Result<ActorStep> {
    let (new, ent) = actor_eval(ac, batch)?;
    let (old, own) = match old {
        Some(o) => (o.clone(), Vec::new()),
        None => (new.detach(), new.to_vec1::<f32>()?),
    };
    let log_ratio = (&new - &old)?;
    let ratio = aerotrack_kernels::ops::exp_op(&log_ratio)?;
    let s1 = (&ratio * &batch.adv)?;
    let s2 = (ratio.clamp(1.0 - cfg.clip, 1.0 + cfg.clip)? * &batch.adv)?;
    let surr = masked_mean(&s1.minimum(&s2)?, batch)?;
    let ent_mean = masked_mean(&ent, batch)?;
    let loss_pi = if clone {
        masked_mean(&new, batch)?.neg()?
    } else {
        (surr.neg()? - (ent_mean.clone() * cfg.entropy_coef)?)?
    };
    let grads = loss_pi.backward()?;
    let loss = finite(f64::from(loss_pi.to_scalar::<f32>()?), "policy loss")?;
    let gn = adam.step(ac.actor.vars(), &grads, cfg.max_grad_norm)?;
    finite(gn, "actor gradient norm")?;
    Ok(ActorStep {
        loss,
        ratio: ratio.to_vec1::<f32>()?,
        log_ratio: log_ratio.to_vec1::<f32>()?,
        entropy: f64::from(ent_mean.to_scalar::<f32>()?),
        old: own,
    })
}

/// The critic's value-loss step on one minibatch; returns the loss.
fn critic_step(ac: &ActorCritic, adam: &mut Adam, batch: &Batch, cfg: &TrainConfig) -> Result<f64> {
    let (v, _) = ac.critic.forward_seq(&batch.obs, &batch.hc)?;
    let diff = (v.squeeze(1)? - &batch.ret)?;
    let loss_v = (masked_mean(&diff.sqr()?, batch)? * 0.5)?;
    let grads = loss_v.backward()?;
    let lv = finite(f64::from(loss_v.to_scalar::<f32>()?), "value loss")?;
    let gn = adam.step(ac.critic.vars(), &grads, cfg.max_grad_norm)?;
    finite(gn, "critic gradient norm")?;
    Ok(lv)
}

/// The actor's and the critic's steps on one minibatch. They are independent: with two
/// threads the critic's runs beside the actor's (each single-threaded, so the bits do not
/// depend on it).
fn both_steps(
    ac: &ActorCritic,
    (adam_actor, adam_critic): (&mut Adam, &mut Adam),
    batch: &Batch,
    old: Option<&Tensor>,
    (cfg, clone): (&TrainConfig, bool),
) -> (Result<ActorStep>, Result<f64>) {
    let mut apart = |pool: Option<&rayon::ThreadPool>| match pool {
        Some(pool) => {
            let mut critic = None;
            let mut actor = None;
            pool.in_place_scope(|s| {
                s.spawn(|_| critic = Some(critic_step(ac, adam_critic, batch, cfg)));
                actor = Some(actor_step(ac, adam_actor, batch, old, (cfg, clone)));
            });
            let lost = || PpoError::Other("an update step did not run".into());
            (
                actor.unwrap_or_else(|| Err(lost())),
                critic.unwrap_or_else(|| Err(lost())),
            )
        }
        None => (
            actor_step(ac, adam_actor, batch, old, (cfg, clone)),
            critic_step(ac, adam_critic, batch, cfg),
        ),
    };
    if cfg.threads >= 2 {
        critic_pool(apart)
    } else {
        apart(None)
    }
}

/// Over a minibatch's valid samples (by `batch.mask`): the sum of the KL estimates
/// (r − 1) − ln r, the number of ratios r clipped (|r − 1| > `clip`), and the largest
/// |r − 1|.
fn ratio_sums(batch: &Batch, ratio: &[f32], log_ratio: &[f32], clip: f64) -> (f64, f64, f64) {
    let (mut kl, mut clipped, mut dev) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..ratio.len() {
        let m = f64::from(batch.mask[i]);
        let ri = f64::from(ratio[i]);
        kl += m * ((ri - 1.0) - f64::from(log_ratio[i]));
        if (ri - 1.0).abs() > clip {
            clipped += m;
        }
        dev = dev.max(m * (ri - 1.0).abs());
    }
    (kl, clipped, dev)
}

/// A chunk of the pool: (trajectory, chunk index within it).
type Chunk = (usize, usize);

/// θ_old's taken log-probabilities of the chunks one replay covered: `seq_len` values a
/// chunk in `values`, from the offset `at` gives.
struct Replayed {
    at: HashMap<Chunk, usize>,
    values: Vec<f32>,
}

/// `k` random minibatches of `per_batch` chunks each, without replacement within one
/// (partial Fisher–Yates over the chunk indices, drawn anew for each minibatch).
fn draw_minibatches(
    chunks: &[Chunk],
    per_batch: usize,
    k: usize,
    rng: &mut impl Rng,
) -> Vec<Vec<Chunk>> {
    (0..k)
        .map(|_| {
            let mut idx: Vec<usize> = (0..chunks.len()).collect();
            for i in 0..per_batch {
                let j = rng.random_range(i..idx.len());
                idx.swap(i, j);
            }
            idx[..per_batch].iter().map(|&i| chunks[i]).collect()
        })
        .collect()
}

/// θ_old's taken log-probabilities of every chunk that a later minibatch holds and the
/// first does not, by one replay of those chunks (each chunk's forward is row-independent,
/// so a chunk gives the same bits in any batch).
fn replay_missing(
    ac: &ActorCritic,
    pool: &[&Trajectory],
    picks: &[Vec<Chunk>],
    (adv, ret): (&[Vec<f32>], &[Vec<f32>]),
    cfg: &TrainConfig,
) -> Result<Replayed> {
    let first: HashSet<Chunk> = picks[0].iter().copied().collect();
    let mut at = HashMap::new();
    let mut missing = Vec::new();
    for &c in picks.iter().skip(1).flatten() {
        if !first.contains(&c) && !at.contains_key(&c) {
            at.insert(c, missing.len() * cfg.seq_len);
            missing.push(c);
        }
    }
    if missing.is_empty() {
        return Ok(Replayed {
            at,
            values: Vec::new(),
        });
    }
    let batch = build_batch(pool, &missing, adv, ret, cfg, ac.hidden())?;
    Ok(Replayed {
        at,
        values: actor_eval(ac, &batch)?.0.to_vec1::<f32>()?,
    })
}

/// The θ_old log-probabilities of minibatch `pick`, chunk by chunk: from the first
/// minibatch's own forward (`first`, its chunks `first_pick`) where it holds the chunk,
/// else from the replay.
fn gather_old(
    pick: &[Chunk],
    (first_pick, first): (&[Chunk], &[f32]),
    replayed: &Replayed,
    l: usize,
) -> Result<Tensor> {
    let in_first: HashMap<Chunk, usize> = first_pick
        .iter()
        .enumerate()
        .map(|(i, &c)| (c, i * l))
        .collect();
    let mut old = Vec::with_capacity(pick.len() * l);
    for c in pick {
        let from = match (in_first.get(c), replayed.at.get(c)) {
            (Some(&o), _) => &first[o..o + l],
            (None, Some(&o)) => &replayed.values[o..o + l],
            (None, None) => {
                return Err(PpoError::Other(
                    "an update's minibatch chunk has no old log-probability".into(),
                ));
            }
        };
        old.extend_from_slice(from);
    }
    Ok(Tensor::from_vec(old, pick.len() * l, &Device::Cpu)?)
}

/// One update point: GAE over `pool`, then `cfg.updates_per_point` minibatch updates of
/// both networks. θ_old is the policy at the start of the update point: the first
/// minibatch's old log-probabilities are its own forward pass (no step has been taken
/// yet), so its ratio is exactly 1; a later minibatch takes each chunk's from that forward
/// where the first minibatch holds the chunk, and from one replay at θ_old, before the
/// first gradient step, of the chunks it does not. With `clone` the actor's step is
/// behaviour cloning of the pool's actions instead of the surrogate (a warm start from
/// demonstrations, `TrainConfig::demo_episodes`).
pub fn update_point(
    ac: &ActorCritic,
    (adam_actor, adam_critic): (&mut Adam, &mut Adam),
    pool: &[&Trajectory],
    (cfg, clone): (&TrainConfig, bool),
    rng: &mut impl Rng,
) -> Result<UpdateStats> {
    let hidden = ac.hidden();
    let mut adv = Vec::with_capacity(pool.len());
    let mut ret = Vec::with_capacity(pool.len());
    let mut chunks = Vec::new();
    let mut samples = 0;
    for (e, tr) in pool.iter().enumerate() {
        let (a, r) = crate::ppo::gae(
            &tr.rewards,
            &tr.values,
            tr.bootstrap,
            cfg.gamma,
            cfg.gae_lambda,
        );
        adv.push(a);
        ret.push(r);
        samples += tr.len();
        for c in 0..tr.len().div_ceil(cfg.seq_len) {
            chunks.push((e, c));
        }
    }
    let per_batch = (cfg.minibatch / cfg.seq_len).min(chunks.len());
    let picks = draw_minibatches(&chunks, per_batch, cfg.updates_per_point, rng);
    let batches = picks
        .iter()
        .map(|p| build_batch(pool, p, &adv, &ret, cfg, hidden))
        .collect::<Result<Vec<_>>>()?;
    // θ_old of the later minibatches, before the first gradient step: what the first
    // minibatch's own forward (at θ_old, no step taken yet) does not give
    let replayed = replay_missing(ac, pool, &picks, (&adv, &ret), cfg)?;
    let mut st = UpdateStats {
        pool: samples,
        ..UpdateStats::default()
    };
    let mut first_old = Vec::new();
    for (k, batch) in batches.iter().enumerate() {
        let old = match k {
            0 => None,
            _ => Some(gather_old(
                &picks[k],
                (&picks[0], &first_old),
                &replayed,
                cfg.seq_len,
            )?),
        };
        let (actor, critic) = both_steps(
            ac,
            (adam_actor, adam_critic),
            batch,
            old.as_ref(),
            (cfg, clone),
        );
        let ActorStep {
            loss: lp,
            ratio,
            log_ratio,
            entropy,
            old: own,
        } = actor?;
        let lv = critic?;
        if k == 0 {
            first_old = own;
        }
        let (kl, clipped, dev) = ratio_sums(batch, &ratio, &log_ratio, cfg.clip);
        let n = f64::from(batch.count.max(1.0));
        if k == 0 {
            st.first_ratio_dev = dev;
        }
        st.policy_loss += lp;
        st.value_loss += lv;
        st.entropy += entropy;
        st.approx_kl += kl / n;
        st.clip_fraction += clipped / n;
        st.minibatches += 1;
    }
    let m = st.minibatches.max(1) as f64;
    st.policy_loss /= m;
    st.value_loss /= m;
    st.entropy /= m;
    st.approx_kl /= m;
    st.clip_fraction /= m;
    Ok(st)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Three short episodes (the last chunk of each padded) of a network of width 16.
    fn pool(h: usize) -> Vec<Trajectory> {
        (0..3)
            .map(|e| {
                let mut t = Trajectory::default();
                for i in 0..(29 + 5 * e) {
                    if i % 8 == 0 {
                        let s: Vec<f32> = (0..h)
                            .map(|k| libm::sinf((k + i + e) as f32 * 0.37) * 0.4)
                            .collect();
                        t.chunk_hidden.push((s.clone(), s));
                    }
                    let x = libm::sinf(i as f32 * 0.3 + e as f32);
                    let mut row = [0.0f32; crate::config::Inputs::MAX];
                    row[..5].copy_from_slice(&[x * 0.4, -x * 0.2, 0.125, 1e-2, 1.0]);
                    t.obs.push(row);
                    t.actions
                        .push([(i % 5) as u8, ((i + e) % 5) as u8, (i * e % 5) as u8, 4]);
                    t.rewards.push(0.05 * x);
                    t.values.push(0.1 * x);
                }
                t.bootstrap = 0.3;
                t
            })
            .collect()
    }

    #[test]
    fn a_later_minibatchs_old_log_probs_are_bitwise_its_own_replay_at_theta_old() {
        let cfg = TrainConfig {
            hidden: 16,
            minibatch: 64,
            updates_per_point: 4,
            ..TrainConfig::paper()
        };
        let ac = ActorCritic::init(16, 9).unwrap();
        let trajs = pool(16);
        let pool: Vec<&Trajectory> = trajs.iter().collect();
        let (mut adv, mut ret, mut chunks) = (Vec::new(), Vec::new(), Vec::new());
        for (e, tr) in pool.iter().enumerate() {
            let (a, r) = crate::ppo::gae(&tr.rewards, &tr.values, tr.bootstrap, 0.99, 0.95);
            adv.push(a);
            ret.push(r);
            chunks.extend((0..tr.len().div_ceil(cfg.seq_len)).map(|c| (e, c)));
        }
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let per = cfg.minibatch / cfg.seq_len;
        let picks = draw_minibatches(&chunks, per, cfg.updates_per_point, &mut rng);
        let eval = |pick: &[(usize, usize)]| {
            let b = build_batch(&pool, pick, &adv, &ret, &cfg, 16).unwrap();
            actor_eval(&ac, &b).unwrap().0.to_vec1::<f32>().unwrap()
        };
        let first = eval(&picks[0]);
        let replayed = replay_missing(&ac, &pool, &picks, (&adv, &ret), &cfg).unwrap();
        // some chunks come from the first minibatch's forward, some from the replay
        assert!(!replayed.at.is_empty() && replayed.at.len() < chunks.len());
        for pick in &picks[1..] {
            let shared = gather_old(pick, (&picks[0], &first), &replayed, 8).unwrap();
            let own: Vec<u32> = eval(pick).iter().map(|v| v.to_bits()).collect();
            let got: Vec<u32> = shared
                .to_vec1::<f32>()
                .unwrap()
                .iter()
                .map(|v| v.to_bits())
                .collect();
            assert_eq!(got, own);
        }
    }
}
