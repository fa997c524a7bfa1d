//! Simulator speed (targets in docs/MODEL.md §0): one `Env` step with the teacher on one
//! thread, and a `VecEnv` batch of 64, 256 and 1024 environments on 1 and 2 threads,
//! back to back and with the caller busy for 20 or 200 µs between batches, and the
//! ceiling of two threads (each stepping half the batch on its own), reported as steps per
//! second.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use aerotrack_sim::{
    Action, AutoReset, Controller, Env, GroundTruthController, Scenario, SimConfig, StepBuffers,
    VecEnv,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn config(name: &str) -> aerotrack_sim::ValidConfig {
    Scenario::builtin(name)
        .and_then(|s| s.apply(&SimConfig::default()))
        .expect("built-in scenario")
}

/// A fixed cycle of discrete actions, so the camera keeps moving and zooming.
fn actions(n: usize) -> Vec<Action> {
    (0..n)
        .map(|i| {
            let a = (i * 7 % 5) as i8 - 2;
            Action::Discrete([a, -a / 2, 0, ((i / 40) % 3) as i8 - 1])
        })
        .collect()
}

fn env_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("env");
    g.throughput(Throughput::Elements(1));
    for name in ["random", "vibration"] {
        let cfg = config(name);
        let mut env = Env::new(&cfg);
        let acts = actions(400);
        let mut k = 0usize;
        let mut seed = 0u64;
        g.bench_function(format!("step/{name}"), |b| {
            b.iter(|| {
                let r = env.step(black_box(&acts[k % 400]));
                k += 1;
                if r.truncated {
                    seed += 1;
                    env.reset(seed);
                }
                black_box(r.reward)
            })
        });
        let mut gt = GroundTruthController::new(cfg.get());
        env.reset(0);
        g.bench_function(format!("step+ground-truth-act/{name}"), |b| {
            b.iter(|| {
                let a = gt.act(env.observation(), env.info());
                let r = env.step(&a);
                if r.truncated {
                    seed += 1;
                    env.reset(seed);
                }
                black_box(r.reward)
            })
        });
    }
    g.finish();
}

/// `n` environments of `cfg` on `threads` threads, auto-resetting on the next step.
fn next_step_vec_env(cfg: &aerotrack_sim::ValidConfig, n: usize, threads: usize) -> VecEnv {
    VecEnv::new(cfg, n, 1)
        .and_then(|v| v.with_threads(threads))
        .expect("vec env")
        .with_autoreset(AutoReset::NextStep)
}

fn vec_env(c: &mut Criterion) {
    let mut g = c.benchmark_group("vec_env");
    let cfg = config("random");
    for n in [64, 256, 1024] {
        g.throughput(Throughput::Elements(n as u64));
        for threads in [1, 2] {
            let mut venv = next_step_vec_env(&cfg, n, threads);
            let acts = actions(n);
            let (mut obs, mut rew, mut trunc) = (vec![[0.0; 5]; n], vec![0.0; n], vec![false; n]);
            g.bench_function(format!("batch{n}/threads{threads}"), |b| {
                b.iter(|| {
                    let mut out = StepBuffers {
                        observations: &mut obs,
                        rewards: &mut rew,
                        truncated: &mut trunc,
                        final_observations: None,
                    };
                    venv.step(&acts, &mut out).expect("buffers of n rows");
                    black_box(rew[0])
                })
            });
        }
    }
    // What two threads can give on this machine: two threads each stepping a VecEnv of
    // its own half, with no hand-off between them (the time of a batch of both halves).
    let mut halves = [0, 1].map(|_| {
        VecEnv::new(&cfg, 128, 1)
            .expect("vec env")
            .with_autoreset(AutoReset::NextStep)
    });
    let acts = actions(128);
    g.throughput(Throughput::Elements(256));
    g.bench_function("batch256/ceiling-two-halves", |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            std::thread::scope(|s| {
                for venv in &mut halves {
                    let acts = &acts;
                    s.spawn(move || {
                        let (mut obs, mut rew, mut trunc) =
                            (vec![[0.0; 5]; 128], vec![0.0; 128], vec![false; 128]);
                        for _ in 0..iters {
                            let mut out = StepBuffers {
                                observations: &mut obs,
                                rewards: &mut rew,
                                truncated: &mut trunc,
                                final_observations: None,
                            };
                            venv.step(acts, &mut out).expect("buffers of n rows");
                            black_box(rew[0]);
                        }
                    });
                }
            });
            start.elapsed()
        })
    });
    // The caller busy between batches for `gap` (drawing actions, a policy's forward), as
    // from Python: only the step is timed. 20 µs is within the workers' spin, 200 µs past
    // it, so there each batch starts with its workers asleep.
    let n = 256;
    g.throughput(Throughput::Elements(n as u64));
    for gap_us in [20, 200] {
        for threads in [1, 2] {
            let mut venv = next_step_vec_env(&cfg, n, threads);
            let acts = actions(n);
            let (mut obs, mut rew, mut trunc) = (vec![[0.0; 5]; n], vec![0.0; n], vec![false; n]);
            let gap = Duration::from_micros(gap_us);
            g.bench_function(format!("batch{n}-gap{gap_us}us/threads{threads}"), |b| {
                b.iter_custom(|iters| {
                    let mut stepping = Duration::ZERO;
                    for _ in 0..iters {
                        let busy = Instant::now();
                        while busy.elapsed() < gap {
                            std::hint::spin_loop();
                        }
                        let mut out = StepBuffers {
                            observations: &mut obs,
                            rewards: &mut rew,
                            truncated: &mut trunc,
                            final_observations: None,
                        };
                        let t = Instant::now();
                        venv.step(&acts, &mut out).expect("buffers of n rows");
                        stepping += t.elapsed();
                        black_box(rew[0]);
                    }
                    stepping
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, env_step, vec_env);
criterion_main!(benches);
