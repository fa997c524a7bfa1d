//! `cargo xtask reproduce --quick` end to end: the whole pipeline at small sizes, `--check`
//! against its own output (after retraining from scratch on another thread count, so the
//! files are bitwise reproducible), a changed file caught by `--check`, `cargo xtask
//! ablations --quick` and `cargo xtask study --quick` on the same checkpoints, and the
//! command line's errors. Everything is written under the target directory.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::{text, xtask};

/// Training episodes per agent: the `--quick` pipeline at a sixth of its training length
/// (three segment ends of 16 episodes, so checkpoint selection still runs), which keeps
/// this test's 17 trainings to a few minutes on two cores.
const EPISODES: &str = "48";

fn quick(ck: &Path, out: &Path, extra: &[&str]) -> Output {
    quick_tool("reproduce", ck, out, extra)
}

/// `cargo xtask TOOL --quick` at the test's sizes, on the checkpoints `ck`, into `out`.
fn quick_tool(tool: &str, ck: &Path, out: &Path, extra: &[&str]) -> Output {
    let (ck, out) = (ck.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec![
        tool,
        "--quick",
        "--episodes",
        EPISODES,
        "--checkpoints",
        ck,
        "--out",
        out,
    ];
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
    let page = std::fs::read_to_string(out.join("REPRODUCTION.md")).unwrap();
    assert!(page.contains("The study has not been run"), "{page}");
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
        "the paper's training: verdict",
        "verdict (each seed judged on its own)",
        "*not testable here*",
        "axis turned (°)",
        "## Seeds",
        "## The claims map",
        "`pid-reset`",
        "`pid-corner`",
        "`predictive`",
        "`quantized-truth`",
        "`ground-truth-hold`",
        "`pid-discrete`",
        "`pid-zoom`",
        "## Agent-level comparisons",
        "P(`ours` better), CLE",
        "Holm-adjusted",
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
    // every file says where it came from; every agent is on record
    let record = "agents=ours:0-1,paper:0-1";
    assert!(page.contains("<!-- provenance: tool=reproduce settings=quick"));
    assert!(page.contains(record) && page.contains("*Provenance: written "));
    for f in [
        "stability_episodes.csv",
        "robustness_runs.csv",
        "image_quality.csv",
        "ppo_learning_curves.csv",
    ] {
        let csv = std::fs::read_to_string(out.join(f)).unwrap();
        let mut lines = csv.lines();
        let first = lines.next().unwrap();
        assert!(
            first.starts_with("# provenance: ") && first.contains(record),
            "{f}: {first}"
        );
        assert!(
            lines.next().unwrap().starts_with("recipe,training_seed,"),
            "{f}"
        );
        for agent in ["ours,0,", "ours,1,", "paper,0,", "paper,1,"] {
            assert!(csv.contains(&format!("\n{agent}")), "{f} has {agent}");
        }
    }
    let samples = std::fs::read_to_string(out.join("cle_samples.csv")).unwrap();
    assert!(samples.lines().next().unwrap().contains("agents=ours:0 "));

    // retrain from scratch on one evaluation thread: every compared file is the same
    let again = quick(&ck, &out, &["--check", "--fresh", "--threads", "1"]);
    let stdout = text(&again.stdout);
    assert!(again.status.success(), "{stdout}\n{}", text(&again.stderr));
    assert!(stdout.contains("check: ok"), "{stdout}");

    // a committed file that would change fails the check (the checkpoints are reused), and
    // so does a quoted page that claims to be of the code that stands and is not
    let runs = out.join("robustness_runs.csv");
    let original = std::fs::read_to_string(&runs).unwrap();
    std::fs::write(&runs, format!("{original}stale,row\n")).unwrap();
    let sweep = out.join("SWEEP.md");
    std::fs::write(
        &sweep,
        "# The claims map\n\n<!-- provenance: tool=sweep settings=default \
         code=0123456789abcdef world=0000000000000000 agents=paper:0 date=2026-01-01 \
         status=current -->\nBody.\n",
    )
    .unwrap();
    let changed = quick(&ck, &out, &["--check"]);
    let stdout = text(&changed.stdout);
    assert_eq!(changed.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("reused"), "{stdout}");
    assert!(stdout.contains("robustness_runs.csv: 1 of"), "{stdout}");
    let named = stdout
        .lines()
        .find(|l| l.contains("SWEEP.md: claims to be current"))
        .unwrap_or_else(|| panic!("the stale map is named: {stdout}"));
    assert!(
        named.contains("0123456789abcdef") && named.contains(aerotrack_registry::RESULTS_HASH),
        "both fingerprints: {named}"
    );
    // labelled as older code, the map passes; the restored file matches again
    std::fs::write(&runs, original).unwrap();
    let o = xtask(&["label-older", sweep.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        std::fs::read_to_string(&sweep)
            .unwrap()
            .contains("Made by older code")
    );
    let labelled = quick(&ck, &out, &["--check"]);
    let stdout = text(&labelled.stdout);
    assert!(labelled.status.success(), "{stdout}");
    assert!(stdout.contains("check: ok"), "{stdout}");

    // the ablations reuse the reproduction's agents and train the other recipes
    let abl = tmp.join("ablations");
    // the recovering recipe's group over its own seeds (the study's)
    let o = quick_tool(
        "ablations",
        &ck,
        &abl,
        &["--seeds", "1", "--recovery-seeds", "2"],
    );
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", text(&o.stderr));
    assert!(
        stdout.contains(&format!(
            "ours: 1 agents of {EPISODES} episodes (seed 0: reused)"
        )),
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
    // the provenance record, the header, a row per agent: one per recipe, two per recipe
    // of the recovering recipe's group
    assert!(csv.starts_with("# provenance: tool=ablations"), "{csv}");
    let group = aerotrack_registry::recipes::RECOVERY_GROUP;
    assert_eq!(csv.lines().count(), 2 + recipes + group.len(), "{csv}");
    for name in group {
        for seed in [0, 1] {
            assert!(
                csv.contains(&format!("\n{name},{seed},")),
                "{name} seed {seed}: {csv}"
            );
        }
    }
    assert!(
        stdout.contains(&format!(
            "{}: 2 agents of {EPISODES} episodes",
            aerotrack_registry::recipes::RECOVERY
        )),
        "{stdout}"
    );
    // every agent on the held-out cuts too: a column each, a number in every row
    let header = csv.lines().nth(1).unwrap();
    assert!(
        header.ends_with(",ro_pct,ro_pct_cut_110_157,ro_pct_cut_250_310,ro_pct_cut_250_370"),
        "{header}"
    );
    for row in csv.lines().skip(2) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), 9, "{row}");
        for c in &cells[5..] {
            let ro: f64 = c.parse().unwrap();
            assert!((0.0..=100.0).contains(&ro), "{row}");
        }
    }
    assert!(page.contains("## Held-out cuts"), "{page}");
    assert!(page.contains("| [250, 370) Ro total % |"), "{page}");
    // on those cuts every agent runs as often as in the study: twice the quick protocol's 10
    assert!(
        page.contains("Every agent through 20 runs of the robustness protocol with the cut"),
        "{page}"
    );

    // the study's first seeds are the reproduction's agents: reused, none trained; written
    // beside the reproduction's pages, as in docs/results
    let study = out.clone();
    let o = quick_tool("study", &ck, &study, &["--seeds", "2"]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", text(&o.stderr));
    for r in ["ours", "paper"] {
        let line = format!("{r}: 2 agents of {EPISODES} episodes (seed 0: reused, seed 1: reused)");
        assert!(stdout.contains(&line), "{line} in {stdout}");
    }
    assert!(study.join("STUDY.md").is_file());
    // the reproduction rerun quotes the study: its provenance, each recipe's seeds
    let o = quick(&ck, &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let page = std::fs::read_to_string(out.join("REPRODUCTION.md")).unwrap();
    assert!(page.contains("The study is this code's."), "{page}");
    for r in ["ours", "paper"] {
        assert!(page.contains(&format!("| `{r}` | 2 | ")), "{r} in {page}");
    }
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
        vec!["ablations", "--episodes", "0"],
        vec!["ablations", "--recovery-seeds", "0"],
        vec!["replicate"],
        vec![],
    ] {
        let o = xtask(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    }
}
