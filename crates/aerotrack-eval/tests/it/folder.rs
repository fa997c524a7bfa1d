//! The output directory changes only as a whole: two runs with different protocols never
//! leave a mix of their files, a kill at any write or commit step leaves the previous
//! run's set or the new one, complete, and a directory holding files evaluate does not
//! write, or locked by another run, is refused before anything runs.

use std::collections::BTreeMap;
use std::path::Path;

use aerotrack_eval::{ControllerFactory, EvalConfig, EvalError, Protocol, evaluate};
use aerotrack_files::{fault, lock_dir};
use aerotrack_sim::{Controller, HoldController, SimConfig};

use crate::helpers::temp_dir;

fn hold(_: &SimConfig) -> Result<Box<dyn Controller>, String> {
    Ok(Box::new(HoldController))
}

/// One episode per scenario and one robustness run of 130 steps, on one thread.
fn tiny() -> EvalConfig {
    EvalConfig {
        stability_episodes: 1,
        robustness_runs: 1,
        steps: 130,
        threads: Some(1),
        ..EvalConfig::paper()
    }
}

fn run(out: &Path, protocol: Protocol) -> aerotrack_eval::Result<Vec<String>> {
    let factories: [&ControllerFactory; 1] = [&hold];
    let e = evaluate(&tiny(), protocol, &factories, out, &|| {})?;
    Ok(e.files
        .iter()
        .map(|p| {
            assert!(p.starts_with(out), "{}", p.display());
            p.file_name().unwrap().to_string_lossy().into_owned()
        })
        .collect())
}

/// Every visible file of `dir` with its bytes.
fn content(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

/// What lies beside `dir` of its replacements (staging or previous content).
fn siblings(dir: &Path) -> Vec<String> {
    let prefix = format!(".{}.", dir.file_name().unwrap().to_string_lossy());
    std::fs::read_dir(dir.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

#[test]
fn two_runs_with_different_protocols_never_leave_a_mix() {
    let dir = temp_dir("folder-mix");
    let out = dir.join("out");
    for protocol in [Protocol::All, Protocol::Robustness, Protocol::ImageQuality] {
        let written = run(&out, protocol).unwrap();
        let alone = dir.join(format!("alone-{protocol:?}"));
        run(&alone, protocol).unwrap();
        let now = content(&out);
        assert_eq!(
            now.keys().cloned().collect::<Vec<_>>(),
            {
                let mut w = written.clone();
                w.sort();
                w
            },
            "{protocol:?}: exactly this run's files"
        );
        assert_eq!(
            now,
            content(&alone),
            "{protocol:?}: as a run into an empty folder"
        );
        assert!(siblings(&out).is_empty(), "{:?}", siblings(&out));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_kill_at_any_write_or_commit_step_leaves_the_old_set_or_the_new() {
    let dir = temp_dir("folder-kill");
    let out = dir.join("out");
    run(&out, Protocol::Robustness).unwrap();
    let new = content(&out);
    run(&out, Protocol::Stability).unwrap();
    let old = content(&out);
    assert!(
        new.keys()
            .all(|k| !old.contains_key(k) || k == "world.toml")
    );
    let mut after_switch = false;
    for step in 0.. {
        fault::arm(Some(step));
        let r = run(&out, Protocol::Robustness);
        fault::disarm();
        let now = content(&out);
        assert!(now == old || now == new, "step {step}: {:?}", now.keys());
        if r.is_ok() {
            assert_eq!(now, new);
            assert!(step >= 6, "only {step} fault points");
            break;
        }
        after_switch |= now == new;
        // the next run removes what the killed one left beside the folder
        run(&out, Protocol::Stability).unwrap();
        assert_eq!(content(&out), old, "step {step}");
        assert!(
            siblings(&out).is_empty(),
            "step {step}: {:?}",
            siblings(&out)
        );
    }
    assert!(after_switch, "a kill after the switch keeps the new set");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_of_other_files_or_of_another_run_is_refused_before_anything_runs() {
    let dir = temp_dir("folder-refused");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let ran = std::sync::atomic::AtomicBool::new(false);
    let factories: [&ControllerFactory; 1] = [&hold];
    let try_run = |out: &Path| {
        evaluate(&tiny(), Protocol::Stability, &factories, out, &|| {
            ran.store(true, std::sync::atomic::Ordering::Relaxed)
        })
    };
    let err = try_run(&out).unwrap_err();
    assert!(
        matches!(&err, EvalError::OutputDir { reason, .. } if reason.contains("'notes.txt'")),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");
    let other = dir.join("locked");
    let held = lock_dir(&other).unwrap();
    let err = try_run(&other).unwrap_err();
    assert!(
        matches!(&err, EvalError::Io { source, .. } if source.kind() == std::io::ErrorKind::WouldBlock),
        "{err}"
    );
    drop(held);
    assert!(!ran.into_inner(), "nothing ran");
    run(&other, Protocol::Stability).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
