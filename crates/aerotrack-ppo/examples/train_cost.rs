//! `train_cost`: trains one agent in memory (no checkpoints, no validation) and prints
//! its episodes, environment steps, update points and minibatch updates, the wall time
//! and an FNV-1a hash of every trained weight, so that the cost per episode of a recipe
//! can be measured under `perf stat` and two builds compared bit for bit
//! (`docs/PERFORMANCE.md`, "One environment").
//!
//! `cargo run --release -p aerotrack-ppo --example train_cost -- RECIPE EPISODES [SRM_DIR]`
//! with RECIPE `paper` (`TrainConfig::paper`), `lockstep` (`TrainConfig::default`) or
//! `ours` (`TrainConfig::ours`); the reward's p_t is the teacher's without SRM_DIR.
//!
//! `train_cost points RECIPE N` times N update points alone on a synthetic pool of the
//! recipe's typical size (`paper`: one episode of 350 steps, as at Algorithm 1's middle
//! point; `lockstep`, `ours`: sixteen of 200 steps and two finished ones of 400, as the
//! lock-step pool between two points), and prints a hash of the weights after them.
//! `TRAIN_COST_THREADS=1` runs the critic's update steps on the calling thread instead of
//! a second one (the recipe's `threads`; the weights do not change).
//! `CANDLE_NUM_THREADS` and `RAYON_NUM_THREADS` must be set (`cargo run` sets both to 1,
//! as the training binaries run): candle's pools otherwise spin beside the update.

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::time::Instant;

use aerotrack_kernels::Adam;
use aerotrack_ppo::update::{Trajectory, update_point};
use aerotrack_ppo::{ActorCritic, RewardModel, TrainConfig, Trainer};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn usage() -> ! {
    eprintln!("usage: train_cost paper|lockstep|ours EPISODES [SRM_DIR]");
    eprintln!("       train_cost points paper|lockstep|ours N");
    std::process::exit(2)
}

fn config(recipe: &str) -> TrainConfig {
    let mut cfg = match recipe {
        "paper" => TrainConfig::paper(),
        "lockstep" => TrainConfig::default(),
        "ours" => TrainConfig::ours(),
        _ => usage(),
    };
    if let Some(t) = std::env::var("TRAIN_COST_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        cfg.threads = t;
    }
    cfg
}

fn fnv(h: &mut u64, ac: &ActorCritic) {
    for net in [&ac.actor, &ac.critic] {
        for v in net.values().expect("weights").iter().flatten() {
            for b in v.to_bits().to_le_bytes() {
                *h ^= u64::from(b);
                *h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
}

/// A trajectory of `len` random steps with the stored states of its chunks.
fn trajectory(rng: &mut Pcg64Mcg, len: usize, cfg: &TrainConfig) -> Trajectory {
    let mut t = Trajectory::default();
    let h = cfg.hidden;
    for i in 0..len {
        if i % cfg.seq_len == 0 {
            let s: Vec<f32> = (0..h).map(|_| rng.random_range(-0.5..0.5)).collect();
            t.chunk_hidden.push((s.clone(), s));
        }
        let mut row = [0.0f32; aerotrack_ppo::config::Inputs::MAX];
        for v in row.iter_mut().take(cfg.inputs.width()) {
            *v = rng.random_range(-0.5..0.5);
        }
        t.obs.push(row);
        t.actions
            .push(std::array::from_fn(|_| rng.random_range(0..5)));
        t.rewards.push(rng.random_range(-0.1..0.1));
        t.values.push(rng.random_range(-1.0..1.0));
    }
    t.finished = true;
    t
}

fn points(recipe: &str, n: u64) {
    let cfg = config(recipe);
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let lens: Vec<usize> = if cfg.envs == 1 {
        vec![350]
    } else {
        [400, 400].into_iter().chain([200; 16]).collect()
    };
    let trajs: Vec<Trajectory> = lens
        .iter()
        .map(|&l| trajectory(&mut rng, l, &cfg))
        .collect();
    let pool: Vec<&Trajectory> = trajs.iter().collect();
    let ac = ActorCritic::init_with(cfg.inputs.width(), cfg.hidden, 3).expect("networks");
    let adam = |vars, lr| Adam::new(vars, lr, cfg.adam_beta1, cfg.adam_beta2, cfg.adam_eps);
    let (mut aa, mut acr) = (
        adam(ac.actor.vars(), cfg.lr_actor),
        adam(ac.critic.vars(), cfg.lr_critic),
    );
    let t0 = Instant::now();
    let mut updates = 0;
    for _ in 0..n {
        let st =
            update_point(&ac, (&mut aa, &mut acr), &pool, (&cfg, false), &mut rng).expect("update");
        updates += st.minibatches;
    }
    let secs = t0.elapsed().as_secs_f64();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    fnv(&mut h, &ac);
    println!(
        "{recipe} points: {n} points, {updates} updates, {secs:.2} s wall, {:.2} ms/point, weights {h:016x}",
        1e3 * secs / n.max(1) as f64
    );
}

fn main() {
    for v in ["CANDLE_NUM_THREADS", "RAYON_NUM_THREADS"] {
        if std::env::var_os(v).is_none() {
            eprintln!("{v} is unset: run under cargo, or set it (1, as the training binaries do)");
            std::process::exit(2)
        }
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("points") {
        let (Some(recipe), Some(Ok(n))) = (args.get(1), args.get(2).map(|n| n.parse::<u64>()))
        else {
            usage()
        };
        return points(recipe, n);
    }
    let (Some(recipe), Some(episodes)) = (args.first(), args.get(1)) else {
        usage()
    };
    let base = config(recipe);
    let Ok(episodes) = episodes.parse::<u64>() else {
        usage()
    };
    let cfg = TrainConfig {
        episodes,
        checkpoint_every: episodes,
        ..base
    };
    let reward = match args.get(2) {
        Some(dir) => RewardModel::srm(std::path::Path::new(dir)).unwrap_or_else(|e| {
            eprintln!("SRM_DIR: {e}");
            std::process::exit(2)
        }),
        None => RewardModel::teacher(),
    };
    let world = aerotrack_sim::World::paper();
    let mut trainer = Trainer::new(cfg, reward, &world).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let t0 = Instant::now();
    if let Err(e) = trainer.train(&mut |_| {}, &mut |_| Ok(())) {
        eprintln!("{e}");
        std::process::exit(1)
    }
    let secs = t0.elapsed().as_secs_f64();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    fnv(&mut h, trainer.networks());
    let st = trainer.state();
    let steps: u64 = st.log.iter().map(|r| u64::from(r.steps)).sum();
    println!(
        "{recipe}: {} episodes, {steps} steps, {} update points, {} updates, {secs:.2} s wall, {:.2} ms/episode, weights {h:016x}",
        st.episodes_done,
        st.update_points,
        st.updates,
        1e3 * secs / st.episodes_done.max(1) as f64
    );
}
