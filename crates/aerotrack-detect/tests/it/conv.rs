//! The convolution against candle's conv2d (forward and its autodiff backward), against
//! finite differences, and bitwise across the SIMD levels this CPU has.

use aerotrack_detect::conv::{Conv2d, conv2d};
use aerotrack_kernels::SimdLevel;
use candle_core::{Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// One case's sizes: (N, C, H, W, O, k, stride, pad).
type Case = (usize, usize, usize, usize, usize, usize, usize, usize);

/// Odd sizes, strides and paddings, a 1 × 1 kernel, a
/// kernel as large as the padded input, and a product longer than the kernels' block of 256.
const CASES: [Case; 7] = [
    (2, 3, 9, 7, 4, 3, 1, 1),
    (1, 1, 8, 8, 1, 3, 2, 1),
    (3, 5, 11, 13, 6, 3, 2, 0),
    (2, 4, 6, 5, 3, 1, 1, 0),
    (1, 2, 5, 5, 2, 5, 1, 2),
    (1, 3, 4, 4, 2, 6, 1, 1),
    (2, 32, 12, 10, 8, 3, 1, 1),
];

fn random(rng: &mut Pcg64, dims: &[usize]) -> Tensor {
    let n = dims.iter().product();
    let v: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    Tensor::from_vec(v, dims, &Device::Cpu).unwrap()
}

fn values(t: &Tensor) -> Vec<f32> {
    t.flatten_all().unwrap().to_vec1::<f32>().unwrap()
}

/// max |a − b| / (1 + max |b|): a relative error that tolerates zeros.
fn rel_err(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len(), "lengths differ");
    let scale = 1.0 + b.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f32, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

struct Operands {
    x: Tensor,
    w: Tensor,
    b: Tensor,
    /// The upstream gradient (the loss is Σ y·r).
    r: Tensor,
    op: Conv2d,
}

fn operands(case: usize) -> Operands {
    let (n, c, h, w, o, k, s, p) = CASES[case];
    let mut rng = Pcg64::seed_from_u64(case as u64 + 17);
    let op = Conv2d::new(s, p);
    let (ho, wo) = (op.out_size(h, k).unwrap(), op.out_size(w, k).unwrap());
    Operands {
        x: random(&mut rng, &[n, c, h, w]),
        w: random(&mut rng, &[o, c, k, k]),
        b: random(&mut rng, &[o]),
        r: random(&mut rng, &[n, o, ho, wo]),
        op,
    }
}

/// The output and the three gradients of Σ conv(x)·r, by our op or by candle's.
fn run(ops: &Operands, ours: Option<Conv2d>) -> [Vec<f32>; 4] {
    let (x, w, b) = (
        Var::from_tensor(&ops.x).unwrap(),
        Var::from_tensor(&ops.w).unwrap(),
        Var::from_tensor(&ops.b).unwrap(),
    );
    let y = match ours {
        Some(op) => conv2d(&x, &w, &b, op).unwrap(),
        None => x
            .conv2d(&w, ops.op.pad, ops.op.stride, 1, 1)
            .unwrap()
            .broadcast_add(&b.reshape((1, (), 1, 1)).unwrap())
            .unwrap(),
    };
    let loss = (&y * &ops.r).unwrap().sum_all().unwrap();
    let g = loss.backward().unwrap();
    [
        values(&y),
        values(g.get(&x).unwrap()),
        values(g.get(&w).unwrap()),
        values(g.get(&b).unwrap()),
    ]
}

#[test]
fn forward_and_backward_match_candles_conv2d() {
    for (case, sizes) in CASES.iter().enumerate() {
        let ops = operands(case);
        let ours = run(&ops, Some(ops.op));
        let theirs = run(&ops, None);
        for (what, (a, b)) in ["y", "dx", "dw", "db"].iter().zip(ours.iter().zip(&theirs)) {
            let e = rel_err(a, b);
            assert!(e < 2e-6, "case {case} {sizes:?}: {what} differs by {e}");
        }
        assert!(
            ours[1].iter().any(|v| *v != 0.0),
            "case {case}: a zero input gradient"
        );
    }
}

#[test]
fn gradients_match_finite_differences() {
    // in f64 on the side: the loss Σ conv(x)·r is linear in each operand, so a central
    // difference of the f32 op is exact up to the op's own rounding
    let ops = operands(0);
    let [_, dx, dw, db] = run(&ops, Some(ops.op));
    let loss = |x: &Tensor, w: &Tensor, b: &Tensor| -> f64 {
        let y = conv2d(x, w, b, ops.op).unwrap();
        values(&y)
            .iter()
            .zip(values(&ops.r))
            .map(|(y, r)| f64::from(*y) * f64::from(r))
            .sum()
    };
    let h = 1e-2f32;
    let nudge = |t: &Tensor, i: usize, d: f32| -> Tensor {
        let mut v = values(t);
        v[i] += d;
        Tensor::from_vec(v, t.dims(), &Device::Cpu).unwrap()
    };
    for (name, t, grad) in [("x", &ops.x, &dx), ("w", &ops.w, &dw), ("b", &ops.b, &db)] {
        for i in (0..grad.len()).step_by(grad.len() / 7 + 1) {
            let (plus, minus) = match name {
                "x" => (
                    loss(&nudge(t, i, h), &ops.w, &ops.b),
                    loss(&nudge(t, i, -h), &ops.w, &ops.b),
                ),
                "w" => (
                    loss(&ops.x, &nudge(t, i, h), &ops.b),
                    loss(&ops.x, &nudge(t, i, -h), &ops.b),
                ),
                _ => (
                    loss(&ops.x, &ops.w, &nudge(t, i, h)),
                    loss(&ops.x, &ops.w, &nudge(t, i, -h)),
                ),
            };
            let fd = (plus - minus) / (2.0 * f64::from(h));
            let g = f64::from(grad[i]);
            assert!(
                (fd - g).abs() < 1e-3 * (1.0 + g.abs()),
                "d loss / d {name}[{i}]: finite difference {fd}, op {g}"
            );
        }
    }
}

#[test]
fn every_simd_level_gives_the_same_bits() {
    let levels = SimdLevel::available();
    assert!(levels.contains(&SimdLevel::Baseline));
    for case in 0..CASES.len() {
        let ops = operands(case);
        let base = run(&ops, Some(ops.op.at_level(SimdLevel::Baseline)));
        for &level in &levels[1..] {
            let other = run(&ops, Some(ops.op.at_level(level)));
            for (what, (a, b)) in ["y", "dx", "dw", "db"].iter().zip(base.iter().zip(&other)) {
                let same = a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits());
                assert!(
                    same,
                    "case {case}: {what} at {level} is not the baseline's bits"
                );
            }
        }
    }
}

#[test]
fn an_image_gives_the_same_bits_alone_and_in_a_batch() {
    let ops = operands(2);
    let all = values(&conv2d(&ops.x, &ops.w, &ops.b, ops.op).unwrap());
    let one = ops.x.narrow(0, 1, 1).unwrap();
    let alone = values(&conv2d(&one, &ops.w, &ops.b, ops.op).unwrap());
    let per_image = all.len() / CASES[2].0;
    assert_eq!(alone.len(), per_image);
    let same = alone
        .iter()
        .zip(&all[per_image..2 * per_image])
        .all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same, "the second image's output depends on the batch");
}

#[test]
fn bad_shapes_are_errors_that_name_them() {
    let dev = &Device::Cpu;
    let z = |d: &[usize]| Tensor::zeros(d, candle_core::DType::F32, dev).unwrap();
    let e = conv2d(
        &z(&[1, 3, 8, 8]),
        &z(&[4, 2, 3, 3]),
        &z(&[4]),
        Conv2d::new(1, 1),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("3 channels") && e.contains("(4, 2, 3, 3)"),
        "{e}"
    );
    let e = conv2d(
        &z(&[1, 1, 2, 2]),
        &z(&[1, 1, 5, 5]),
        &z(&[1]),
        Conv2d::new(1, 0),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("does not fit a 2 × 2 input"), "{e}");
    let e = conv2d(
        &z(&[1, 1, 4, 4]),
        &z(&[1, 1, 3, 3]),
        &z(&[1]),
        Conv2d::new(0, 0),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("stride must be at least 1"), "{e}");
    let e = conv2d(
        &z(&[3, 8, 8]),
        &z(&[1, 3, 3, 3]),
        &z(&[1]),
        Conv2d::new(1, 0),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("(N, C, H, W)"), "{e}");
}
