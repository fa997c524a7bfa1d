//! The errors a user can provoke: each names what was wrong, none panics.

use aerotrack_eval::{
    ControllerFactory, EvalConfig, EvalError, Protocol, evaluate, prepare_output_dir,
    run_robustness, run_scenarios, run_stability, write_atomic,
};
use aerotrack_sim::{Controller, HoldController, SimConfig};

use crate::helpers::temp_dir;

type Made = Result<Box<dyn Controller>, String>;

fn hold(_: &SimConfig) -> Made {
    Ok(Box::new(HoldController))
}

fn tiny() -> EvalConfig {
    EvalConfig {
        stability_episodes: 1,
        robustness_runs: 1,
        steps: 5,
        ..EvalConfig::paper()
    }
}

fn check_config(change: impl FnOnce(&mut EvalConfig), expected: &str) {
    let mut cfg = tiny();
    change(&mut cfg);
    let err = cfg.validate().unwrap_err();
    assert!(matches!(err, EvalError::InvalidParameter { .. }));
    assert_eq!(err.to_string(), expected);
}

#[test]
fn config_errors_name_the_field_and_its_range() {
    check_config(
        |c| c.stability_episodes = 0,
        "stability_episodes must be in [1, 100000], got 0",
    );
    check_config(
        |c| c.robustness_runs = 100_001,
        "robustness_runs must be in [1, 100000], got 100001",
    );
    check_config(|c| c.steps = 0, "steps must be in [1, 100000], got 0");
    check_config(
        |c| c.threads = Some(0),
        "threads must be in [1, 1024], got 0",
    );
}

#[test]
fn a_world_the_simulator_rejects_is_reported() {
    let err = aerotrack_sim::World::paper()
        .with_base(|b| b.gimbal.alpha = -1.0)
        .unwrap_err();
    assert_eq!(err.to_string(), "gimbal.alpha must be in (0, 1000], got -1");
    let mut cfg = tiny();
    cfg.steps = 100_001;
    let err = run_stability(&cfg, &hold, &|| {}).unwrap_err();
    assert_eq!(err.to_string(), "steps must be in [1, 100000], got 100001");
    let err = run_scenarios(&tiny(), &["nowhere"], 1, &hold, &|| {}).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("simulator: unknown scenario 'nowhere'"),
        "{err}"
    );
}

#[test]
fn robustness_needs_frames_after_the_return_frame() {
    let err = run_robustness(
        &EvalConfig {
            steps: 120,
            ..tiny()
        },
        &hold,
        &|| {},
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "steps must be greater than 120 for the robustness protocol (the signal comes back at \
         frame 120), got 120"
    );
}

#[test]
fn a_failing_factory_names_the_scenario() {
    let broken = |_: &SimConfig| -> Made { Err("checkpoint runs/x is corrupt".into()) };
    let err = run_scenarios(&tiny(), &["speed"], 1, &broken, &|| {}).unwrap_err();
    assert_eq!(
        err.to_string(),
        "controller for scenario 'speed': checkpoint runs/x is corrupt"
    );
    let dir = temp_dir("broken-factory");
    let factories: [&ControllerFactory; 1] = [&broken];
    let err = evaluate(&tiny(), Protocol::Stability, &factories, &dir, &|| {}).unwrap_err();
    assert_eq!(err.to_string(), "controller: checkpoint runs/x is corrupt");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn evaluate_wants_one_or_two_different_controllers() {
    let dir = temp_dir("controllers");
    let err = evaluate(&tiny(), Protocol::Stability, &[], &dir, &|| {}).unwrap_err();
    assert_eq!(err.to_string(), "controllers must be one or two, got 0");
    let twice: [&ControllerFactory; 2] = [&hold, &hold];
    let err = evaluate(&tiny(), Protocol::Stability, &twice, &dir, &|| {}).unwrap_err();
    assert_eq!(
        err.to_string(),
        "controllers must be two different controllers, got 'hold' twice"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_output_directory_is_named_before_anything_runs() {
    let dir = temp_dir("bad-out");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let err = prepare_output_dir(&file).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "output directory {}: exists and is not a directory",
            file.display()
        )
    );
    let below = file.join("sub");
    let err = prepare_output_dir(&below).unwrap_err();
    assert!(
        err.to_string().starts_with(&format!(
            "output directory {}: cannot be created",
            below.display()
        )),
        "{err}"
    );
    let ran = std::sync::atomic::AtomicBool::new(false);
    let factories: [&ControllerFactory; 1] = [&hold];
    let err = evaluate(&tiny(), Protocol::All, &factories, &file, &|| {
        ran.store(true, std::sync::atomic::Ordering::Relaxed)
    })
    .unwrap_err();
    assert!(matches!(err, EvalError::OutputDir { .. }), "{err}");
    assert!(!ran.into_inner(), "nothing ran");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn atomic_writes_replace_whole_files_and_name_the_path_on_failure() {
    let dir = temp_dir("atomic");
    let p = dir.join("t.csv");
    write_atomic(&p, b"old").unwrap();
    write_atomic(&p, b"new contents").unwrap();
    assert_eq!(std::fs::read_to_string(&p).unwrap(), "new contents");
    let entries = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(entries, 1, "no temporary file left");
    // Missing parent directories are created.
    let nested = dir.join("new/dir/t.csv");
    write_atomic(&nested, b"x").unwrap();
    assert_eq!(std::fs::read_to_string(&nested).unwrap(), "x");
    // A parent that is a file cannot be created: the error names the path.
    let under_a_file = p.join("t.csv");
    let err = write_atomic(&under_a_file, b"x").unwrap_err();
    assert!(
        err.to_string()
            .starts_with(&under_a_file.display().to_string()),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&p).unwrap(),
        "new contents",
        "the file in the way is untouched"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn protocol_names_parse_and_unknown_ones_list_the_choices() {
    assert_eq!(
        "image-quality".parse::<Protocol>(),
        Ok(Protocol::ImageQuality)
    );
    assert_eq!("all".parse::<Protocol>(), Ok(Protocol::All));
    assert_eq!(
        "fast".parse::<Protocol>(),
        Err(
            "unknown protocol 'fast'; expected one of stability, image-quality, robustness, all"
                .into()
        )
    );
}

#[test]
fn the_signal_returns_where_the_worlds_robustness_cut_ends() {
    assert_eq!(EvalConfig::paper().return_frame(), 120);
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/world.toml"),
    )
    .unwrap()
    .replace(
        "start_step = 100\nend_step = 120",
        "start_step = 150\nend_step = 190",
    );
    let moved = EvalConfig {
        world: aerotrack_sim::World::from_toml_str(&text, "moved cut").unwrap(),
        steps: 190,
        ..tiny()
    };
    assert_eq!(moved.return_frame(), 190);
    // the protocol needs a frame after it
    let err = run_robustness(&moved, &hold, &|| {}).unwrap_err();
    assert!(err.to_string().contains("greater than 190"), "{err}");
}
