//! Renderer speed (docs/RENDER.md, the figures and the machine): frames a second at 512 × 384
//! (target ≥ 25 per core) and 256 × 192 (≥ 100 per core), on one thread and on two, for
//! frames of a ground-truth episode (50× at the start, 400× from step ≈ 15 on) and for a
//! 50× and a 400× frame alone; beside them the simulator's own step, the cost the
//! renderer adds to. The group `render-cpu` measures the one-thread cases in the process's
//! CPU time instead of wall time (on a shared machine that is the per-core cost, whatever
//! else runs beside it), in every SIMD build this CPU runs (`baseline`, and `avx2` where
//! the CPU has it; the builds give the same bits, `tests/it/bits.rs`).

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use aerotrack_render::{FrameState, RenderSettings, Renderer, Scene, SimdBuild};
use aerotrack_sim::{Env, GroundTruthController, Scenario, SimConfig, StepInfo};
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// The process's CPU time (all its threads), as a criterion measurement.
struct CpuTime;

fn cpu_now() -> Duration {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ProcessCPUTime);
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

impl Measurement for CpuTime {
    type Intermediate = Duration;
    type Value = Duration;
    fn start(&self) -> Duration {
        cpu_now()
    }
    fn end(&self, i: Duration) -> Duration {
        cpu_now().saturating_sub(i)
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

/// Milliseconds of CPU time, and frames per CPU-second.
struct CpuFormatter;

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, _typical: f64, values: &mut [f64]) -> &'static str {
        for v in values {
            *v *= 1e-6;
        }
        "ms cpu"
    }
    fn scale_throughputs(&self, _typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match *t {
            Throughput::Elements(n) => n as f64,
            _ => 1.0,
        };
        for v in values {
            *v = n * 1e9 / *v;
        }
        "frames/cpu-s"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

fn episode() -> Vec<StepInfo> {
    let cfg = Scenario::builtin("random")
        .and_then(|s| s.apply(&SimConfig::default()))
        .expect("built-in scenario");
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    env.episode(&mut gt, 3, 400).map(|f| f.info).collect()
}

fn states(infos: &[StepInfo]) -> Vec<FrameState> {
    (1..infos.len())
        .step_by(8)
        .map(|k| FrameState::from_step(&infos[k], Some(&infos[k - 1])))
        .collect()
}

fn render(c: &mut Criterion) {
    let infos = episode();
    let all = states(&infos);
    let cfg = SimConfig::default();
    let mut g = c.benchmark_group("render");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Elements(1));
    for (w, h) in [(512u32, 384u32), (256, 192)] {
        for threads in [1usize, 2] {
            let settings = RenderSettings {
                width: w,
                height: h,
                threads,
                ..RenderSettings::for_config(&cfg)
            };
            let scene = Scene::new(3, &settings).expect("scene");
            let mut r = Renderer::new(&cfg.camera, &cfg.target, &settings).expect("renderer");
            let mut frame = Default::default();
            let mut k = 0usize;
            g.bench_function(format!("{w}x{h}/threads{threads}/episode"), |b| {
                b.iter(|| {
                    r.render_into(&scene, &all[k % all.len()], &mut frame);
                    k += 1;
                    black_box(frame.truth.vehicle_pixels)
                })
            });
            for zoom in [50.0, 400.0] {
                let mut s = all[all.len() / 2];
                s.pose.zoom = zoom;
                g.bench_function(format!("{w}x{h}/threads{threads}/zoom{zoom}"), |b| {
                    b.iter(|| {
                        r.render_into(&scene, black_box(&s), &mut frame);
                        black_box(frame.truth.vehicle_pixels)
                    })
                });
            }
        }
    }
    g.finish();

    let cfg = Scenario::builtin("random")
        .and_then(|s| s.apply(&SimConfig::default()))
        .expect("built-in scenario");
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    env.reset(0);
    let mut seed = 0;
    let mut g = c.benchmark_group("sim");
    g.throughput(Throughput::Elements(1));
    g.bench_function("step+ground-truth-act", |b| {
        b.iter(|| {
            use aerotrack_sim::Controller;
            let a = gt.act(env.observation(), env.info());
            let r = env.step(&a);
            if r.truncated {
                seed += 1;
                env.reset(seed);
            }
            black_box(r.reward)
        })
    });
    g.finish();
}

/// The one-thread renders in CPU time.
fn render_cpu(c: &mut Criterion<CpuTime>) {
    let infos = episode();
    let all = states(&infos);
    let cfg = SimConfig::default();
    let mut g = c.benchmark_group("render-cpu");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Elements(1));
    for (w, h) in [(512u32, 384u32), (256, 192)] {
        let settings = RenderSettings {
            width: w,
            height: h,
            ..RenderSettings::for_config(&cfg)
        };
        let scene = Scene::new(3, &settings).expect("scene");
        for build in SimdBuild::available() {
            let mut r = Renderer::new(&cfg.camera, &cfg.target, &settings).expect("renderer");
            r.set_simd(build).expect("a build this CPU runs");
            let mut frame = Default::default();
            let mut k = 0usize;
            let name = format!("{w}x{h}/threads1/episode/{}", build.name());
            g.bench_function(name, |b| {
                b.iter(|| {
                    r.render_into(&scene, &all[k % all.len()], &mut frame);
                    k += 1;
                    black_box(frame.truth.vehicle_pixels)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, render);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(CpuTime);
    targets = render_cpu
}
criterion_main!(benches, cpu);
