//! Integration tests of `aerotrack-ppo` (one binary, so the crate links once).

// the binaries' allocator (docs/PERFORMANCE.md), so the figures and timings are theirs
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod checkpoint;
mod demo;
mod levels;
mod maths;
mod nets;
mod sight;
mod training;

use aerotrack_ppo::TrainConfig;

/// A tiny run: 4 episodes of 60 steps on 2 environments, small networks, updates every 10
/// steps on 32-sample minibatches of 8-step sequences.
pub fn tiny() -> TrainConfig {
    TrainConfig {
        episodes: 4,
        max_steps: 60,
        envs: 2,
        hidden: 8,
        minibatch: 32,
        seq_len: 8,
        update_every: 10,
        checkpoint_every: 2,
        ..TrainConfig::default()
    }
}

/// All weights of a trainer as bits.
pub fn weight_bits(t: &aerotrack_ppo::Trainer) -> Vec<u32> {
    let ac = t.networks();
    let mut v = Vec::new();
    for net in [&ac.actor, &ac.critic] {
        for w in net.values().unwrap() {
            v.extend(w.iter().map(|x| x.to_bits()));
        }
    }
    v
}
