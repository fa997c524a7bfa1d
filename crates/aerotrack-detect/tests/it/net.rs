//! The network's shapes and bits, and a tiny learning check: it learns where a bright
//! square's centre is.

use aerotrack_detect::loss::focal_loss;
use aerotrack_detect::net::{Net, STRIDE};
use aerotrack_kernels::Adam;
use candle_core::{Device, Tensor};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

fn net(seed: u64) -> Net {
    let mut rng = Pcg64::seed_from_u64(seed);
    Net::new(move || rng.random_range(-1.0f32..1.0)).unwrap()
}

#[test]
fn the_heads_are_a_quarter_of_the_input() {
    let n = net(0);
    assert!(
        (15_000..60_000).contains(&n.parameters()),
        "{}",
        n.parameters()
    );
    let x = Tensor::zeros((2, 3, 48, 64), candle_core::DType::F32, &Device::Cpu).unwrap();
    let out = n.forward(&x).unwrap();
    assert_eq!(out.heat.dims(), &[2, 1, 48 / STRIDE, 64 / STRIDE]);
    assert_eq!(out.size.dims(), &[2, 4, 48 / STRIDE, 64 / STRIDE]);
}

#[test]
fn inference_gives_the_training_forwards_bits() {
    let n = net(1);
    let mut rng = Pcg64::seed_from_u64(8);
    let v: Vec<f32> = (0..2 * 3 * 32 * 48)
        .map(|_| rng.random_range(-0.5f32..0.5))
        .collect();
    let x = Tensor::from_vec(v, (2, 3, 32, 48), &Device::Cpu).unwrap();
    let (a, b) = (n.forward(&x).unwrap(), n.infer(&x).unwrap());
    for (p, q) in [(&a.heat, &b.heat), (&a.size, &b.size)] {
        let (p, q): (Vec<f32>, Vec<f32>) = (
            p.flatten_all().unwrap().to_vec1().unwrap(),
            q.flatten_all().unwrap().to_vec1().unwrap(),
        );
        assert!(p.iter().zip(&q).all(|(u, w)| u.to_bits() == w.to_bits()));
    }
}

/// Images of noise with one bright 6 × 6 square each, and their centre heatmaps (1 at the
/// square's cell, 0 elsewhere).
fn squares(rng: &mut Pcg64, n: usize, side: usize) -> (Tensor, Tensor, Vec<usize>) {
    let cells = side / STRIDE;
    let mut x = vec![0.0f32; n * 3 * side * side];
    let mut y = vec![0.0f32; n * cells * cells];
    let mut at = Vec::new();
    for i in 0..n {
        let (cx, cy) = (
            rng.random_range(1..cells - 1),
            rng.random_range(1..cells - 1),
        );
        for c in 0..3 {
            for py in 0..side {
                for px in 0..side {
                    let inside = px / STRIDE == cx && py / STRIDE == cy;
                    let noise = rng.random_range(-0.2f32..0.2);
                    x[((i * 3 + c) * side + py) * side + px] =
                        noise + if inside { 1.0 } else { 0.0 };
                }
            }
        }
        let cell = cy * cells + cx;
        y[i * cells * cells + cell] = 1.0;
        at.push(cell);
    }
    let dev = &Device::Cpu;
    (
        Tensor::from_vec(x, (n, 3, side, side), dev).unwrap(),
        Tensor::from_vec(y, (n, 1, cells, cells), dev).unwrap(),
        at,
    )
}

#[test]
fn it_learns_where_a_square_is_and_repeats_its_bits() {
    let train = |seed: u64| -> Vec<f32> {
        let n = net(seed);
        let vars = n.vars();
        let mut adam = Adam::new(&vars, 3e-3, 0.9, 0.999, 1e-8);
        let mut rng = Pcg64::seed_from_u64(99);
        for _ in 0..60 {
            let (x, y, _) = squares(&mut rng, 4, 32);
            let loss = (focal_loss(&n.forward(&x).unwrap().heat, &y).unwrap() / 4.0).unwrap();
            let g = loss.backward().unwrap();
            adam.step(&vars, &g, 10.0).unwrap();
        }
        let (x, _, at) = squares(&mut Pcg64::seed_from_u64(1234), 8, 32);
        let heat = n.forward(&x).unwrap().heat.flatten_from(1).unwrap();
        let found = heat.argmax(1).unwrap().to_vec1::<u32>().unwrap();
        let hits = found
            .iter()
            .zip(&at)
            .filter(|(f, a)| **f as usize == **a)
            .count();
        assert!(
            hits >= 7,
            "the heat's peak is the square's cell in {hits} of 8 held-out images"
        );
        heat.flatten_all().unwrap().to_vec1().unwrap()
    };
    let (a, b) = (train(3), train(3));
    assert!(
        a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()),
        "two runs differ"
    );
}
