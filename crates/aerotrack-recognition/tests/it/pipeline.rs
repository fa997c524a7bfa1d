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
    // the output is committed as a whole: the folder's live generation holds every file
    let live = aerotrack_files::resolve(&dir).unwrap();
    assert!(live.is_committed());
    live.verify_all().unwrap();
    let dir = live.dir;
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
    use aerotrack_files::Reuse;
    use aerotrack_sim::World;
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
        assert!(
            matches!(e, aerotrack_recognition::SrmError::OtherSrm { .. }),
            "the wrong folder, not a failure: {e:?}"
        );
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
    let live = aerotrack_files::resolve(&dir).unwrap().dir;
    assert_eq!(
        aerotrack_sim::World::load(&live.join(pipeline::WORLD_FILE)).unwrap(),
        World::paper()
    );
}

/// A kill at any step of the SRM's writes leaves no SRM or the whole one, and the rerun
/// gives the uninterrupted run's bits; a second run into a locked folder fails at once; an
/// edited `srm.json` (its normalisation block) is refused.
#[test]
fn an_srm_killed_at_any_write_is_whole_or_absent_and_edits_are_refused() {
    use aerotrack_files::{Reuse, fault, lock_dir, resolve};
    use aerotrack_sim::World;
    let full = scratch("pipeline-full");
    let cfg = PipelineConfig::new(600, 1, 4, &World::paper(), full.to_path_buf());
    let want = pipeline::ensure(&cfg, "c", Reuse::Matching, |_| {})
        .unwrap()
        .meta;
    let dir = scratch("pipeline-killed");
    let cfg = PipelineConfig::new(600, 1, 4, &World::paper(), dir.to_path_buf());
    let mut step = 0;
    loop {
        let _ = std::fs::remove_dir_all(&*dir);
        fault::arm(Some(step));
        let killed = pipeline::ensure(&cfg, "c", Reuse::Matching, |_| {});
        fault::disarm();
        if killed.is_ok() {
            break;
        }
        // whole or absent
        if aerotrack_recognition::checkpoint::exists(&dir) {
            assert_eq!(load_frozen(&dir).unwrap().1, want, "step {step}");
        }
        let again = pipeline::ensure(&cfg, "c", Reuse::Matching, |_| {}).unwrap();
        assert_eq!(again.meta, want, "step {step}");
        step += 1;
    }
    assert!(step >= 10, "only {step} fault points");

    let held = lock_dir(&dir).unwrap();
    let e = pipeline::ensure(&cfg, "c", Reuse::Matching, |_| {}).unwrap_err();
    assert!(e.to_string().contains("another run is writing"), "{e}");
    drop(held);

    let live = resolve(&dir).unwrap().dir;
    let meta = live.join("srm.json");
    let mut edited = want.clone();
    edited.normalization.mean[0] += 1.0;
    std::fs::write(&meta, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
    let e = load_frozen(&dir).map(|_| ()).unwrap_err();
    assert!(e.to_string().contains("manifest"), "{e}");
    let e = pipeline::ensure(&cfg, "c", Reuse::Matching, |_| {}).unwrap_err();
    assert!(e.to_string().contains("holds another SRM"), "{e}");
}
