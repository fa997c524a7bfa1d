//! Simulator speed (targets in docs/MODEL.md §0): one `Env` step with the teacher on one
//! thread, and a `VecEnv` batch of 64, 256 and 1024 environments on 1 and 2 threads,
//! reported as steps per second.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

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

fn vec_env(c: &mut Criterion) {
    let mut g = c.benchmark_group("vec_env");
    let cfg = config("random");
    for n in [64, 256, 1024] {
        g.throughput(Throughput::Elements(n as u64));
        for threads in [1, 2] {
            let mut venv = VecEnv::new(&cfg, n, 1)
                .and_then(|v| v.with_threads(threads))
                .expect("vec env")
                .with_autoreset(AutoReset::NextStep);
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
    g.finish();
}

criterion_group!(benches, env_step, vec_env);
criterion_main!(benches);
