//! Checkpoints: round trips, bitwise resume, corrupt and mismatched files.

use aerotrack_ppo::{PpoError, RewardModel, Trainer, checkpoint};

use crate::{tiny, weight_bits};

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("aerotrack-ppo-it-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn trained(episodes: u64) -> Trainer {
    let mut t = Trainer::new(
        aerotrack_ppo::TrainConfig { episodes, ..tiny() },
        RewardModel::teacher(),
        &aerotrack_sim::World::paper(),
    )
    .unwrap();
    t.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
    t
}

#[test]
fn a_checkpoint_round_trips_the_weights_and_config() {
    let t = trained(2);
    let dir = tmpdir("roundtrip");
    checkpoint::save(&t, &dir).unwrap();
    let (cfg, ac) = checkpoint::load_networks(&dir).unwrap();
    assert_eq!(&cfg, t.config());
    assert_eq!(
        ac.actor.values().unwrap(),
        t.networks().actor.values().unwrap()
    );
    assert_eq!(
        ac.critic.values().unwrap(),
        t.networks().critic.values().unwrap()
    );
    for f in [
        "weights.safetensors",
        "optimizer.safetensors",
        "config.toml",
        "state.json",
        "episodes.csv",
        "learning_curve.svg",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_gives_bitwise_the_weights_of_an_uninterrupted_run() {
    let full = trained(4);
    let half = trained(2);
    let dir = tmpdir("resume");
    checkpoint::save(&half, &dir).unwrap();
    let mut resumed = checkpoint::resume(&dir, RewardModel::teacher()).unwrap();
    resumed.config_mut().episodes = 4;
    resumed.train(&mut |_| {}, &mut |_| Ok(())).unwrap();
    assert!(full.state().updates > 0);
    assert_eq!(weight_bits(&full), weight_bits(&resumed));
    // the log as the CSV writes it (its f64s went through JSON in state.json, which may
    // move the 17th digit)
    let lines = |t: &Trainer| t.log().iter().map(|r| r.csv_line()).collect::<Vec<_>>();
    assert_eq!(lines(&full), lines(&resumed));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corrupt_missing_and_mismatched_checkpoints_are_errors() {
    let t = trained(2);
    let dir = tmpdir("corrupt");
    checkpoint::save(&t, &dir).unwrap();
    let is_checkpoint_err = |r: Result<Trainer, PpoError>| match r {
        Err(PpoError::Checkpoint { message, .. }) => message,
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("accepted a bad checkpoint"),
    };
    // another recogniser than the one it was trained with
    let other = RewardModel::new(
        std::sync::Arc::new(aerotrack_sim::Teacher::new(
            &aerotrack_sim::SimConfig::default().teacher,
        )),
        "srm-0123",
    );
    assert!(is_checkpoint_err(checkpoint::resume(&dir, other)).contains("recogniser"));
    // a flipped byte in the weights
    let w = dir.join("weights.safetensors");
    let mut bytes = std::fs::read(&w).unwrap();
    let n = bytes.len();
    bytes[n - 3] ^= 0x55;
    std::fs::write(&w, &bytes).unwrap();
    assert!(is_checkpoint_err(checkpoint::resume(&dir, RewardModel::teacher())).contains("hash"));
    // truncated weights without state.json: not a safetensors file
    std::fs::write(&w, &bytes[..n / 2]).unwrap();
    std::fs::remove_file(dir.join("state.json")).unwrap();
    assert!(checkpoint::load_networks(&dir).is_err());
    assert!(aerotrack_ppo::PpoController::load(&dir).is_err());
    // garbage state.json
    std::fs::write(dir.join("state.json"), b"{not json").unwrap();
    assert!(is_checkpoint_err(checkpoint::resume(&dir, RewardModel::teacher())).contains("parse"));
    // a missing directory
    assert!(
        is_checkpoint_err(checkpoint::resume(
            &dir.join("nope"),
            RewardModel::teacher()
        ))
        .contains("read")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_non_finite_loss_stops_training_with_an_error_and_keeps_the_last_checkpoint() {
    let dir = tmpdir("nan");
    let mut t = trained(2);
    checkpoint::save(&t, &dir).unwrap();
    let mut w = t.networks().critic.values().unwrap();
    w[9][0] = f32::NAN; // the value head's bias
    t.networks().critic.set_values(&w).unwrap();
    t.config_mut().episodes = 4;
    let d = dir.clone();
    let r = t.train(&mut |_| {}, &mut |t| checkpoint::save(t, &d));
    assert!(matches!(r, Err(PpoError::NonFinite { .. })), "{r:?}");
    // the checkpoint on disk is the last good one and still loads
    let back = checkpoint::resume(&dir, RewardModel::teacher()).unwrap();
    assert_eq!(back.episodes_done(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}
