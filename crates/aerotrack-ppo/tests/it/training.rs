//! Training: a tiny run, determinism, the recurrent replay, config errors, the controller.

use aerotrack_kernels::Adam;
use aerotrack_ppo::update::{Trajectory, update_point};
use aerotrack_ppo::{ActorCritic, PpoController, PpoError, RewardModel, TrainConfig, Trainer};
use aerotrack_sim::{Controller, Env, Scenario, SimConfig};
use rand::SeedableRng;

use crate::{tiny, weight_bits};

#[test]
fn a_tiny_run_trains_logs_and_updates() {
    let mut seen = 0;
    let mut t = Trainer::new(
        tiny(),
        RewardModel::teacher(),
        &aerotrack_sim::World::paper(),
    )
    .unwrap();
    let mut segments = 0;
    t.train(&mut |_| seen += 1, &mut |_| {
        segments += 1;
        Ok(())
    })
    .unwrap();
    assert_eq!((seen, segments, t.episodes_done()), (4, 2, 4));
    assert!(t.state().updates > 0);
    let last = t.last_update();
    assert!(last.entropy > 0.0 && last.value_loss.is_finite());
    assert!(
        t.log()
            .iter()
            .all(|r| r.steps == 60 && !r.rsum_stop && (0.0..=1.0).contains(&r.mean_p))
    );
}

#[test]
fn the_same_seed_gives_bitwise_the_same_weights_and_another_seed_does_not() {
    let run_with = |seed: u64, envs: usize, threads: usize| {
        let mut t = Trainer::new(
            TrainConfig {
                seed,
                envs,
                threads,
                ..tiny()
            },
            RewardModel::teacher(),
            &aerotrack_sim::World::paper(),
        )
        .unwrap();
        t.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
        weight_bits(&t)
    };
    let run = |seed: u64, envs: usize| run_with(seed, envs, 2);
    assert_eq!(run(5, 2), run(5, 2));
    // the critic's update on its own thread changes nothing
    assert_eq!(run(5, 2), run_with(5, 2, 1));
    assert_ne!(run(5, 2), run(6, 2));
    // Algorithm 1 proper (one environment) is deterministic too
    assert_eq!(run(5, 1), run(5, 1));
}

#[test]
fn recurrent_replay_reproduces_theta_old_so_the_first_ratio_is_exactly_one() {
    let cfg = TrainConfig {
        hidden: 16,
        minibatch: 64,
        seq_len: 8,
        updates_per_point: 3,
        ..TrainConfig::default()
    };
    let ac = ActorCritic::init(16, 4).unwrap();
    let mut trajs = Vec::new();
    for e in 0..3 {
        let mut t = Trajectory::default();
        for i in 0..29 {
            if i % 8 == 0 {
                t.chunk_hidden.push((
                    (0..16)
                        .map(|k| libm::sinf(k as f32 * 0.1 + e as f32) * 0.3)
                        .collect(),
                    vec![0.0; 16],
                ));
            }
            let x = libm::sinf(i as f32 * 0.3 + e as f32);
            let mut row = [0.0f32; aerotrack_ppo::config::Inputs::MAX];
            row[..5].copy_from_slice(&[x * 0.4, -x * 0.2, 0.125, 1e-4, 1.0]);
            t.obs.push(row);
            t.actions.push([(i % 5) as u8, ((i + e) % 5) as u8, 2, 4]);
            t.rewards.push(0.05 * x);
            t.values.push(0.0);
        }
        t.bootstrap = 0.3;
        trajs.push(t);
    }
    let pool: Vec<&Trajectory> = trajs.iter().collect();
    let mut aa = Adam::new(ac.actor.vars(), 1e-2, 0.9, 0.999, 1e-8);
    let mut acr = Adam::new(ac.critic.vars(), 1e-2, 0.9, 0.999, 1e-8);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    let st = update_point(&ac, (&mut aa, &mut acr), &pool, (&cfg, false), &mut rng).unwrap();
    assert_eq!(st.first_ratio_dev, 0.0);
    assert_eq!(st.minibatches, 3);
    // (that the replay is deterministic and matches the rollout's frozen forward is
    // tested in ops.rs and nets.rs)
    // later minibatches see the policy moved by the earlier steps
    assert!(st.approx_kl > 0.0);
    assert_eq!(st.pool, 87);
}

#[test]
fn bad_configs_name_the_field() {
    let err = |text: &str| {
        TrainConfig::from_toml_str(text, "x.toml")
            .unwrap_err()
            .to_string()
    };
    assert!(err("gamma = 1.5").contains("gamma"));
    assert!(err("lr_actor = nan").contains("lr_actor"));
    assert!(err("envs = 0").contains("envs"));
    assert!(err("minibatch = 250").contains("multiple of seq_len"));
    assert!(err("scenarios = []").contains("scenarios"));
    assert!(err("no_such_field = 1").contains("x.toml"));
    assert!(matches!(
        Trainer::new(
            TrainConfig {
                max_steps: 0,
                ..tiny()
            },
            RewardModel::teacher(),
            &aerotrack_sim::World::paper()
        ),
        Err(PpoError::Invalid { .. })
    ));
    // scenario names are the world's
    let moon = Trainer::new(
        TrainConfig {
            scenarios: vec!["moon".into()],
            ..tiny()
        },
        RewardModel::teacher(),
        &aerotrack_sim::World::paper(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        moon.starts_with("scenarios must be names of the world's scenarios (rectilinear,"),
        "{moon}"
    );
    assert!(TrainConfig::from_toml_str("episodes = 10\nenvs = 4", "ok.toml").is_ok());
}

#[test]
fn the_controller_is_greedy_by_default_resets_its_memory_and_samples_on_request() {
    let mut t = Trainer::new(
        TrainConfig {
            episodes: 2,
            ..tiny()
        },
        RewardModel::teacher(),
        &aerotrack_sim::World::paper(),
    )
    .unwrap();
    t.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
    let cfg = Scenario::builtin("random")
        .unwrap()
        .apply(&SimConfig::default())
        .unwrap();
    let episode = |c: &mut dyn Controller| {
        let mut env = Env::new(&cfg);
        let mut obs = env.reset(11);
        c.reset(11);
        let mut acts = Vec::new();
        for _ in 0..30 {
            let a = c.act(&obs, env.info());
            acts.push(a);
            obs = env.step(&a).observation;
        }
        acts
    };
    let mut greedy = PpoController::new(t.frozen().clone());
    assert_eq!(greedy.name(), "ppo");
    let a = episode(&mut greedy);
    assert_eq!(a, episode(&mut greedy), "reset must clear the GRU state");
    let mut s1 = PpoController::new(t.frozen().clone()).sampling(3);
    let mut s2 = PpoController::new(t.frozen().clone()).sampling(3);
    let b = episode(&mut s1);
    assert_eq!(b, episode(&mut s2));
    assert_ne!(a, b);
}

#[test]
fn our_options_train_deterministically_and_the_controller_reads_them_back() {
    use aerotrack_ppo::config::{Inputs, TrainReward};
    let dir = std::env::temp_dir().join(format!("aerotrack-ppo-ours-{}", std::process::id()));
    for (inputs, reward, memory) in [
        (Inputs::ObservationAction, TrainReward::Degrees, true),
        (
            Inputs::ObservationActionEstimate,
            TrainReward::Degrees,
            true,
        ),
        (Inputs::ObservationEstimate, TrainReward::Degrees, true),
        (Inputs::Observation, TrainReward::Paper, false),
    ] {
        let cfg = TrainConfig {
            inputs,
            reward,
            memory,
            seq_len: if memory { 8 } else { 1 },
            ..tiny()
        };
        let run = || {
            let mut t = Trainer::new(
                cfg.clone(),
                RewardModel::teacher(),
                &aerotrack_sim::World::paper(),
            )
            .unwrap();
            t.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
            t
        };
        let t = run();
        assert_eq!(weight_bits(&t), weight_bits(&run()));
        assert_eq!(t.networks().input(), inputs.width());
        assert!(t.state().updates > 0);
        // the checkpoint holds the input width, and the controller reads as training did
        aerotrack_ppo::checkpoint::save(&t, &dir).unwrap();
        let mut loaded = PpoController::load(&dir).unwrap();
        let mut live = PpoController::from_trainer(&t);
        let env_cfg = Scenario::builtin("s-curve")
            .unwrap()
            .apply(&SimConfig::default())
            .unwrap();
        // the same sampling agent told of a world whose gimbal steps are four times as
        // large: only the filter reads the world, so only the filtered inputs can act
        // otherwise on the same observations and draws
        let mut wide = SimConfig::default();
        wide.gimbal.alpha *= 4.0;
        let mut here = PpoController::from_trainer(&t).sampling(7);
        let mut elsewhere = PpoController::from_trainer(&t).sampling(7).for_world(&wide);
        let mut env = Env::new(&env_cfg);
        // episodes until one action differs (a tiny agent reads the filter's values
        // weakly, so a flip of a draw is rare), at most 10 of 100 steps
        let mut differ = 0;
        for seed in 5..15 {
            let mut obs = env.reset(seed);
            loaded.reset(seed);
            live.reset(seed);
            here.reset(seed);
            elsewhere.reset(seed);
            for _ in 0..100 {
                let a = live.act(&obs, env.info());
                assert_eq!(a, loaded.act(&obs, env.info()));
                differ += usize::from(here.policy_step(&obs) != elsewhere.policy_step(&obs));
                obs = env.step(&a).observation;
            }
            if differ > 0 {
                break;
            }
        }
        assert_eq!(
            differ > 0,
            inputs.has_estimate(),
            "{inputs:?}: {differ} actions differ in the other world"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    // a memoryless run replays one step at a time
    let err = Trainer::new(
        TrainConfig {
            memory: false,
            ..tiny()
        },
        RewardModel::teacher(),
        &aerotrack_sim::World::paper(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("seq_len"), "{err}");
}
