//! Same seed → bitwise the same episode; `VecEnv` equals separate `Env`s for every
//! auto-reset rule and thread count.

use aerotrack_sim::{
    Action, AutoReset, Controller, Env, GroundTruthController, StepBuffers, StepInfo, VecEnv,
};

use crate::{run, scenario};

fn info_bits(i: &StepInfo) -> Vec<u64> {
    let c = i.centre_px.unwrap_or_default();
    [
        c.x,
        c.y,
        i.area_px,
        i.cle_deg().unwrap_or_default(),
        i.teacher_p,
        i.srm.range_m,
        i.srm.aspect_deg,
        i.camera.pan_deg,
        i.camera.tilt_deg,
        i.camera.roll_deg,
        i.camera.zoom,
        i.uav_position.x,
        i.uav_position.y,
        i.vehicle_position.x,
        i.vehicle_position.y,
        i.view.motion_blur_px,
    ]
    .iter()
    .map(|x| x.to_bits())
    .collect()
}

#[test]
fn two_runs_with_one_seed_are_bitwise_identical() {
    for name in ["random", "speed", "direction", "vibration", "robustness"] {
        let cfg = scenario(name);
        let once = || {
            let mut env = Env::new(&cfg);
            let mut gt = GroundTruthController::new(cfg.get());
            run(&mut env, &mut gt, 12345, 400)
                .iter()
                .flat_map(info_bits)
                .collect::<Vec<_>>()
        };
        assert_eq!(once(), once(), "{name}");
    }
}

#[test]
fn different_seeds_give_different_episodes() {
    let cfg = scenario("random");
    let mut env = Env::new(&cfg);
    let mut gt = GroundTruthController::new(cfg.get());
    let a = run(&mut env, &mut gt, 1, 50);
    let b = run(&mut env, &mut gt, 2, 50);
    assert_ne!(a[50].vehicle_position, b[50].vehicle_position);
}

fn obs_bits(o: &[f64; 5]) -> Vec<u64> {
    o.iter().map(|x| x.to_bits()).collect()
}

fn test_action(i: usize, t: usize) -> Action {
    Action::Discrete([((i + t) % 5) as i8 - 2, 1, 0, (t % 3) as i8 - 1])
}

/// `n` environments of `cfg` under root 99 on `threads` threads.
fn vec_env(cfg: &aerotrack_sim::ValidConfig, n: usize, threads: usize, mode: AutoReset) -> VecEnv {
    VecEnv::new(cfg, n, 99)
        .unwrap()
        .with_threads(threads)
        .unwrap()
        .with_autoreset(mode)
}

/// What a `VecEnv` reports per environment over `steps` steps: each step's observation,
/// reward, time limit and ground truth as bits, and a final observation when SAME_STEP
/// reset one.
fn run_vec(mut venv: VecEnv, steps: usize) -> Vec<Vec<Vec<u64>>> {
    let mut obs = vec![[0.0; 5]; venv.len()];
    venv.reset(&mut obs).unwrap();
    let mut out: Vec<Vec<Vec<u64>>> = obs.iter().map(|o| vec![obs_bits(o)]).collect();
    for (all, more) in out.iter_mut().zip(step_vec(&mut venv, 0..steps)) {
        all.extend(more);
    }
    out
}

/// [`run_vec`]'s rows of steps `ts` (the step index picks the actions), from wherever
/// `venv` is, without a reset.
fn step_vec(venv: &mut VecEnv, ts: std::ops::Range<usize>) -> Vec<Vec<Vec<u64>>> {
    let (n, mode) = (venv.len(), venv.autoreset());
    let (mut obs, mut rew, mut trunc, mut fin) = (
        vec![[0.0; 5]; n],
        vec![0.0; n],
        vec![false; n],
        vec![[f64::NAN; 5]; n],
    );
    let mut out = vec![Vec::new(); n];
    for t in ts {
        let actions: Vec<Action> = (0..n).map(|i| test_action(i, t)).collect();
        fin.fill([f64::NAN; 5]);
        let mut buffers = StepBuffers {
            observations: &mut obs,
            rewards: &mut rew,
            truncated: &mut trunc,
            final_observations: Some(&mut fin),
        };
        venv.step(&actions, &mut buffers).unwrap();
        for i in 0..n {
            let mut row = obs_bits(&obs[i]);
            row.push(rew[i].to_bits());
            row.push(u64::from(trunc[i]));
            if !fin[i][0].is_nan() {
                row.extend(obs_bits(&fin[i]));
            }
            if !(mode == AutoReset::SameStep && trunc[i]) {
                row.extend(info_bits(venv.info(i)));
            }
            out[i].push(row);
        }
    }
    out
}

/// The same episodes from separate `Env`s, with each auto-reset rule written out by hand.
fn run_separate(
    cfg: &aerotrack_sim::ValidConfig,
    n: usize,
    steps: usize,
    mode: AutoReset,
) -> Vec<Vec<Vec<u64>>> {
    (0..n)
        .map(|i| {
            let mut env = Env::new(cfg);
            let mut ep = 0;
            let first = env.reset(VecEnv::episode_seed(99, i, ep));
            let mut out = vec![obs_bits(&first.0)];
            let mut ended = false;
            for t in 0..steps {
                if mode == AutoReset::NextStep && ended {
                    ep += 1;
                    let o = env.reset(VecEnv::episode_seed(99, i, ep));
                    let mut row = obs_bits(&o.0);
                    row.extend([0f64.to_bits(), 0]);
                    row.extend(info_bits(env.info()));
                    out.push(row);
                    ended = false;
                    continue;
                }
                let r = env.step(&test_action(i, t));
                let mut row = obs_bits(&r.observation.0);
                row.extend([r.reward.to_bits(), u64::from(r.truncated)]);
                match mode {
                    AutoReset::SameStep if r.truncated => {
                        ep += 1;
                        let o = env.reset(VecEnv::episode_seed(99, i, ep));
                        row = obs_bits(&o.0);
                        row.extend([r.reward.to_bits(), 1]);
                        row.extend(obs_bits(&r.observation.0));
                    }
                    _ => row.extend(info_bits(&r.info)),
                }
                ended = r.truncated;
                out.push(row);
            }
            out
        })
        .collect()
}

#[test]
fn vec_env_matches_separate_envs_for_every_autoreset_and_thread_count() {
    let cfg = {
        let mut c = scenario("random").get().clone();
        c.episode_steps = 30; // so episodes end within the test
        c.validate().unwrap()
    };
    let (n, steps) = (7, 75);
    for mode in [AutoReset::Off, AutoReset::NextStep, AutoReset::SameStep] {
        let separate = run_separate(&cfg, n, steps, mode);
        assert!(separate[0].len() == steps + 1);
        for threads in [1, 2, 3] {
            assert_eq!(
                run_vec(vec_env(&cfg, n, threads, mode), steps),
                separate,
                "{mode:?}, {threads} threads"
            );
        }
    }
}

#[test]
fn vec_env_matches_separate_envs_for_uneven_parts_and_more_threads_than_envs() {
    let cfg = {
        let mut c = scenario("random").get().clone();
        c.episode_steps = 20;
        c.validate().unwrap()
    };
    let steps = 45;
    // (environments, threads): one environment; more threads than environments; parts of
    // 4 and 5 environments; one environment per thread.
    for (n, threads) in [(1, 1), (1, 2), (3, 8), (9, 2), (23, 5), (6, 6)] {
        for mode in [AutoReset::NextStep, AutoReset::SameStep] {
            let separate = run_separate(&cfg, n, steps, mode);
            let venv = vec_env(&cfg, n, threads, mode);
            assert_eq!(venv.threads(), threads);
            assert_eq!(
                run_vec(venv, steps),
                separate,
                "{n} environments, {threads} threads, {mode:?}"
            );
        }
    }
    // A second `with_threads` cuts the environments anew, keeping their state: stepped
    // part-way (through an auto-reset), re-cut twice and stepped on without a reset, they
    // go on as on one thread (each environment's state, episode count and order kept).
    let mut one = vec_env(&cfg, 7, 1, AutoReset::SameStep);
    let mut venv = vec_env(&cfg, 7, 3, AutoReset::SameStep);
    assert_eq!(step_vec(&mut venv, 0..25), step_vec(&mut one, 0..25));
    let mut recut = venv.with_threads(4).unwrap().with_threads(2).unwrap();
    assert_eq!(recut.threads(), 2);
    assert_eq!(
        step_vec(&mut recut, 25..steps),
        step_vec(&mut one, 25..steps)
    );
}

#[test]
fn vec_env_reset_env_puts_one_environment_into_another_world() {
    let (random, vibration) = (scenario("random"), scenario("vibration"));
    let worlds = vec![Env::new(&random), Env::new(&vibration)];
    let mut venv = VecEnv::with_worlds(worlds, 3, 5).unwrap();
    let got = venv.reset_env(1, 1, 77).unwrap();
    let mut alone = Env::new(&vibration);
    assert_eq!(got, alone.reset(77));
    let (mut obs, mut rew, mut trunc) = (vec![[0.0; 5]; 3], vec![0.0; 3], vec![false; 3]);
    let mut buffers = StepBuffers {
        observations: &mut obs,
        rewards: &mut rew,
        truncated: &mut trunc,
        final_observations: None,
    };
    venv.step(&[Action::HOLD; 3], &mut buffers).unwrap();
    let r = alone.step(&Action::HOLD);
    assert_eq!(obs[1], r.observation.0);
    assert_eq!(rew[1].to_bits(), r.reward.to_bits());
    assert_eq!(venv.info(1).camera, r.info.camera);
    assert!(venv.reset_env(3, 0, 1).is_err(), "index out of range");
    assert!(venv.reset_env(0, 2, 1).is_err(), "world out of range");
}

#[test]
fn vec_env_rejects_buffers_of_the_wrong_length() {
    let mut venv = VecEnv::new(&scenario("normal"), 4, 1).unwrap();
    let (mut obs, mut rew, mut trunc) = (vec![[0.0; 5]; 4], vec![0.0; 3], vec![false; 4]);
    let before = *venv.info(0);
    let mut buffers = StepBuffers {
        observations: &mut obs,
        rewards: &mut rew,
        truncated: &mut trunc,
        final_observations: None,
    };
    let e = venv.step(&[Action::HOLD; 4], &mut buffers).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("rewards must be one row per environment (4)"),
        "{e}"
    );
    assert_eq!(*venv.info(0), before, "nothing stepped");
    let mut buffers = StepBuffers {
        observations: &mut obs,
        rewards: &mut [0.0; 4],
        truncated: &mut trunc,
        final_observations: None,
    };
    assert!(
        venv.step(&[Action::HOLD; 3], &mut buffers).is_err(),
        "3 actions"
    );
    assert!(VecEnv::new(&scenario("normal"), 0, 1).is_err());
    assert!(
        VecEnv::new(&scenario("normal"), 2, 1)
            .unwrap()
            .with_threads(0)
            .is_err()
    );
}

#[test]
fn ground_truth_controller_is_stateless_across_resets() {
    let cfg = scenario("normal");
    let mut gt = GroundTruthController::new(cfg.get());
    gt.reset(1);
    let mut env = Env::new(&cfg);
    let obs = env.reset(1);
    let a = gt.act(&obs, env.info());
    gt.reset(2);
    assert_eq!(a, gt.act(&obs, env.info()));
}
