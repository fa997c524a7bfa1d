//! The whole pipeline on a tiny data set: every file is written, the checkpoint loads and
//! agrees with the report, and a diverging run still leaves its last good checkpoint.

use aerotrack_recognition::{PipelineConfig, SrmError, load_frozen, pipeline};

use crate::scratch;

const FILES: [&str; 8] = [
    "samples.csv",
    "labels.svg",
    "srm.safetensors",
    "srm.json",
    "epochs.csv",
    "validation.csv",
    "calibration.svg",
    "learning_curve.svg",
];

#[test]
fn a_tiny_pipeline_writes_everything() {
    let dir = scratch("pipeline");
    let mut cfg = PipelineConfig::new(600, 2, 3, &aerotrack_sim::World::paper(), dir.to_path_buf());
    cfg.train.batch_size = 32;
    let mut rows = 0;
    let report = pipeline::run(&cfg, |_| rows += 1).unwrap();
    assert_eq!(rows, 3);
    for f in FILES {
        let path = dir.join(f);
        assert!(path.is_file(), "{f} missing");
        assert!(report.files.contains(&path), "{f} not reported");
    }
    let (_, meta) = load_frozen(&dir).unwrap();
    assert_eq!(meta.weights_hash, report.weights_hash);
    assert_eq!(meta.epochs_done, 2);
    assert_eq!(meta.data.samples, 600);
    assert_eq!(meta.data.seed, 3);
    let (n_train, n_val) = report.split_sizes;
    assert_eq!(n_train + n_val, 600);
    assert!(report.val_mae < report.constant_mae);
    let epochs = std::fs::read_to_string(dir.join("epochs.csv")).unwrap();
    assert_eq!(epochs.lines().count(), 4, "header and epochs 0..=2");
    let svg = std::fs::read_to_string(dir.join("calibration.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("validation samples"));
}

#[test]
fn a_diverging_pipeline_keeps_its_last_good_checkpoint() {
    let dir = scratch("pipeline-nan");
    let mut cfg = PipelineConfig::new(600, 2, 3, &aerotrack_sim::World::paper(), dir.to_path_buf());
    cfg.train.lr0 = 1e38;
    match pipeline::run(&cfg, |_| {}) {
        Err(SrmError::NonFinite { restored_epoch, .. }) => assert_eq!(restored_epoch, 0),
        other => panic!("expected NonFinite, got {other:?}"),
    }
    let (_, meta) = load_frozen(&dir).unwrap();
    assert_eq!(meta.epochs_done, 0, "the initial weights, as saved");
}

#[test]
fn too_few_samples_for_a_split_is_an_error() {
    let cfg = PipelineConfig::new(
        100,
        1,
        0,
        &aerotrack_sim::World::paper(),
        scratch("pipeline-small").to_path_buf(),
    );
    match cfg.validate() {
        Err(SrmError::Invalid { field, .. }) => assert_eq!(field, "data.samples"),
        other => panic!("expected Invalid data.samples, got {other:?}"),
    }
}

/// `ensure` is the one owner of "train or reuse": it trains into an empty directory,
/// reuses a matching checkpoint (same settings, world and code), refuses a directory that
/// holds another SRM, and trains afresh over it when told.
#[test]
fn ensure_trains_reuses_and_refuses_by_settings_world_and_code() {
    use aerotrack_sim::World;
    use aerotrack_sim::files::Reuse;
    let dir = scratch("pipeline-ensure");
    let cfg = PipelineConfig::new(600, 1, 4, &World::paper(), dir.to_path_buf());
    let first = pipeline::ensure(&cfg, "code-a", Reuse::Matching, |_| {}).unwrap();
    assert!(
        first.trained.is_some(),
        "an empty directory is trained into"
    );
    assert_eq!(first.meta.code, "code-a");
    assert_eq!(first.meta.world_hash, World::paper().hash());
    let again =
        pipeline::ensure(&cfg, "code-a", Reuse::Matching, |_| panic!("no training")).unwrap();
    assert!(
        again.trained.is_none(),
        "the same settings and code are reused"
    );
    assert_eq!(again.meta.weights_hash, first.meta.weights_hash);
    let refuse = |cfg: &PipelineConfig, code: &str, want: &str| {
        let e = pipeline::ensure(cfg, code, Reuse::Matching, |_| {}).unwrap_err();
        assert!(e.to_string().contains(want), "{e}");
    };
    refuse(
        &cfg,
        "code-b",
        "trained by other code (code-a, this build is code-b)",
    );
    let k10 = World::from_toml_str("[camera]\nk = 10.0\n", "k10").unwrap();
    let other_world = PipelineConfig::new(600, 1, 4, &k10, dir.to_path_buf());
    refuse(&other_world, "code-a", "trained in world");
    let other_seed = PipelineConfig::new(600, 1, 5, &World::paper(), dir.to_path_buf());
    refuse(&other_seed, "code-a", "settings differ");
    let fresh = pipeline::ensure(&other_seed, "code-a", Reuse::Fresh, |_| {}).unwrap();
    assert!(fresh.trained.is_some());
    assert_ne!(fresh.meta.weights_hash, first.meta.weights_hash);
    assert_eq!(
        aerotrack_sim::World::load(&dir.join(pipeline::WORLD_FILE)).unwrap(),
        World::paper()
    );
}
