//! criterion benchmarks of the hot paths at the paper's sizes: Wilcoxon and Cliff's delta on
//! 12 000 pairs, Scott-Knott ESD on 7 treatments of 12 000 values, and the agent-level
//! bootstrap at a study's size (25 agents × 7 scenarios, 10,000 replicates, one thread).
//! Throughput is in input values (elements) per second.

use std::hint::black_box;

use aerotrack_stats::{
    Aggregate, BootstrapOptions, CliffAlgorithm, CliffOptions, Method, Resampling, ScoreMatrix,
    SkOptions, SkPairs, SkVersion, WilcoxonOptions, aggregate_interval, cliff_delta,
    improvement_interval, sk_esd, wilcoxon,
};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_main};

/// The paper's sample size per treatment.
const N: usize = 12_000;

/// xorshift64* with Box-Muller: deterministic normal samples without a rand dependency.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn sample(&mut self, mean: f64, sd: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|_| {
                let (u, v) = (self.uniform(), self.uniform());
                mean + sd * (-2.0 * libm::log(u)).sqrt() * libm::cos(std::f64::consts::TAU * v)
            })
            .collect()
    }
}

fn bench_wilcoxon(c: &mut Criterion) {
    let mut rng = Normal(0x5eed_0001);
    let x = rng.sample(0.0, 1.0, N);
    let y = rng.sample(0.05, 1.0, N);
    let mut group = c.benchmark_group("wilcoxon");
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function(BenchmarkId::new("auto_asymptotic", N), |b| {
        b.iter(|| {
            wilcoxon(
                black_box(&x),
                Some(black_box(&y)),
                &WilcoxonOptions::default(),
            )
        })
    });
    // The exact DP at a moderate n (statistic near the centre: the whole half distribution).
    let n_exact = 500;
    let exact = WilcoxonOptions {
        method: Method::Exact,
        ..Default::default()
    };
    group.throughput(Throughput::Elements(n_exact as u64));
    group.bench_function(BenchmarkId::new("exact", n_exact), |b| {
        b.iter(|| {
            wilcoxon(
                black_box(&x[..n_exact]),
                Some(black_box(&y[..n_exact])),
                &exact,
            )
        })
    });
    group.finish();
}

fn bench_cliff(c: &mut Criterion) {
    let mut rng = Normal(0x5eed_0002);
    let x = rng.sample(0.0, 1.0, N);
    let y = rng.sample(0.1, 1.0, N);
    let mut group = c.benchmark_group("cliff_delta");
    group.throughput(Throughput::Elements(2 * N as u64));
    for (name, algorithm) in [
        ("naive", CliffAlgorithm::Naive),
        ("effsize_default", CliffAlgorithm::EffsizeDefault),
    ] {
        let options = CliffOptions {
            algorithm,
            ..Default::default()
        };
        group.bench_function(BenchmarkId::new(name, N), |b| {
            b.iter(|| cliff_delta(black_box(&x), black_box(&y), &options))
        });
    }
    group.finish();
}

fn bench_sk_esd(c: &mut Criterion) {
    let mut rng = Normal(0x5eed_0003);
    // Seven treatments: two clusters plus separated ones, so the tree has several levels.
    let means = [0.0, 0.01, 0.3, 0.31, 0.6, 1.0, 1.02];
    let treatments: Vec<(String, Vec<f64>)> = means
        .iter()
        .enumerate()
        .map(|(i, &m)| (format!("T{i}"), rng.sample(m, 1.0, N)))
        .collect();
    let mut group = c.benchmark_group("sk_esd");
    group.throughput(Throughput::Elements((means.len() * N) as u64));
    for (name, version, pairs) in [
        ("p", SkVersion::P, SkPairs::Endpoints),
        ("p_all_pairs", SkVersion::P, SkPairs::All),
        ("np", SkVersion::Np, SkPairs::Endpoints),
        ("o", SkVersion::O, SkPairs::Endpoints),
    ] {
        let options = SkOptions {
            version,
            pairs,
            ..Default::default()
        };
        group.bench_function(BenchmarkId::new(name, "7x12000"), |b| {
            b.iter(|| sk_esd(black_box(&treatments), &options))
        });
    }
    group.finish();
}

fn bench_agents(c: &mut Criterion) {
    let mut rng = Normal(0x5eed_0004);
    let rows = |rng: &mut Normal, mean| -> Vec<Vec<f64>> {
        (0..25).map(|_| rng.sample(mean, 0.02, 7)).collect()
    };
    let x = ScoreMatrix::from_agents("x", &rows(&mut rng, 0.12)).expect("finite");
    let y = ScoreMatrix::from_agents("y", &rows(&mut rng, 0.13)).expect("finite");
    let mut group = c.benchmark_group("agents");
    group.throughput(Throughput::Elements(25 * 7));
    for (name, resampling) in [
        ("joint", Resampling::Joint),
        ("per_scenario", Resampling::PerScenario),
    ] {
        let o = BootstrapOptions {
            resampling,
            ..Default::default()
        };
        group.bench_function(BenchmarkId::new(format!("iqm_{name}"), "25x7"), |b| {
            b.iter(|| aggregate_interval(black_box(&x), Aggregate::Iqm, &o))
        });
        group.bench_function(
            BenchmarkId::new(format!("improvement_{name}"), "25v25x7"),
            |b| b.iter(|| improvement_interval(black_box(&x), black_box(&y), &o)),
        );
    }
    group.finish();
}

/// Runs every benchmark: what `criterion_group!` expands to, but documented (the workspace
/// denies missing docs and the macro's `pub fn` has none).
fn benches() {
    let mut c = Criterion::default().configure_from_args();
    bench_wilcoxon(&mut c);
    bench_cliff(&mut c);
    bench_sk_esd(&mut c);
    bench_agents(&mut c);
    c.final_summary();
}

criterion_main!(benches);
