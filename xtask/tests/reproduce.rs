//! `cargo xtask reproduce --quick` end to end: the whole pipeline at small sizes, `--check`
//! against its own output (after retraining from scratch on another thread count, so the
//! files are bitwise reproducible), a changed file caught by `--check`, `cargo xtask
//! ablations --quick` on the same checkpoints, and the command line's errors. Everything is
//! written under the target directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("runs xtask")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).to_string()
}

fn quick(ck: &Path, out: &Path, extra: &[&str]) -> Output {
    let (ck, out) = (ck.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec!["reproduce", "--quick", "--checkpoints", ck, "--out", out];
    args.extend_from_slice(extra);
    xtask(&args)
}

#[test]
fn quick_run_is_reproducible_and_checked() {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("xtask-reproduce-quick");
    let _ = std::fs::remove_dir_all(&tmp);
    let (ck, out) = (tmp.join("checkpoints"), tmp.join("results"));

    let first = quick(&ck, &out, &[]);
    let stdout = text(&first.stdout);
    assert!(first.status.success(), "{stdout}\n{}", text(&first.stderr));
    for k in 1..=6 {
        assert!(
            stdout.contains(&format!("[{k}/6]")),
            "stage {k} reported: {stdout}"
        );
    }
    for f in [
        "REPRODUCTION.md",
        "RUN.md",
        "cle_samples.csv",
        "stability_episodes.csv",
        "robustness_runs.csv",
        "fig4_cle_px.svg",
        "fig5_ro.svg",
        "image_quality.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    let page = std::fs::read_to_string(out.join("REPRODUCTION.md")).unwrap();
    assert!(page.contains("## Verdicts") && page.contains("`--quick`"));
    // Two agents (the quick default), every baseline, and the seeds' aggregate.
    for s in [
        "## Every controller",
        "ppo, seed 0",
        "ppo, seed 1",
        "ppo-paper, seed 1",
        "IQM of 2 seeds",
        "## The agent's targets",
        "the paper's training: verdict (seeds agreeing)",
        "axis turned (°)",
        "| seeds agreeing |",
        "## Seeds",
        "## The claims map",
        "`pid-reset`",
        "`pid-corner`",
        "`predictive`",
        "`quantized-truth`",
        "`ground-truth-hold`",
        "PID CLE ° the paper's 2× in px needs",
    ] {
        assert!(page.contains(s), "the page has {s:?}");
    }
    let verdicts = page
        .lines()
        .filter(|l| l.starts_with("| Fig. 4 |") || l.starts_with("| Table 3, Fig. 5 |"))
        .filter(|l| {
            ["**reproduced**", "**partly**", "**not reproduced**"]
                .iter()
                .any(|v| l.contains(v))
        })
        .count();
    assert_eq!(verdicts, 2, "each claim row has a verdict");
    assert!(
        !page.contains(ck.to_str().unwrap()),
        "no machine paths in compared files"
    );

    // retrain from scratch on one evaluation thread: every compared file is the same
    let again = quick(&ck, &out, &["--check", "--fresh", "--threads", "1"]);
    let stdout = text(&again.stdout);
    assert!(again.status.success(), "{stdout}\n{}", text(&again.stderr));
    assert!(stdout.contains("check: ok"), "{stdout}");

    // a committed file that would change fails the check (the checkpoints are reused)
    let runs = out.join("robustness_runs.csv");
    let mut csv = std::fs::read_to_string(&runs).unwrap();
    csv.push_str("stale,row\n");
    std::fs::write(&runs, csv).unwrap();
    let changed = quick(&ck, &out, &["--check"]);
    let stdout = text(&changed.stdout);
    assert_eq!(changed.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("reused"), "{stdout}");
    assert!(stdout.contains("robustness_runs.csv: 1 of"), "{stdout}");

    // the ablations reuse the reproduction's agents and train the other recipes
    let abl = tmp.join("ablations");
    let o = xtask(&[
        "ablations",
        "--quick",
        "--seeds",
        "1",
        "--checkpoints",
        ck.to_str().unwrap(),
        "--out",
        abl.to_str().unwrap(),
    ]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", text(&o.stderr));
    assert!(
        stdout.contains("ours: 1 agents of 300 episodes (seed 0: reused)"),
        "{stdout}"
    );
    let page = std::fs::read_to_string(abl.join("ABLATIONS.md")).unwrap();
    for r in aerotrack_registry::recipes::RECIPES {
        assert!(
            page.contains(&format!("`{}`", r.name)),
            "the ablation page has {}",
            r.name
        );
    }
    for f in ["cle.svg", "ro.svg", "learning_curves.svg", "ablations.csv"] {
        assert!(abl.join("ablations").join(f).is_file(), "{f} written");
    }
    let csv = std::fs::read_to_string(abl.join("ablations/ablations.csv")).unwrap();
    let recipes = aerotrack_registry::recipes::RECIPES.len();
    assert_eq!(csv.lines().count(), 1 + recipes, "{csv}");
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn bad_options_exit_2_with_one_line() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results");
    let committed = committed.to_str().unwrap();
    for args in [
        vec!["reproduce", "--threads", "0"],
        vec!["reproduce", "--seed", "minus-one"],
        vec!["reproduce", "--frobnicate"],
        vec!["reproduce", "--episodes", "0"],
        vec!["reproduce", "--quick", "--out", committed],
        vec!["reproduce", "--world", "/nonexistent/world.toml"],
        vec!["reproduce", "--seeds", "0"],
        vec!["sweep", "--threads", "0"],
        vec!["sweep", "--quick", "--out", committed],
        vec!["ablations", "--quick", "--out", committed],
        vec!["ablations", "--threads", "0"],
        vec!["replicate"],
        vec![],
    ] {
        let o = xtask(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    }
}
