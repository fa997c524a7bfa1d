//! The fused ops: gradients against central finite differences, and values and gradients
//! against the plain candle composition of the same maths.

use aerotrack_kernels::ops;
use candle_core::{D, Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// The multi-discrete head of the tests: four heads of five choices (the agent's).
const HEADS: usize = 4;
const CHOICES: usize = 5;

/// Mish in plain candle operations, x·tanh(softplus(x)) with a stable softplus.
fn plain_mish(x: &Tensor) -> Tensor {
    let softplus = (x.relu().unwrap()
        + (x.abs().unwrap().neg().unwrap().exp().unwrap() + 1.0)
            .unwrap()
            .log()
            .unwrap())
    .unwrap();
    (x * softplus.tanh().unwrap()).unwrap()
}

/// Log-softmax over each head of `(N, HEADS·CHOICES)` logits, as `(N, HEADS, CHOICES)`.
fn log_probs(logits: &Tensor) -> Tensor {
    let n = logits.dim(0).unwrap();
    candle_nn::ops::log_softmax(&logits.reshape((n, HEADS, CHOICES)).unwrap(), D::Minus1).unwrap()
}

fn rand_vec(rng: &mut Pcg64Mcg, n: usize, scale: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

fn var(v: Vec<f32>, dims: &[usize]) -> Var {
    Var::from_vec(v, dims, &Device::Cpu).unwrap()
}

fn flat(t: &Tensor) -> Vec<f32> {
    t.flatten_all().unwrap().to_vec1::<f32>().unwrap()
}

/// Σ cᵢ·yᵢ in f64 (a fixed random projection of the output), the scalar the checks
/// differentiate.
fn project(y: &Tensor, c: &[f32]) -> f64 {
    flat(y)
        .iter()
        .zip(c)
        .map(|(a, b)| f64::from(*a) * f64::from(*b))
        .sum()
}

/// Checks the analytic gradient of Σ c·f(inputs) with respect to every input against a
/// central difference, element by element (f32 inputs, f64 loss).
fn check_finite_differences(
    inputs: &[Var],
    f: &dyn Fn(&[Tensor]) -> Tensor,
    eps: f32,
    tol: f64,
    seed: u64,
) {
    let ts: Vec<Tensor> = inputs.iter().map(|v| v.as_tensor().clone()).collect();
    let y = f(&ts);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let c = rand_vec(&mut rng, y.elem_count(), 1.0);
    let ct = Tensor::from_vec(c.clone(), y.dims(), &Device::Cpu).unwrap();
    let grads = (y * ct).unwrap().sum_all().unwrap().backward().unwrap();
    for (k, v) in inputs.iter().enumerate() {
        let analytic = flat(
            grads
                .get(v.as_tensor())
                .expect("a gradient for every input"),
        );
        let base = flat(v.as_tensor());
        for i in 0..base.len() {
            let at = |delta: f32| {
                let mut p = base.clone();
                p[i] += delta;
                let mut args: Vec<Tensor> = inputs.iter().map(|v| v.as_tensor().detach()).collect();
                args[k] = Tensor::from_vec(p, v.as_tensor().dims(), &Device::Cpu).unwrap();
                project(&f(&args), &c)
            };
            let numeric = (at(eps) - at(-eps)) / (2.0 * f64::from(eps));
            let a = f64::from(analytic[i]);
            assert!(
                (a - numeric).abs() <= tol * (1.0 + numeric.abs()),
                "input {k} element {i}: analytic {a}, finite difference {numeric}"
            );
        }
    }
}

/// Values to `tol_v` and gradients (of the same random projection) to `tol_g` between a
/// fused op and its plain candle composition.
fn check_against_plain(
    inputs: &[Var],
    fused: &dyn Fn(&[Tensor]) -> Tensor,
    plain: &dyn Fn(&[Tensor]) -> Tensor,
    tol_v: f32,
    tol_g: f32,
) {
    let ts: Vec<Tensor> = inputs.iter().map(|v| v.as_tensor().clone()).collect();
    let (yf, yp) = (fused(&ts), plain(&ts));
    assert_eq!(yf.dims(), yp.dims());
    for (a, b) in flat(&yf).iter().zip(flat(&yp)) {
        assert!(
            (a - b).abs() <= tol_v * b.abs().max(1.0),
            "value {a} vs {b}"
        );
    }
    let mut rng = Pcg64Mcg::seed_from_u64(99);
    let c = Tensor::from_vec(
        rand_vec(&mut rng, yf.elem_count(), 1.0),
        yf.dims(),
        &Device::Cpu,
    )
    .unwrap();
    let gf = (yf * &c).unwrap().sum_all().unwrap().backward().unwrap();
    let gp = (yp * &c).unwrap().sum_all().unwrap().backward().unwrap();
    for (k, v) in inputs.iter().enumerate() {
        let (a, b) = (
            flat(gf.get(v.as_tensor()).unwrap()),
            flat(gp.get(v.as_tensor()).unwrap()),
        );
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(
                (x - y).abs() <= tol_g * y.abs().max(1.0),
                "input {k} element {i}: fused {x}, plain {y}"
            );
        }
    }
}

fn linear_inputs(seed: u64) -> Vec<Var> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    vec![
        var(rand_vec(&mut rng, 6 * 5, 1.0), &[6, 5]),
        var(rand_vec(&mut rng, 7 * 5, 0.5), &[7, 5]),
        var(rand_vec(&mut rng, 7, 0.5), &[7]),
    ]
}

fn linear_plain(t: &[Tensor]) -> Tensor {
    t[0].matmul(&t[1].t().unwrap())
        .unwrap()
        .broadcast_add(&t[2])
        .unwrap()
}

#[test]
fn linear_gradients_match_finite_differences_and_plain_candle() {
    let f = |t: &[Tensor]| ops::linear(&t[0], &t[1], &t[2]).unwrap();
    check_finite_differences(&linear_inputs(1), &f, 1e-2, 1e-3, 1);
    check_against_plain(&linear_inputs(2), &f, &linear_plain, 1e-5, 1e-4);
}

#[test]
fn mish_and_tanh_gradients_match_finite_differences_and_plain_candle() {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    // include large magnitudes: the stable forms must stay exact there
    let mut x = rand_vec(&mut rng, 40, 4.0);
    x.extend([-60.0, -19.0, 19.5, 21.0, 60.0]);
    let xs = || vec![var(x.clone(), &[x.len()])];
    let m = |t: &[Tensor]| ops::mish(&t[0]).unwrap();
    check_finite_differences(&xs(), &m, 1e-2, 1e-3, 2);
    check_against_plain(&xs(), &m, &|t: &[Tensor]| plain_mish(&t[0]), 1e-5, 1e-4);
    let th = |t: &[Tensor]| ops::tanh(&t[0]).unwrap();
    check_finite_differences(&xs(), &th, 1e-2, 1e-3, 3);
    check_against_plain(&xs(), &th, &|t: &[Tensor]| t[0].tanh().unwrap(), 1e-5, 1e-4);
}

fn gru_inputs(seed: u64, b: usize, l: usize, k: usize, h: usize) -> Vec<Var> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    vec![
        var(rand_vec(&mut rng, b * l * k, 1.5), &[b, l, k]),
        var(rand_vec(&mut rng, b * h, 0.8), &[b, h]),
        var(rand_vec(&mut rng, 3 * h * k, 0.6), &[3 * h, k]),
        var(rand_vec(&mut rng, 3 * h, 0.5), &[3 * h]),
        var(rand_vec(&mut rng, 3 * h * h, 0.6), &[3 * h, h]),
        var(rand_vec(&mut rng, 3 * h, 0.5), &[3 * h]),
    ]
}

/// One GRU step at a time in plain candle (PyTorch's equations).
fn gru_plain(t: &[Tensor]) -> Tensor {
    let (b, l, k) = t[0].dims3().unwrap();
    let h = t[1].dim(1).unwrap();
    let gi_all = t[0]
        .reshape((b * l, k))
        .unwrap()
        .matmul(&t[2].t().unwrap())
        .unwrap()
        .broadcast_add(&t[3])
        .unwrap()
        .reshape((b, l, 3 * h))
        .unwrap();
    let mut state = t[1].clone();
    let mut outs = Vec::new();
    for s in 0..l {
        let gi = gi_all.narrow(1, s, 1).unwrap().squeeze(1).unwrap();
        let gh = state
            .matmul(&t[4].t().unwrap())
            .unwrap()
            .broadcast_add(&t[5])
            .unwrap();
        let sig = |x: Tensor| candle_nn::ops::sigmoid(&x).unwrap();
        let r = sig((gi.narrow(1, 0, h).unwrap() + gh.narrow(1, 0, h).unwrap()).unwrap());
        let z = sig((gi.narrow(1, h, h).unwrap() + gh.narrow(1, h, h).unwrap()).unwrap());
        let n = (gi.narrow(1, 2 * h, h).unwrap() + (r * gh.narrow(1, 2 * h, h).unwrap()).unwrap())
            .unwrap()
            .tanh()
            .unwrap();
        let one_minus_z = (z.ones_like().unwrap() - &z).unwrap();
        state = ((one_minus_z * &n).unwrap() + (z * &state).unwrap()).unwrap();
        outs.push(state.clone());
    }
    Tensor::stack(&outs, 1).unwrap()
}

#[test]
fn gru_layer_gradients_match_finite_differences_and_plain_candle() {
    let f = |t: &[Tensor]| ops::gru(&t[0], &t[1], (&t[2], &t[3], &t[4], &t[5])).unwrap();
    check_finite_differences(&gru_inputs(4, 2, 3, 2, 3), &f, 1e-2, 2e-3, 4);
    check_against_plain(&gru_inputs(5, 3, 7, 5, 8), &f, &gru_plain, 1e-5, 1e-4);
}

#[test]
fn gru_forward_without_gradients_keeps_nothing_and_gives_the_same_bits() {
    let vars = gru_inputs(9, 3, 5, 4, 24);
    let tracked: Vec<Tensor> = vars.iter().map(|v| v.as_tensor().clone()).collect();
    let fixed: Vec<Tensor> = tracked.iter().map(Tensor::detach).collect();
    let run = |t: &[Tensor]| ops::gru(&t[0], &t[1], (&t[2], &t[3], &t[4], &t[5])).unwrap();
    let (with, without) = (run(&tracked), run(&fixed));
    assert!(with.track_op() && !without.track_op());
    let bits = |t: &Tensor| -> Vec<u32> {
        let v: Vec<f32> = t.flatten_all().unwrap().to_vec1().unwrap();
        v.iter().map(|x| x.to_bits()).collect()
    };
    assert_eq!(bits(&with), bits(&without));
    // the tracked forward still has what its backward pass needs
    let grads = with.sum_all().unwrap().backward().unwrap();
    assert!(vars.iter().all(|v| grads.get(v).is_some()));
}

fn head_inputs(seed: u64, n: usize) -> (Vec<Var>, Tensor) {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let logits = var(rand_vec(&mut rng, n * HEADS * CHOICES, 3.0), &[n, 20]);
    let acts: Vec<u32> = (0..n * HEADS)
        .map(|_| rng.random_range(0..CHOICES as u32))
        .collect();
    (
        vec![logits],
        Tensor::from_vec(acts, (n, HEADS), &Device::Cpu).unwrap(),
    )
}

#[test]
fn policy_head_gradients_match_finite_differences_and_plain_candle() {
    let (x, a) = head_inputs(6, 5);
    let fa = a.clone();
    let f = move |t: &[Tensor]| ops::policy_terms::<HEADS, CHOICES>(&t[0], &fa).unwrap();
    check_finite_differences(&x, &f, 1e-2, 1e-3, 6);
    let (x, a) = head_inputs(7, 33);
    let (fa, pa) = (a.clone(), a.unsqueeze(2).unwrap());
    let f = move |t: &[Tensor]| ops::policy_terms::<HEADS, CHOICES>(&t[0], &fa).unwrap();
    let plain = move |t: &[Tensor]| {
        let lp = log_probs(&t[0]);
        let taken = lp
            .gather(&pa, D::Minus1)
            .unwrap()
            .squeeze(D::Minus1)
            .unwrap()
            .sum(1)
            .unwrap();
        let ent = (lp.exp().unwrap() * &lp)
            .unwrap()
            .sum((1, 2))
            .unwrap()
            .neg()
            .unwrap();
        Tensor::stack(&[taken, ent], 1).unwrap()
    };
    check_against_plain(&x, &f, &plain, 1e-5, 1e-4);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let t = |d: &[usize]| Tensor::zeros(d, candle_core::DType::F32, &Device::Cpu).unwrap();
    assert!(ops::linear(&t(&[2, 3]), &t(&[4, 5]), &t(&[4])).is_err());
    let (w, b) = (t(&[6, 2]), t(&[6]));
    assert!(ops::gru(&t(&[2, 3, 2]), &t(&[2, 3]), (&w, &b, &w, &b)).is_err());
    assert!(
        ops::policy_terms::<HEADS, CHOICES>(&t(&[2, 20]), &t(&[2, 4])).is_err(),
        "f32 actions"
    );
    let bad = Tensor::from_vec(vec![5u32; 8], (2, 4), &Device::Cpu).unwrap();
    assert!(
        ops::policy_terms::<HEADS, CHOICES>(&t(&[2, 20]), &bad).is_err(),
        "action 5"
    );
    let half = Tensor::zeros(3, candle_core::DType::F64, &Device::Cpu).unwrap();
    assert!(ops::mish(&half).is_err());
}

/// The vectorisable exponential every op and the frozen forward use: relative error
/// below 3e-7 against f64 across its range, the clamp at the ends, NaN kept.
#[test]
fn the_fast_exponential_is_accurate_over_its_range() {
    let mut worst = 0.0f64;
    let mut x = -87.0f32;
    while x <= 88.0 {
        let want = libm::exp(f64::from(x));
        let got = f64::from(aerotrack_kernels::math::exp(x));
        worst = worst.max(((got - want) / want).abs());
        x += 0.0137;
    }
    assert!(worst < 3e-7, "worst relative error {worst}");
    assert_eq!(
        aerotrack_kernels::math::exp(-1000.0),
        aerotrack_kernels::math::exp(-87.0)
    );
    assert!(aerotrack_kernels::math::exp(1000.0).is_finite());
    assert!(aerotrack_kernels::math::exp(f32::NAN).is_nan());
}
