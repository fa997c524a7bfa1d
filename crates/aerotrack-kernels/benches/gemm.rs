//! What the fixed order costs: our matrix product (`aerotrack_kernels::gemm`) at each SIMD
//! level against candle's `matmul` (the `gemm` crate, which picks its kernels by CPU), on
//! the networks' shapes. Run with `RAYON_NUM_THREADS=1` so candle stays on one thread as
//! ours does.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use aerotrack_kernels::SimdLevel;
use aerotrack_kernels::gemm::{Start, sgemm_at};
use candle_core::{Device, Tensor};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// (name, m, n, k, A transposed): a linear layer's forward at 1, 64 and 256 rows (at few
/// rows, packing the weight is most of the work), the GRU's input projection, one
/// recurrent step of 16 sequences, and a weight gradient over 4,096 rows.
const SHAPES: [(&str, usize, usize, usize, bool); 6] = [
    ("fc_1x128x128", 1, 128, 128, false),
    ("fc_64x128x128", 64, 128, 128, false),
    ("fc_256x128x128", 256, 128, 128, false),
    ("gru_in_256x384x128", 256, 384, 128, false),
    ("gru_step_16x384x128", 16, 384, 128, false),
    ("grad_128x128x4096", 128, 128, 4096, true),
];

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("gemm");
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    for (name, m, n, k, ta) in SHAPES {
        let a: Vec<f32> = (0..m * k).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        let w: Vec<f32> = (0..n * k).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        // A is (m × k), or stored as its transpose (k × m) for the gradient; B is Wᵀ
        // (a layer's weight, n × k) or, for the gradient, the layer's input (k × n)
        let a_s = if ta { (1, m) } else { (k, 1) };
        let b_s = if ta { (n, 1) } else { (1, k) };
        let mut out = vec![0.0f32; m * n];
        for level in SimdLevel::available() {
            g.bench_function(format!("{name}/ours_{level}"), |b| {
                b.iter(|| {
                    sgemm_at(level, (m, n, k), &mut out, n, Start::Zero, &a, a_s, &w, b_s);
                    std::hint::black_box(&out);
                })
            });
        }
        let dev = Device::Cpu;
        let at = if ta {
            Tensor::from_slice(&a, (k, m), &dev).unwrap().t().unwrap()
        } else {
            Tensor::from_slice(&a, (m, k), &dev).unwrap()
        };
        let wt = if ta {
            Tensor::from_slice(&w, (k, n), &dev).unwrap()
        } else {
            Tensor::from_slice(&w, (n, k), &dev).unwrap().t().unwrap()
        };
        g.bench_function(format!("{name}/candle"), |b| {
            b.iter(|| std::hint::black_box(at.matmul(&wt).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(gemm, benches);
criterion_main!(gemm);
