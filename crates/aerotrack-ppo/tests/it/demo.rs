//! The warm start from demonstrations: its episodes are acted by `predictive`, its update
//! points clone it, and its length must fall on segment boundaries.

use aerotrack_ppo::{RewardModel, TrainConfig, Trainer};

use crate::{tiny, weight_bits};

fn run(cfg: TrainConfig) -> Trainer {
    let mut t = Trainer::new(cfg, RewardModel::teacher(), &aerotrack_sim::World::paper()).unwrap();
    t.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
    t
}

#[test]
fn the_first_episodes_are_the_demonstrators_and_change_what_is_learned() {
    let cfg = TrainConfig {
        max_steps: 120,
        ..tiny()
    };
    let plain = run(cfg.clone());
    let warm = run(TrainConfig {
        demo_episodes: 2,
        ..cfg.clone()
    });
    // predictive zooms in on the vehicle within about 40 steps: its episodes' mean p̄ is
    // far above a fresh policy's at the 50× start (≈ 0.12)
    for r in &warm.log()[..2] {
        assert!(r.mean_p > 0.4 && r.visible > 0.99, "{r:?}");
    }
    for r in &plain.log()[..2] {
        assert!(r.mean_p < 0.4, "{r:?}");
    }
    assert_ne!(weight_bits(&plain), weight_bits(&warm));
    // the same seed, the same warm start: the same bits
    let again = run(TrainConfig {
        demo_episodes: 2,
        ..cfg
    });
    assert_eq!(weight_bits(&warm), weight_bits(&again));
}

#[test]
fn a_warm_start_off_the_segments_is_refused_by_name() {
    for demo in [1, 6] {
        let err = TrainConfig {
            demo_episodes: demo,
            ..tiny()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(err.contains("demo_episodes"), "{err}");
    }
}

#[test]
fn long_cuts_lengthen_the_random_cuts_only() {
    // without random cuts there is nothing to lengthen: refused by name
    let err = TrainConfig {
        long_cuts: true,
        random_cuts: false,
        ..tiny()
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(err.contains("long_cuts"), "{err}");
    // a config without it keeps its text (checkpoints from before it keep their identity)
    let plain = TrainConfig {
        random_cuts: true,
        max_steps: 200,
        episodes: 8,
        ..tiny()
    };
    assert!(!serde_json::to_string(&plain).unwrap().contains("long_cuts"));
    let long = TrainConfig {
        long_cuts: true,
        ..plain.clone()
    };
    assert!(
        serde_json::to_string(&long)
            .unwrap()
            .contains("\"long_cuts\":true")
    );
    assert_eq!(
        aerotrack_ppo::train::LONG_CUT_LENGTHS[..8],
        aerotrack_ppo::train::CUT_LENGTHS
    );
    assert!(
        aerotrack_ppo::train::LONG_CUT_LENGTHS
            .iter()
            .all(|l| 300 + l <= 400)
    );
    // the cut drawn differs, so what is learned does
    assert_ne!(weight_bits(&run(plain)), weight_bits(&run(long)));
}
