//! What the detector costs: our convolution at each SIMD level against candle's `conv2d` on
//! the network's own layer shapes (forward, and forward with backward), and the whole-frame
//! detector's latency at 256 × 192 and 512 × 384 (an untrained network: the work is the same).
//! Run with `RAYON_NUM_THREADS=1` so candle stays on one thread as ours does.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use aerotrack_detect::conv::{Conv2d, conv2d};
use aerotrack_detect::net::Net;
use aerotrack_detect::train::{Detector, TrainSettings};
use aerotrack_kernels::SimdLevel;
use candle_core::{Device, Tensor, Var};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// (name, N, C, H, W, O, stride): the first layer on a 64 × 64 crop batch of 16, the third
/// (16 → 24) on the same batch, and the third on a whole 512 × 384 frame.
const LAYERS: [(&str, usize, usize, usize, usize, usize, usize); 3] = [
    ("l1_16x3x64x64", 16, 3, 64, 64, 12, 2),
    ("l3_16x16x16x16", 16, 16, 16, 16, 24, 1),
    ("l3_frame_16x96x128", 1, 16, 96, 128, 24, 1),
];

fn random(rng: &mut Pcg64Mcg, dims: &[usize]) -> Tensor {
    let n: usize = dims.iter().product();
    let v: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    Tensor::from_vec(v, dims, &Device::Cpu).unwrap()
}

fn convolutions(c: &mut Criterion) {
    let mut g = c.benchmark_group("conv");
    g.sample_size(20);
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    for (name, n, ch, h, w, o, s) in LAYERS {
        let x = Var::from_tensor(&random(&mut rng, &[n, ch, h, w])).unwrap();
        let wt = Var::from_tensor(&random(&mut rng, &[o, ch, 3, 3])).unwrap();
        let b = Var::from_tensor(&random(&mut rng, &[o])).unwrap();
        for level in SimdLevel::available() {
            let op = Conv2d::new(s, 1).at_level(level);
            g.bench_function(format!("{name}/forward/ours_{level}"), |bch| {
                bch.iter(|| conv2d(&x, &wt, &b, op).unwrap())
            });
            g.bench_function(format!("{name}/backward/ours_{level}"), |bch| {
                bch.iter(|| {
                    conv2d(&x, &wt, &b, op)
                        .unwrap()
                        .sum_all()
                        .unwrap()
                        .backward()
                        .unwrap()
                })
            });
        }
        let candle = || {
            x.conv2d(&wt, 1, s, 1, 1)
                .unwrap()
                .broadcast_add(&b.reshape((1, (), 1, 1)).unwrap())
                .unwrap()
        };
        g.bench_function(format!("{name}/forward/candle"), |bch| bch.iter(candle));
        g.bench_function(format!("{name}/backward/candle"), |bch| {
            bch.iter(|| candle().sum_all().unwrap().backward().unwrap())
        });
    }
    g.finish();
}

fn whole_frames(c: &mut Criterion) {
    let mut g = c.benchmark_group("detect");
    g.sample_size(10);
    let mut rng = Pcg64Mcg::seed_from_u64(2);
    let det = Detector {
        net: Net::new(|| rng.random_range(-1.0f32..1.0)).unwrap(),
        settings: TrainSettings::default(),
        calibration: aerotrack_detect::calibrate::ZoomCalibration::IDENTITY,
    };
    for (w, h) in [(256usize, 192usize), (512, 384)] {
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        g.bench_function(format!("frame_{w}x{h}"), |b| {
            b.iter(|| det.detect(&rgb, (w, h), 0.05).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, convolutions, whole_frames);
criterion_main!(benches);
