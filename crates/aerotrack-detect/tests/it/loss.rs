//! The focal loss against the same formula composed of candle's f64 ops, and its gradient
//! against candle's autodiff of that composition.

use aerotrack_detect::loss::{ALPHA, BETA, focal_loss};
use candle_core::{DType, Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Logits from −12 to 12 and targets with exact centres (1), bumps and zeros.
fn operands() -> (Vec<f32>, Vec<f32>) {
    let mut rng = Pcg64::seed_from_u64(5);
    let n = 300;
    let z: Vec<f32> = (0..n).map(|_| rng.random_range(-12.0f32..12.0)).collect();
    let y: Vec<f32> = (0..n)
        .map(|i| match i % 5 {
            0 => 1.0,
            1 | 2 => rng.random_range(0.0f32..1.0),
            _ => 0.0,
        })
        .collect();
    (z, y)
}

/// The loss composed of candle's f64 ops, as CenterNet writes it.
fn composed(z: &Tensor, y: &Tensor) -> Tensor {
    let one = Tensor::ones_like(y).unwrap();
    let p = candle_nn_free_sigmoid(z);
    let q = (&one - &p).unwrap();
    let pos = y.ge(1.0).unwrap().to_dtype(DType::F64).unwrap();
    let neg = (&one - &pos).unwrap();
    let lp = (q.powf(f64::from(ALPHA)).unwrap() * p.log().unwrap()).unwrap();
    let w = (&one - y).unwrap().powf(f64::from(BETA)).unwrap();
    let ln = ((w * p.powf(f64::from(ALPHA)).unwrap()).unwrap() * q.log().unwrap()).unwrap();
    ((pos * lp).unwrap() + (neg * ln).unwrap())
        .unwrap()
        .neg()
        .unwrap()
        .sum_all()
        .unwrap()
}

fn candle_nn_free_sigmoid(z: &Tensor) -> Tensor {
    (z.neg().unwrap().exp().unwrap() + 1.0)
        .unwrap()
        .recip()
        .unwrap()
}

#[test]
fn value_and_gradient_match_the_composed_formula() {
    let (z, y) = operands();
    let dev = &Device::Cpu;
    let z32 = Var::from_vec(z.clone(), z.len(), dev).unwrap();
    let y32 = Tensor::from_vec(y.clone(), y.len(), dev).unwrap();
    let ours = focal_loss(&z32, &y32).unwrap();
    let g = ours.backward().unwrap();
    let dz: Vec<f32> = g.get(&z32).unwrap().to_vec1().unwrap();

    let z64 = Var::from_tensor(&z32.to_dtype(DType::F64).unwrap()).unwrap();
    let y64 = y32.to_dtype(DType::F64).unwrap();
    let theirs = composed(&z64, &y64);
    let g64 = theirs.backward().unwrap();
    let dz64: Vec<f64> = g64.get(&z64).unwrap().to_vec1().unwrap();

    let (a, b) = (
        f64::from(ours.to_scalar::<f32>().unwrap()),
        theirs.to_scalar::<f64>().unwrap(),
    );
    assert!(b > 1.0, "the cases carry loss: {b}");
    assert!((a - b).abs() < 1e-5 * b, "loss {a} against {b}");
    for (i, (d, e)) in dz.iter().zip(&dz64).enumerate() {
        let d = f64::from(*d);
        assert!(
            (d - e).abs() < 1e-5 * (1.0 + e.abs()),
            "cell {i}: z {} y {}: {d} against {e}",
            z[i],
            y[i]
        );
    }
}

#[test]
fn extreme_logits_stay_finite() {
    let dev = &Device::Cpu;
    let z = Var::from_vec(vec![-200.0f32, 200.0, -200.0, 200.0], 4, dev).unwrap();
    let y = Tensor::from_vec(vec![1.0f32, 1.0, 0.0, 0.0], 4, dev).unwrap();
    let l = focal_loss(&z, &y).unwrap();
    let v = l.to_scalar::<f32>().unwrap();
    // a confident miss of a centre (z = −200) costs ≈ 200; a confident false heat as much
    assert!((v - 400.0).abs() < 1e-3, "{v}");
    let g: Vec<f32> = l.backward().unwrap().get(&z).unwrap().to_vec1().unwrap();
    assert!(g.iter().all(|v| v.is_finite()), "{g:?}");
    assert_eq!((g[1], g[2]), (0.0, 0.0), "confident and right: no gradient");
}

#[test]
fn mismatched_shapes_are_an_error() {
    let dev = &Device::Cpu;
    let z = Tensor::zeros(4, DType::F32, dev).unwrap();
    let y = Tensor::zeros(5, DType::F32, dev).unwrap();
    let e = focal_loss(&z, &y).unwrap_err().to_string();
    assert!(e.contains("differ in shape"), "{e}");
}
