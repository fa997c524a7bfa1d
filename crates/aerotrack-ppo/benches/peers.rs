//! The work of `bench/peer_torch.py`, case by case and under the same case names, done with
//! aerotrack's candle ops, so that each PyTorch figure has our figure for the same work
//! beside it (docs/PERFORMANCE.md): the 5-128-128-20 tanh MLP train step and forward, GRU
//! sequence train steps, and the MultiDiscrete 4×5 PPO loss step and action selection.
//! Shapes, losses and optimiser settings are the same on both sides; the weights are our
//! seeded draws.

#![allow(missing_docs)] // criterion_group! generates undocumented items

// the binaries' allocator (docs/PERFORMANCE.md), so the figures and timings are theirs
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use aerotrack_kernels::Adam;
use aerotrack_kernels::ops;
use aerotrack_ppo::policy::{choose, log_prob_of, log_softmax_heads};
use candle_core::{Device, Tensor, Var};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn param(rng: &mut Pcg64Mcg, dims: &[usize], fan_in: usize) -> Var {
    let bound = 1.0 / (fan_in as f32).sqrt();
    let n: usize = dims.iter().product();
    let v: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..bound)).collect();
    Var::from_vec(v, dims, &Device::Cpu).unwrap()
}

fn data(rng: &mut Pcg64Mcg, dims: &[usize]) -> Tensor {
    let n: usize = dims.iter().product();
    let v: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    Tensor::from_vec(v, dims, &Device::Cpu).unwrap()
}

/// Linear layers (weight, bias) of the given sizes.
fn layers(rng: &mut Pcg64Mcg, sizes: &[usize]) -> Vec<Var> {
    sizes
        .windows(2)
        .flat_map(|w| [param(rng, &[w[1], w[0]], w[0]), param(rng, &[w[1]], w[0])])
        .collect()
}

/// Linear → tanh → Linear → tanh → Linear (the script's `mlp`). Variables' tensors build
/// the autograd graph; detached ones (the no-gradient cases) do not.
fn mlp(p: &[Tensor], x: &Tensor) -> Tensor {
    let h = ops::tanh(&ops::linear(x, &p[0], &p[1]).unwrap()).unwrap();
    let h = ops::tanh(&ops::linear(&h, &p[2], &p[3]).unwrap()).unwrap();
    ops::linear(&h, &p[4], &p[5]).unwrap()
}

fn mse(y: &Tensor, t: &Tensor) -> Tensor {
    (y - t).unwrap().sqr().unwrap().mean_all().unwrap()
}

fn adam(p: &[Var], lr: f64, eps: f64) -> Adam {
    Adam::new(p, lr, 0.9, 0.999, eps)
}

fn benches(c: &mut Criterion) {
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    let mut g = c.benchmark_group("peers");

    // a: policy MLP 5-128-128-20 train (fwd + MSE + bwd + Adam), B = 256
    let pol = layers(&mut rng, &[5, 128, 128, 20]);
    let mut opt = adam(&pol, 3e-4, 1e-8);
    let (x256, y20) = (data(&mut rng, &[256, 5]), data(&mut rng, &[256, 20]));
    let pol_t: Vec<Tensor> = pol.iter().map(|v| v.as_tensor().clone()).collect();
    g.bench_function("a_policy_mlp_train_b256", |b| {
        b.iter(|| {
            let grads = mse(&mlp(&pol_t, &x256), &y20).backward().unwrap();
            opt.step(&pol, &grads, f64::INFINITY).unwrap()
        })
    });

    // b: policy MLP forward, no gradient, B = 1, 16, 64, 256
    for bs in [1usize, 16, 64, 256] {
        let xb = data(&mut rng, &[bs, 5]);
        let frozen: Vec<Tensor> = pol.iter().map(|v| v.as_tensor().detach()).collect();
        g.bench_function(format!("b_policy_mlp_fwd_b{bs}"), |b| {
            b.iter(|| mlp(&frozen, &xb))
        });
    }

    // c / d: GRU(k → 128), T = 16, B = 64, + Linear(128, 20) + MSE + bwd + Adam
    for (tag, k) in [("c", 5usize), ("d", 128)] {
        let h = 128;
        let gp = vec![
            param(&mut rng, &[3 * h, k], h),
            param(&mut rng, &[3 * h], h),
            param(&mut rng, &[3 * h, h], h),
            param(&mut rng, &[3 * h], h),
            param(&mut rng, &[20, h], h),
            param(&mut rng, &[20], h),
        ];
        let mut opt = adam(&gp, 3e-4, 1e-8);
        let xs = data(&mut rng, &[64, 16, k]);
        let h0 = Tensor::zeros((64, h), candle_core::DType::F32, &Device::Cpu).unwrap();
        let tgt = data(&mut rng, &[64 * 16, 20]);
        let w = |i: usize| gp[i].as_tensor();
        g.bench_function(format!("{tag}_gru{k}_t16_b64_train"), |b| {
            b.iter(|| {
                let hs = ops::gru(&xs, &h0, (w(0), w(1), w(2), w(3))).unwrap();
                let y = ops::linear(&hs.reshape((64 * 16, h)).unwrap(), w(4), w(5)).unwrap();
                let grads = mse(&y, &tgt).backward().unwrap();
                opt.step(&gp, &grads, f64::INFINITY).unwrap()
            })
        });
        // without gradients, as PyTorch's under `no_grad`: detached weights, so the op
        // keeps nothing for a backward pass
        let fixed: Vec<Tensor> = gp.iter().map(|v| v.as_tensor().detach()).collect();
        g.bench_function(format!("{tag}_gru{k}_t16_b64_fwd"), |b| {
            b.iter(|| ops::gru(&xs, &h0, (&fixed[0], &fixed[1], &fixed[2], &fixed[3])).unwrap())
        });
    }

    // e: PPO MultiDiscrete 4×5, B = 256: shared tanh body, policy and value heads, clipped
    // surrogate + 0.5·value loss − 0.01·entropy, one Adam (eps 1e-5) over all parameters
    let mut agent = layers(&mut rng, &[5, 128, 128]);
    agent.extend([
        param(&mut rng, &[20, 128], 128),
        param(&mut rng, &[20], 128),
    ]);
    agent.extend([param(&mut rng, &[1, 128], 128), param(&mut rng, &[1], 128)]);
    let mut popt = adam(&agent, 3e-4, 1e-5);
    let obs = data(&mut rng, &[256, 5]);
    let acts = Tensor::from_vec(
        (0..256 * 4)
            .map(|_| rng.random_range(0..5u32))
            .collect::<Vec<u32>>(),
        (256, 4),
        &Device::Cpu,
    )
    .unwrap();
    let adv_raw = data(&mut rng, &[256]);
    let ret = data(&mut rng, &[256]);
    let a = |i: usize| agent[i].as_tensor();
    let forward = |agent_terms: &dyn Fn(&Tensor) -> Tensor| {
        let hb = ops::tanh(&ops::linear(&obs, a(0), a(1)).unwrap()).unwrap();
        let hb = ops::tanh(&ops::linear(&hb, a(2), a(3)).unwrap()).unwrap();
        let terms = agent_terms(&ops::linear(&hb, a(4), a(5)).unwrap());
        let v = ops::linear(&hb, a(6), a(7)).unwrap().squeeze(1).unwrap();
        (terms, v)
    };
    let heads = |logits: &Tensor| ops::policy_terms::<4, 5>(logits, &acts).unwrap();
    let old = forward(&heads)
        .0
        .narrow(1, 0, 1)
        .unwrap()
        .squeeze(1)
        .unwrap()
        .detach();
    let ppo_loss = || {
        let (terms, v) = forward(&heads);
        let logp = terms.narrow(1, 0, 1).unwrap().squeeze(1).unwrap();
        let ent = terms.narrow(1, 1, 1).unwrap().squeeze(1).unwrap();
        let ratio = (logp - &old).unwrap().exp().unwrap();
        let mean = adv_raw.mean_all().unwrap();
        let centred = adv_raw.broadcast_sub(&mean).unwrap();
        let sd = (centred.sqr().unwrap().sum_all().unwrap() / 255.0)
            .unwrap()
            .sqrt()
            .unwrap();
        let adv = centred.broadcast_div(&(sd + 1e-8).unwrap()).unwrap();
        let s1 = (&ratio * &adv).unwrap();
        let s2 = (ratio.clamp(0.8, 1.2).unwrap() * &adv).unwrap();
        let pg = s1.minimum(&s2).unwrap().mean_all().unwrap().neg().unwrap();
        let vl = ((v - &ret).unwrap().sqr().unwrap().mean_all().unwrap() * 0.5).unwrap();
        let e = ent.mean_all().unwrap();
        ((pg + (vl * 0.5).unwrap()).unwrap() - (e * 0.01).unwrap()).unwrap()
    };
    g.bench_function("e_ppo_multidiscrete_b256_step", |b| {
        b.iter(|| {
            let grads = ppo_loss().backward().unwrap();
            popt.step(&agent, &grads, f64::INFINITY).unwrap()
        })
    });
    g.bench_function("e_ppo_multidiscrete_b256_step_clip05", |b| {
        b.iter(|| {
            let grads = ppo_loss().backward().unwrap();
            popt.step(&agent, &grads, 0.5).unwrap()
        })
    });
    // e+: rollout-time action selection of the same agent (forward, four categorical
    // draws, their log-probability), no gradient
    let frozen: Vec<Tensor> = agent.iter().map(|v| v.as_tensor().detach()).collect();
    let a = |i: usize| &frozen[i];
    for bs in [1usize, 64] {
        let ob = data(&mut rng, &[bs, 5]);
        let mut draws = Pcg64Mcg::seed_from_u64(9);
        g.bench_function(format!("e_ppo_act_b{bs}"), |b| {
            b.iter(|| {
                let hb = ops::tanh(&ops::linear(&ob, a(0), a(1)).unwrap()).unwrap();
                let hb = ops::tanh(&ops::linear(&hb, a(2), a(3)).unwrap()).unwrap();
                let logits = ops::linear(&hb, a(4), a(5)).unwrap();
                let v = ops::linear(&hb, a(6), a(7)).unwrap();
                let mut total = 0.0f32;
                for row in logits.to_vec2::<f32>().unwrap() {
                    let mut lp: [f32; 20] = row.try_into().unwrap();
                    log_softmax_heads(&mut lp);
                    let u = std::array::from_fn(|_| draws.random::<f64>());
                    total += log_prob_of(&lp, &choose(&lp, Some(u)));
                }
                (total, v)
            })
        });
    }
    g.finish();
}

criterion_group!(peers, benches);
criterion_main!(peers);
