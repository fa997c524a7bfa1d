//! `cargo xtask study --quick` at tiny sizes: the page with its power calculation, its
//! provenance record, the recovering agent's targets, the behaviour around the cut and the
//! confirmation; the CSV with one row per agent and the cuts' CSV; a rerun that reuses
//! every checkpoint; and the command line's errors. Everything is written under the target directory.

use std::path::Path;
use std::process::Output;

mod common;

use common::{committed_results, fresh, succeeded, usage_errors, xtask};

/// Per-seed Ro given to the power calculation (inputs, not expected results).
const RO_OURS: &str = "7.7,20.7,31.6,40.0,54.0";
const RO_PAPER: &str = "0.55,15.0,39.0,70.0,92.6";

fn study(ck: &Path, out: &Path) -> Output {
    xtask(&[
        "study",
        "--quick",
        "--episodes",
        "8",
        "--seeds",
        "2",
        "--checkpoints",
        ck.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--ro-ours",
        RO_OURS,
        "--ro-paper",
        RO_PAPER,
    ])
}

#[test]
fn a_tiny_study_writes_its_page_and_a_rerun_reuses_every_agent() {
    let (ck, out) = fresh("xtask-study-quick");
    let stdout = succeeded(&study(&ck, &out));
    // two seeds of each of the three recipes, two fresh seeds of the candidate
    assert_eq!(stdout.matches(": trained ").count(), 8, "{stdout}");

    let page = std::fs::read_to_string(out.join("STUDY.md")).unwrap();
    let record = page.lines().find(|l| l.contains("provenance:")).unwrap();
    assert!(record.contains("tool=study settings=quick"), "{record}");
    assert!(
        record.contains("agents=ours:0-1,paper:0-1,recovery:0-3"),
        "{record}"
    );
    let at = |h: &str| page.find(h).unwrap_or_else(|| panic!("{h} in {page}"));
    assert!(at("## Power calculation") < at("## Per agent"));
    assert!(at("## Per agent") < at("## Agent-level comparisons"));
    assert!(at("## Agent-level comparisons") < at("## The recovering agent's targets"));
    assert!(at("## The recovering agent's targets") < at("## During and after the cut"));
    assert!(at("## During and after the cut") < at("## Confirmation"));
    assert!(at("### Fresh training seeds") < at("### Held-out cuts"));
    assert!(at("### Held-out cuts") < at("## Cost"));
    for cut in ["[110, 157)", "[250, 310)", "[250, 370)"] {
        assert!(
            page.contains(&format!("| {cut} | `recovery` | 4 |")),
            "{page}"
        );
        assert!(page.contains(&format!("| {cut} | `ours` | 2 |")), "{page}");
    }
    assert!(page.contains("training seeds 2–3"), "{page}");
    assert!(page.contains("(not met, not judged)") || page.contains("(met, not judged)"));
    assert!(page.contains("| 25 points |") && page.contains("| 17 points |"));
    assert!(
        page.contains(RO_OURS.split(',').next().unwrap()),
        "the spreads are quoted"
    );

    let csv = std::fs::read_to_string(out.join("study/study.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("# provenance:"));
    assert!(lines.next().unwrap().starts_with("recipe,training_seed,"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let ids: Vec<(&str, &str)> = rows.iter().map(|r| (r[0], r[1])).collect();
    assert_eq!(
        ids,
        [
            ("ours", "0"),
            ("ours", "1"),
            ("paper", "0"),
            ("paper", "1"),
            ("recovery", "0"),
            ("recovery", "1")
        ]
    );
    assert!(rows.iter().all(|r| r.len() == 6));
    let cuts = std::fs::read_to_string(out.join("study/cuts.csv")).unwrap();
    let mut lines = cuts.lines().skip(1);
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&head[..4], ["set", "recipe", "training_seed", "cut"]);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == head.len()), "{cuts}");
    let count = |set: &str| rows.iter().filter(|r| r[0] == set).count();
    // ours and the candidate in the study; the fresh two; 3 cuts × (2 + 4) agents
    assert_eq!(
        (count("study"), count("fresh"), count("held-out")),
        (4, 2, 18)
    );

    // a rerun trains nothing and writes the same CSV
    let stdout = succeeded(&study(&ck, &out));
    assert_eq!(stdout.matches(": reused ").count(), 8, "{stdout}");
    assert_eq!(stdout.matches(": trained ").count(), 0, "{stdout}");
    assert_eq!(
        std::fs::read_to_string(out.join("study/study.csv")).unwrap(),
        csv
    );
    assert_eq!(
        std::fs::read_to_string(out.join("study/cuts.csv")).unwrap(),
        cuts
    );
    // its cost line says in words that nothing was trained (a sum over no agents is -0.0)
    let page = std::fs::read_to_string(out.join("STUDY.md")).unwrap();
    assert!(
        page.contains("of the 8 agents (the confirmation's among them), none was trained"),
        "{page}"
    );
    assert!(!page.contains("-0 s"), "{page}");
    // the held-out cuts at twice the quick protocol's 10 robustness runs
    assert!(
        page.contains("through 20 runs of the robustness protocol with the cut moved"),
        "{page}"
    );
}

#[test]
fn bad_study_options_exit_2_naming_the_option() {
    let (ck, _) = fresh("xtask-study-bad");
    let committed = committed_results();
    usage_errors(
        &["study", "--quick", "--checkpoints", ck.to_str().unwrap()],
        &[
            (vec!["--seeds", "1"], "--seeds"),
            (vec!["--ro-ours", "1,2"], "--ro-paper"),
            (vec!["--out", &committed], "--out"),
            (vec!["--only", "ours:x"], "--only"),
        ],
    );
}
