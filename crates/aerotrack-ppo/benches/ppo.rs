//! Criterion benches of the network hot paths: one policy action on the rollout path
//! (frozen actor + critic + GRU, batch 1), the frozen and candle forwards at batch 64, and
//! one PPO update of a 256-sample recurrent minibatch (16 sequences × 16 steps).

#![allow(missing_docs)] // criterion_group! generates undocumented items

// the binaries' allocator (docs/PERFORMANCE.md), so the figures and timings are theirs
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use aerotrack_kernels::Adam;
use aerotrack_ppo::TrainConfig;
use aerotrack_ppo::net::{ActorCritic, OBS_DIM};
use aerotrack_ppo::policy::{FrozenPolicy, PolicyOut, PolicyScratch, choose};
use aerotrack_ppo::update::{Trajectory, update_point};
use candle_core::{Device, Tensor};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn obs(rng: &mut Pcg64Mcg) -> [f32; OBS_DIM] {
    [
        rng.random_range(-0.5..0.5),
        rng.random_range(-0.5..0.5),
        rng.random_range(0.0..1.0),
        rng.random_range(0.0..0.01),
        1.0,
    ]
}

fn trajectory(rng: &mut Pcg64Mcg, len: usize, seq: usize, h: usize) -> Trajectory {
    let mut t = Trajectory::default();
    for i in 0..len {
        if i % seq == 0 {
            t.chunk_hidden.push((vec![0.1; h], vec![-0.1; h]));
        }
        let mut row = [0.0f32; aerotrack_ppo::config::Inputs::MAX];
        row[..OBS_DIM].copy_from_slice(&obs(rng));
        t.obs.push(row);
        t.actions.push([
            rng.random_range(0..5),
            rng.random_range(0..5),
            rng.random_range(0..5),
            rng.random_range(0..5),
        ]);
        t.rewards.push(rng.random_range(-0.1..0.1));
        t.values.push(rng.random_range(-1.0..1.0));
    }
    t.finished = true;
    t
}

/// The plain-candle baseline of one recurrent update: candle-nn's `Linear`, `GRU` (one
/// step at a time, `seq_init`) and `AdamW` (weight decay 0), the same losses, on the same
/// 16 × 16 minibatch.
struct Baseline {
    fc1: candle_nn::Linear,
    fc2: candle_nn::Linear,
    gru: candle_nn::GRU,
    head: candle_nn::Linear,
    opt: candle_nn::AdamW,
}

impl Baseline {
    fn new(out: usize, h: usize) -> Self {
        use candle_nn::{Optimizer, VarBuilder, VarMap};
        let vm = VarMap::new();
        let vb = VarBuilder::from_varmap(&vm, candle_core::DType::F32, &Device::Cpu);
        let fc1 = candle_nn::linear(OBS_DIM, h, vb.pp("fc1")).unwrap();
        let fc2 = candle_nn::linear(h, h, vb.pp("fc2")).unwrap();
        let gru = candle_nn::gru(h, h, candle_nn::GRUConfig::default(), vb.pp("gru")).unwrap();
        let head = candle_nn::linear(h, out, vb.pp("head")).unwrap();
        let params = candle_nn::ParamsAdamW {
            lr: 1e-4,
            weight_decay: 0.0,
            ..Default::default()
        };
        let opt = candle_nn::AdamW::new(vm.all_vars(), params).unwrap();
        Self {
            fc1,
            fc2,
            gru,
            head,
            opt,
        }
    }

    fn forward(&self, x: &Tensor, h0: &Tensor) -> Tensor {
        use candle_nn::{Module, RNN};
        let (b, l, _) = x.dims3().unwrap();
        let a = self
            .fc1
            .forward(&x.reshape((b * l, OBS_DIM)).unwrap())
            .unwrap();
        let a = aerotrack_ppo::net::mish(&self.fc2.forward(&a).unwrap()).unwrap();
        let a = a.reshape((b, l, ())).unwrap();
        let init = candle_nn::rnn::GRUState { h: h0.clone() };
        let states = self.gru.seq_init(&a, &init).unwrap();
        let hs = self.gru.states_to_tensor(&states).unwrap();
        let hs = hs.reshape((b * l, ())).unwrap();
        self.head
            .forward(&aerotrack_ppo::net::mish(&hs).unwrap())
            .unwrap()
    }
}

#[allow(clippy::too_many_arguments)] // one minibatch, spelled out
fn baseline_update(
    actor: &mut Baseline,
    critic: &mut Baseline,
    x: &Tensor,
    h0: &Tensor,
    act: &Tensor,
    adv: &Tensor,
    ret: &Tensor,
    old: &Tensor,
) {
    use candle_nn::Optimizer;
    let n = act.dim(0).unwrap();
    let lp = aerotrack_ppo::net::log_probs(&actor.forward(x, h0)).unwrap();
    let taken = lp
        .gather(act, candle_core::D::Minus1)
        .unwrap()
        .squeeze(candle_core::D::Minus1)
        .unwrap()
        .sum(1)
        .unwrap();
    let ratio = (taken - old).unwrap().exp().unwrap();
    let s1 = (&ratio * adv).unwrap();
    let s2 = (ratio.clamp(0.8, 1.2).unwrap() * adv).unwrap();
    let loss = s1.minimum(&s2).unwrap().mean_all().unwrap().neg().unwrap();
    actor.opt.backward_step(&loss).unwrap();
    let v = critic.forward(x, h0).reshape(n).unwrap();
    let lv = ((v - ret).unwrap().sqr().unwrap().mean_all().unwrap() * 0.5).unwrap();
    critic.opt.backward_step(&lv).unwrap();
}

/// Σ x in 64 interleaved lanes: a pure read of `x` at the memory system's speed (the
/// AVX2 build when the CPU has it, as the frozen forward runs).
fn stream_sum(x: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU reported AVX2, all `stream_sum_avx2` requires.
        #[allow(unsafe_code)]
        return unsafe { stream_sum_avx2(x) };
    }
    stream_sum_body(x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn stream_sum_avx2(x: &[f32]) -> f32 {
    stream_sum_body(x)
}

#[inline(always)]
fn stream_sum_body(x: &[f32]) -> f32 {
    let mut acc = [0.0f32; 64];
    let mut chunks = x.chunks_exact(64);
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    acc.iter().sum::<f32>() + chunks.remainder().iter().sum::<f32>()
}

fn benches(c: &mut Criterion) {
    let h = 128;
    let ac = ActorCritic::init(h, 1).unwrap();
    let frozen = FrozenPolicy::from_nets(&ac).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let mut g = c.benchmark_group("ppo");

    g.throughput(Throughput::Elements(1));
    let (mut ha, mut hc, mut s) = (vec![0.0; h], vec![0.0; h], PolicyScratch::new(h));
    let o = obs(&mut rng);
    g.bench_function("act_frozen_batch1", |b| {
        b.iter(|| {
            let out = frozen.step(std::hint::black_box(&o), &mut ha, &mut hc, &mut s);
            choose(&out.log_probs, Some([0.3, 0.5, 0.7, 0.9]))
        })
    });

    let mut ha1 = vec![0.0; h];
    g.bench_function("act_frozen_actor_only_batch1", |b| {
        b.iter(|| {
            let lp = frozen.act(std::hint::black_box(&o), &mut ha1, &mut s);
            choose(&lp, Some([0.3, 0.5, 0.7, 0.9]))
        })
    });
    // the memory floor of one act: reading both networks' weights once (936 kB at h = 128)
    let weights: Vec<f32> = ac
        .actor
        .values()
        .unwrap()
        .into_iter()
        .chain(ac.critic.values().unwrap())
        .flatten()
        .collect();
    g.bench_function("stream_all_weights_once", |b| {
        b.iter(|| stream_sum(std::hint::black_box(&weights)))
    });

    g.throughput(Throughput::Elements(64));
    let batch: Vec<[f32; OBS_DIM]> = (0..64).map(|_| obs(&mut rng)).collect();
    let (mut ha64, mut hc64) = (vec![0.0f32; 64 * h], vec![0.0f32; 64 * h]);
    let mut s64 = PolicyScratch::with_batch(h, 64);
    let zero = PolicyOut {
        log_probs: [0.0; 20],
        value: 0.0,
    };
    let mut outs = vec![zero; 64];
    g.bench_function("forward_frozen_batch64", |b| {
        b.iter(|| {
            frozen.step_batch(
                batch.as_flattened(),
                &mut ha64,
                &mut hc64,
                &mut s64,
                &mut outs,
            )
        })
    });
    let x = Tensor::from_vec(batch.concat(), (64, 1, OBS_DIM), &Device::Cpu).unwrap();
    let h0 = Tensor::zeros((64, h), candle_core::DType::F32, &Device::Cpu).unwrap();
    g.bench_function("forward_candle_batch64", |b| {
        b.iter(|| {
            let (l, _) = ac.actor.forward_seq(&x, &h0).unwrap();
            let (v, _) = ac.critic.forward_seq(&x, &h0).unwrap();
            (l, v)
        })
    });

    g.throughput(Throughput::Elements(256));
    let cfg = TrainConfig {
        updates_per_point: 1,
        threads: 1,
        ..TrainConfig::default()
    };
    let trajs: Vec<Trajectory> = (0..4)
        .map(|_| trajectory(&mut rng, 64, cfg.seq_len, h))
        .collect();
    let pool: Vec<&Trajectory> = trajs.iter().collect();
    let mut aa = Adam::new(ac.actor.vars(), 1e-4, 0.9, 0.999, 1e-8);
    let mut acr = Adam::new(ac.critic.vars(), 2e-4, 0.9, 0.999, 1e-8);
    g.sample_size(20);
    g.bench_function("update_recurrent_256", |b| {
        b.iter(|| update_point(&ac, (&mut aa, &mut acr), &pool, (&cfg, false), &mut rng).unwrap())
    });

    // the same 256 samples as 16 sequences of 16 steps, ours and the plain-candle baseline
    let cfg16 = TrainConfig {
        updates_per_point: 1,
        seq_len: 16,
        threads: 1,
        ..TrainConfig::default()
    };
    g.bench_function("update_recurrent_256_seq16", |b| {
        b.iter(|| update_point(&ac, (&mut aa, &mut acr), &pool, (&cfg16, false), &mut rng).unwrap())
    });
    // the default: the critic's step on a second thread beside the actor's
    let cfg16x2 = TrainConfig {
        threads: 2,
        ..cfg16.clone()
    };
    g.bench_function("update_recurrent_256_seq16_2threads", |b| {
        b.iter(|| {
            update_point(&ac, (&mut aa, &mut acr), &pool, (&cfg16x2, false), &mut rng).unwrap()
        })
    });
    let (mut ba, mut bc) = (Baseline::new(20, h), Baseline::new(1, h));
    let xs = Tensor::from_vec(
        (0..256).flat_map(|_| obs(&mut rng)).collect::<Vec<f32>>(),
        (16, 16, OBS_DIM),
        &Device::Cpu,
    )
    .unwrap();
    let h0 = Tensor::zeros((16, h), candle_core::DType::F32, &Device::Cpu).unwrap();
    let act = Tensor::from_vec(
        (0..1024).map(|i| (i % 5) as u32).collect::<Vec<u32>>(),
        (256, 4, 1),
        &Device::Cpu,
    )
    .unwrap();
    let adv = Tensor::from_vec(
        (0..256)
            .map(|i| libm::sinf(i as f32 * 0.1))
            .collect::<Vec<f32>>(),
        256,
        &Device::Cpu,
    )
    .unwrap();
    let ret = adv.clone();
    let old = Tensor::full(-6.4f32, 256, &Device::Cpu).unwrap();
    g.bench_function("update_recurrent_256_seq16_candle_nn_baseline", |b| {
        b.iter(|| baseline_update(&mut ba, &mut bc, &xs, &h0, &act, &adv, &ret, &old))
    });
    g.finish();
}

criterion_group!(ppo, benches);
criterion_main!(ppo);
