//! SRM speed (docs/MODEL.md §0, speed targets): the frozen forward per sample at batch 1 and 256 (target ≤ 1 µs a
//! sample), the candle forward at the same batches for comparison, and one training epoch
//! over the default 21,600-sample training split.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use aerotrack_recognition::train::inputs;
use aerotrack_recognition::{
    DataConfig, FrozenSrm, Normalization, Srm, SrmSample, TrainConfig, Trainer, generate,
};
use aerotrack_sim::{RecognitionQuery, Recognizer, ViewTruth};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};

fn data() -> (Vec<SrmSample>, Vec<SrmSample>) {
    let d =
        generate(&DataConfig::default(), &aerotrack_sim::World::paper()).expect("default design");
    let s = d.split(0.1).expect("split");
    (d.select(&s.train), d.select(&s.val))
}

fn network(train: &[SrmSample]) -> Srm {
    let norm = Normalization::fit(train.iter().map(|s| &s.input)).expect("fit");
    Srm::init(norm, 1).expect("init")
}

fn inference(c: &mut Criterion) {
    let (train, val) = data();
    let srm = network(&train);
    let frozen = FrozenSrm::from_srm(&srm).expect("frozen");
    let queries: Vec<RecognitionQuery> = val[..256]
        .iter()
        .map(|s| RecognitionQuery {
            srm: s.input,
            truth: ViewTruth::default(),
        })
        .collect();
    let xs = inputs(&val[..256]);
    let mut out = vec![0.0f64; 256];

    let mut g = c.benchmark_group("srm-frozen");
    g.throughput(Throughput::Elements(1));
    let mut k = 0usize;
    g.bench_function("batch-1", |b| {
        b.iter(|| {
            k = (k + 1) % 256;
            black_box(frozen.probability(black_box(&queries[k])))
        })
    });
    g.throughput(Throughput::Elements(256));
    g.bench_function("batch-256", |b| {
        b.iter(|| {
            frozen.probability_batch(black_box(&queries), &mut out);
            black_box(out[255])
        })
    });
    g.finish();

    let mut g = c.benchmark_group("srm-candle");
    g.throughput(Throughput::Elements(1));
    g.bench_function("batch-1", |b| {
        b.iter(|| {
            k = (k + 1) % 256;
            black_box(srm.predict(black_box(&xs[k..k + 1])).expect("forward"))
        })
    });
    g.throughput(Throughput::Elements(256));
    g.bench_function("batch-256", |b| {
        b.iter(|| black_box(srm.predict(black_box(&xs)).expect("forward")))
    });
    g.finish();
}

fn training(c: &mut Criterion) {
    let (train, val) = data();
    let mut g = c.benchmark_group("srm-train");
    g.sample_size(10);
    g.throughput(Throughput::Elements(train.len() as u64));
    g.bench_function("epoch-21600", |b| {
        b.iter_batched(
            || Trainer::new(network(&train), TrainConfig::default()).expect("trainer"),
            |mut t| black_box(t.run_epoch(&train, &val).expect("epoch")),
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, inference, training);
criterion_main!(benches);
