//! Short runs of the real protocols with PID and the ground-truth controller: what they
//! measure, that the results do not depend on the thread count, and that `evaluate` writes
//! every file.

use aerotrack_eval::{
    ControllerFactory, EvalConfig, Protocol, evaluate, image_quality, robustness, run_robustness,
    run_stability, summarize_all,
};
use aerotrack_pid::{PidController, PidGains};
use aerotrack_sim::{Controller, GroundTruthController, SimConfig};

use crate::helpers::{bits, temp_dir};

type Made = Result<Box<dyn Controller>, String>;

fn pid(world: &SimConfig) -> Made {
    Ok(Box::new(PidController::new(PidGains::paper(), world)))
}

fn ground_truth(world: &SimConfig) -> Made {
    Ok(Box::new(GroundTruthController::new(world)))
}

/// Two episodes per scenario, 130 steps (enough to pass the robustness return frame).
fn small(threads: Option<usize>) -> EvalConfig {
    EvalConfig {
        stability_episodes: 2,
        robustness_runs: 3,
        steps: 130,
        threads,
        root_seed: 11,
        ..EvalConfig::paper()
    }
}

#[test]
fn pid_and_ground_truth_through_the_stability_protocol() {
    let cfg = small(None);
    let p = run_stability(&cfg, &pid, &|| {}).unwrap();
    let g = run_stability(&cfg, &ground_truth, &|| {}).unwrap();
    assert_eq!((p.len(), g.len()), (14, 14));
    for (a, b) in p.iter().zip(&g) {
        // Same episodes for both controllers: same seeds, same vehicle and UAV paths.
        assert_eq!(
            (a.scenario.as_str(), a.episode, a.seed),
            (b.scenario.as_str(), b.episode, b.seed)
        );
        assert_eq!(a.steps.len(), 131);
        assert_eq!(a.steps[100].vehicle, b.steps[100].vehicle);
        assert!(
            a.steps
                .iter()
                .enumerate()
                .all(|(t, s)| s.step as usize == t)
        );
    }
    for s in summarize_all(&p).unwrap() {
        assert_eq!(
            s.lost_share, 0.0,
            "PID keeps the vehicle in view in {}",
            s.scenario
        );
        assert_eq!(s.mean_zoom, 50.0, "PID holds 50×");
    }
    for s in summarize_all(&g).unwrap() {
        assert_eq!(
            s.lost_share, 0.0,
            "ground truth never loses the vehicle ({})",
            s.scenario
        );
    }
    let (qp, qg) = (
        image_quality(&p, 30, 0.9).unwrap(),
        image_quality(&g, 30, 0.9).unwrap(),
    );
    assert_eq!(qp.at_start, qg.at_start, "the same reset frames");
    assert!(
        qp.tail_mean < 0.3 && qp.step_to_target.is_none(),
        "PID at 50×: {qp:?}"
    );
    assert!(
        qg.tail_mean > 0.95 && qg.step_to_target.unwrap() < 60,
        "ground truth zooms in"
    );
}

#[test]
fn robustness_protocol_cuts_the_signal_and_classifies_at_frame_120() {
    let cfg = small(None);
    let runs = run_robustness(&cfg, &pid, &|| {}).unwrap();
    assert_eq!(runs.len(), 3);
    for e in &runs {
        let cut: Vec<u32> = e
            .steps
            .iter()
            .filter(|s| s.signal_cut)
            .map(|s| s.step)
            .collect();
        assert_eq!(cut, (100..120).collect::<Vec<_>>());
        assert!(
            e.steps[100..120].iter().all(|s| !s.detected),
            "no detection during the cut"
        );
    }
    let r = robustness(&runs, cfg.return_frame()).unwrap();
    assert_eq!((r.total.runs, r.runs[0].frames_after), (3, 10));
}

#[test]
fn records_do_not_depend_on_the_thread_count() {
    let one = run_stability(&small(Some(1)), &pid, &|| {}).unwrap();
    let two = run_stability(&small(Some(2)), &pid, &|| {}).unwrap();
    assert_eq!(bits(&one), bits(&two));
    let one = run_robustness(&small(Some(1)), &ground_truth, &|| {}).unwrap();
    let three = run_robustness(&small(Some(3)), &ground_truth, &|| {}).unwrap();
    assert_eq!(bits(&one), bits(&three));
}

#[test]
fn evaluate_writes_every_table_record_and_figure() {
    let dir = temp_dir("evaluate");
    let out = dir.join("nested/out");
    let count = std::sync::atomic::AtomicU64::new(0);
    let factories: [&ControllerFactory; 2] = [&pid, &ground_truth];
    let cfg = small(Some(2));
    let e = evaluate(&cfg, Protocol::All, &factories, &out, &|| {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(count.into_inner(), 2 * Protocol::All.episodes(&cfg));
    let names: Vec<String> = e
        .files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let expected = [
        "world.toml",
        "stability.csv",
        "stability_episodes.csv",
        "stability.md",
        "fig4_cle_px.svg",
        "fig4_cle_deg.svg",
        "ground_track.svg",
        "image_quality.csv",
        "image_quality.md",
        "image_quality.svg",
        "robustness.csv",
        "robustness_runs.csv",
        "robustness.md",
        "fig5_ro.svg",
    ];
    assert_eq!(names, expected);
    let world = aerotrack_sim::World::load(&out.join("world.toml")).unwrap();
    assert_eq!(world.hash(), cfg.world.hash(), "the world evaluated in");
    for p in &e.files {
        let text = std::fs::read_to_string(p).unwrap();
        assert!(!text.is_empty(), "{}", p.display());
        if p.extension().is_some_and(|x| x == "svg") {
            assert!(
                text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
                "{}",
                p.display()
            );
        }
    }
    for needle in [
        "## Stability: pid",
        "## Stability: ground-truth",
        "Table 1: ranks of the motions",
        "Table 2: ranks of the disturbance modes",
        "## Comparison on the stability episodes",
        "## Image quality",
        "## Robustness (Table 3)",
        "paper: PID",
        "78.50 %",
    ] {
        assert!(
            e.markdown.contains(needle),
            "missing {needle:?} in\n{}",
            e.markdown
        );
    }
    // No temporary files are left behind (the folder's lock file stays).
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|d| d.ok())
        .map(|d| d.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') && n != aerotrack_files::LOCK)
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // The CSV holds every frame of both controllers.
    let rows = std::fs::read_to_string(out.join("stability.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 2 * 14 * 131);
    let _ = std::fs::remove_dir_all(&dir);
}
