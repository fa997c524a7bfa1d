//! The networks: Mish stability, the frozen forward against candle, the head's shape.

use aerotrack_kernels::math::mish_f32;
use aerotrack_ppo::net::{ActorCritic, CHOICES, HEADS, OBS_DIM, log_probs, mish};
use aerotrack_ppo::policy::{FrozenPolicy, PolicyOut, PolicyScratch};
use candle_core::{Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn rand_vec(rng: &mut Pcg64Mcg, n: usize, scale: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

fn flat(t: &Tensor) -> Vec<f32> {
    t.flatten_all().unwrap().to_vec1::<f32>().unwrap()
}

#[test]
fn mish_has_finite_values_and_gradients_for_inputs_of_plus_minus_100() {
    let x = Var::from_vec(
        vec![-100.0f32, -30.0, -1.0, 0.0, 1.0, 30.0, 100.0, 1000.0],
        8,
        &Device::Cpu,
    )
    .unwrap();
    let y = mish(x.as_tensor()).unwrap();
    let g = y.sum_all().unwrap().backward().unwrap();
    let grad = g.get(x.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
    let vals = y.to_vec1::<f32>().unwrap();
    assert!(
        grad.iter().chain(&vals).all(|v| v.is_finite()),
        "{vals:?} {grad:?}"
    );
    // mish(x) → x for large x, → 0 for very negative x; mish'(0) = tanh(ln 2) = 0.6
    assert!((vals[6] - 100.0).abs() < 1e-4 && vals[0].abs() < 1e-6);
    assert!((grad[3] - 0.6).abs() < 1e-6 && (grad[6] - 1.0).abs() < 1e-6);
    // the frozen Mish agrees
    for (x, y) in [-100.0f32, -30.0, -1.0, 0.0, 1.0, 30.0, 100.0, 1000.0]
        .iter()
        .zip(&vals)
    {
        assert!((mish_f32(*x) - y).abs() <= 1e-5 * y.abs().max(1.0), "{x}");
    }
}

fn check_frozen_against_candle(hidden: usize, seed: u64) {
    let ac = ActorCritic::init(hidden, seed).unwrap();
    let frozen = FrozenPolicy::from_nets(&ac).unwrap();
    let (b, l) = (3, 12);
    let mut obs = Vec::new();
    for i in 0..b * l {
        let t = i as f32;
        obs.push([
            libm::sinf(t * 0.37) * 0.5,
            libm::cosf(t * 0.11) * 0.5,
            (t * 0.05) % 1.0,
            0.001 * t,
            (i % 3 != 0) as u8 as f32,
        ]);
    }
    let x = Tensor::from_vec(obs.concat(), (b, l, OBS_DIM), &Device::Cpu).unwrap();
    let h0: Vec<f32> = (0..b * hidden)
        .map(|i| libm::sinf((i as f32) * 0.7) * 0.5)
        .collect();
    let h0t = Tensor::from_vec(h0.clone(), (b, hidden), &Device::Cpu).unwrap();
    let (logits, _) = ac.actor.forward_seq(&x, &h0t).unwrap();
    let lp = log_probs(&logits)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f32>()
        .unwrap();
    let (v, _) = ac.critic.forward_seq(&x, &h0t).unwrap();
    let v = v.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let mut s = PolicyScratch::new(hidden);
    let mut worst = 0.0f32;
    for seq in 0..b {
        let mut ha = h0[seq * hidden..(seq + 1) * hidden].to_vec();
        let mut hc = ha.clone();
        for t in 0..l {
            let i = seq * l + t;
            let out = frozen.step(&obs[i], &mut ha, &mut hc, &mut s);
            for k in 0..HEADS * CHOICES {
                worst = worst.max((out.log_probs[k] - lp[i * HEADS * CHOICES + k]).abs());
            }
            worst = worst.max((out.value - v[i]).abs());
        }
    }
    assert!(
        worst <= 1e-5,
        "h = {hidden}: frozen differs from candle by {worst}"
    );
    // the raw head outputs are the same bits: both run every output as one fused
    // multiply-add chain from its bias, in input order, and the same activations
    let logits = logits.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let mut scratch = aerotrack_kernels::frozen::Scratch::new(hidden);
    for seq in 0..b {
        let mut ha = h0[seq * hidden..(seq + 1) * hidden].to_vec();
        let mut hc = ha.clone();
        for t in 0..l {
            let i = seq * l + t;
            let mut out = [0.0f32; HEADS * CHOICES];
            frozen
                .actor
                .step_rows(&obs[i], &mut ha, &mut scratch, &mut out);
            let want = &logits[i * HEADS * CHOICES..(i + 1) * HEADS * CHOICES];
            assert_eq!(
                out.map(f32::to_bits).to_vec(),
                want.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "h = {hidden}, sample {i}"
            );
            let mut value = [0.0f32];
            frozen
                .critic
                .step_rows(&obs[i], &mut hc, &mut scratch, &mut value);
            assert_eq!(
                value[0].to_bits(),
                v[i].to_bits(),
                "h = {hidden}, sample {i}"
            );
        }
    }
}

#[test]
fn frozen_forward_equals_the_learners_forward_bitwise() {
    check_frozen_against_candle(8, 1);
    check_frozen_against_candle(128, 2);
}

#[test]
fn actor_heads_are_one_log_softmax_per_head() {
    let ac = ActorCritic::init(16, 3).unwrap();
    let x = Tensor::zeros((2, 3, OBS_DIM), candle_core::DType::F32, &Device::Cpu).unwrap();
    let h0 = Tensor::zeros((2, 16), candle_core::DType::F32, &Device::Cpu).unwrap();
    let (logits, h) = ac.actor.forward_seq(&x, &h0).unwrap();
    assert_eq!(h.dims(), &[2, 16]);
    let lp = log_probs(&logits).unwrap();
    assert_eq!(lp.dims(), &[6, HEADS, CHOICES]);
    let sums = lp
        .exp()
        .unwrap()
        .sum(2)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f32>()
        .unwrap();
    assert!(sums.iter().all(|s| (s - 1.0).abs() < 1e-5));
}

#[test]
fn initial_weights_follow_pytorch_bounds_and_the_seed() {
    let a = ActorCritic::init(32, 9).unwrap();
    let b = ActorCritic::init(32, 9).unwrap();
    let c = ActorCritic::init(32, 10).unwrap();
    let va = a.actor.values().unwrap();
    assert_eq!(va, b.actor.values().unwrap());
    assert_ne!(va, c.actor.values().unwrap());
    let bound_fc1 = 1.0 / 5f32.sqrt();
    assert!(va[0].iter().all(|w| w.abs() <= bound_fc1));
    let bound_h = 1.0 / 32f32.sqrt();
    assert!(va[4].iter().all(|w| w.abs() <= bound_h));
}

#[test]
fn the_batched_frozen_step_gives_bitwise_the_single_steps() {
    let (h, b) = (128, 5);
    let frozen = FrozenPolicy::from_nets(&ActorCritic::init(h, 6).unwrap()).unwrap();
    let mut single = PolicyScratch::new(h);
    let mut batch = PolicyScratch::with_batch(h, 8);
    let mut ha: Vec<f32> = (0..b * h)
        .map(|i| libm::sinf((i as f32) * 0.3) * 0.4)
        .collect();
    let mut hc: Vec<f32> = (0..b * h)
        .map(|i| libm::cosf((i as f32) * 0.2) * 0.4)
        .collect();
    let (mut ha1, mut hc1) = (ha.clone(), hc.clone());
    let zero = PolicyOut {
        log_probs: [0.0; HEADS * CHOICES],
        value: 0.0,
    };
    for t in 0..4 {
        let obs: Vec<[f32; OBS_DIM]> = (0..b)
            .map(|i| {
                let x = (t * b + i) as f32;
                [
                    libm::sinf(x * 0.7) * 0.5,
                    libm::cosf(x * 0.3) * 0.5,
                    0.5,
                    0.003 * x,
                    (i % 2) as f32,
                ]
            })
            .collect();
        let mut outs = vec![zero; b];
        frozen.step_batch(obs.as_flattened(), &mut ha, &mut hc, &mut batch, &mut outs);
        for i in 0..b {
            let one = frozen.step(
                &obs[i],
                &mut ha1[i * h..(i + 1) * h],
                &mut hc1[i * h..(i + 1) * h],
                &mut single,
            );
            assert_eq!(
                one.log_probs.map(f32::to_bits),
                outs[i].log_probs.map(f32::to_bits)
            );
            assert_eq!(one.value.to_bits(), outs[i].value.to_bits());
        }
        assert_eq!(ha, ha1);
        assert_eq!(hc, hc1);
    }
}

/// The whole network: the fused forward and its gradients against the plain composition.
/// The one-environment rollout's split: the actor alone (`act_batch`) gives the
/// log-probabilities of the joint step, and the critic run later over the whole stretch
/// (`values`, in blocks) gives its values and the states before each step, all bitwise.
#[test]
fn the_deferred_critic_gives_bitwise_the_joint_steps() {
    let h = 128;
    let frozen = FrozenPolicy::from_nets(&ActorCritic::init(h, 11).unwrap()).unwrap();
    let steps = 150;
    let rows: Vec<f32> = (0..steps * OBS_DIM)
        .map(|i| libm::sinf(i as f32 * 0.37) * 0.6)
        .collect();
    let zero = PolicyOut {
        log_probs: [0.0; HEADS * CHOICES],
        value: 0.0,
    };
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (mut ha, mut hc) = (vec![0.1f32; h], vec![-0.2f32; h]);
    let (mut ha2, hc0) = (ha.clone(), hc.clone());
    let mut s = PolicyScratch::new(h);
    let mut s2 = PolicyScratch::with_batch(h, 64);
    let (mut want_values, mut want_states) = (Vec::new(), Vec::new());
    for t in 0..steps {
        let row = &rows[t * OBS_DIM..(t + 1) * OBS_DIM];
        want_states.push(bits(&hc));
        let joint = frozen.step(row, &mut ha, &mut hc, &mut s);
        want_values.push(joint.value.to_bits());
        let mut alone = [zero];
        frozen.act_batch(row, &mut ha2, &mut s2, &mut alone);
        assert_eq!(
            bits(&alone[0].log_probs),
            bits(&joint.log_probs),
            "step {t}"
        );
        assert!(alone[0].value.is_nan());
    }
    assert_eq!(bits(&ha2), bits(&ha));
    let (mut hc2, mut values) = (hc0, vec![0.0f32; steps]);
    let mut states = Vec::new();
    frozen.values(&rows, &mut hc2, &mut s2, &mut values, &mut |_, hc| {
        states.push(bits(hc))
    });
    assert_eq!(bits(&values), want_values);
    assert_eq!(states, want_states);
    assert_eq!(bits(&hc2), bits(&hc));
}

#[test]
fn network_forward_and_gradients_match_the_plain_composition() {
    let ac = ActorCritic::init(16, 11).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(12);
    let (b, l) = (4, 6);
    let obs = Tensor::from_vec(
        rand_vec(&mut rng, b * l * OBS_DIM, 1.0),
        (b, l, OBS_DIM),
        &Device::Cpu,
    )
    .unwrap();
    let h0 = Tensor::from_vec(rand_vec(&mut rng, b * 16, 0.5), (b, 16), &Device::Cpu).unwrap();
    for net in [&ac.actor, &ac.critic] {
        let (yf, lf) = net.forward_seq(&obs, &h0).unwrap();
        let (yp, lp) = net.forward_seq_plain(&obs, &h0).unwrap();
        // the replay is bitwise deterministic: the update takes θ_old of its first
        // minibatch from the same forward it differentiates
        let (again, _) = net.forward_seq(&obs, &h0).unwrap();
        let bits = |t: &Tensor| flat(t).iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&yf), bits(&again));
        for (a, b) in flat(&yf)
            .iter()
            .chain(&flat(&lf))
            .zip(flat(&yp).iter().chain(&flat(&lp)))
        {
            assert!((a - b).abs() <= 1e-5 * b.abs().max(1.0), "{a} vs {b}");
        }
        let gf = yf.sqr().unwrap().sum_all().unwrap().backward().unwrap();
        let gp = yp.sqr().unwrap().sum_all().unwrap().backward().unwrap();
        for v in net.vars() {
            let (a, b) = (
                flat(gf.get(v.as_tensor()).unwrap()),
                flat(gp.get(v.as_tensor()).unwrap()),
            );
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-4 * y.abs().max(1.0), "{x} vs {y}");
            }
        }
    }
}
