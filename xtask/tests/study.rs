//! `cargo xtask study --quick` at tiny sizes: the page with its power calculation and its
//! provenance record, the CSV with one row per agent, a rerun that reuses every checkpoint,
//! and the command line's errors. Everything is written under the target directory.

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
    assert_eq!(stdout.matches(": trained ").count(), 4, "{stdout}");

    let page = std::fs::read_to_string(out.join("STUDY.md")).unwrap();
    let record = page.lines().find(|l| l.contains("provenance:")).unwrap();
    assert!(record.contains("tool=study settings=quick"), "{record}");
    assert!(record.contains("agents=ours:0-1,paper:0-1"), "{record}");
    let at = |h: &str| page.find(h).unwrap_or_else(|| panic!("{h} in {page}"));
    assert!(at("## Power calculation") < at("## Per agent"));
    assert!(at("## Per agent") < at("## Agent-level comparisons"));
    assert!(at("## Agent-level comparisons") < at("## Cost"));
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
        [("ours", "0"), ("ours", "1"), ("paper", "0"), ("paper", "1")]
    );
    assert!(rows.iter().all(|r| r.len() == 6));

    // a rerun trains nothing and writes the same CSV
    let stdout = succeeded(&study(&ck, &out));
    assert_eq!(stdout.matches(": reused ").count(), 4, "{stdout}");
    assert_eq!(stdout.matches(": trained ").count(), 0, "{stdout}");
    assert_eq!(
        std::fs::read_to_string(out.join("study/study.csv")).unwrap(),
        csv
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
