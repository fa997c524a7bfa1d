//! `cargo xtask budget --quick` at tiny sizes: the page, its provenance record, the CSV of
//! every agent and the learning curves, a rerun that reuses every checkpoint, and the
//! command line's errors. Everything is written under the target directory.

use std::path::Path;
use std::process::Output;

mod common;

use common::{committed_results, fresh, succeeded, usage_errors, xtask};

fn budget(ck: &Path, out: &Path) -> Output {
    xtask(&[
        "budget",
        "--quick",
        "--budgets",
        "4,8",
        "--checkpoints",
        ck.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn a_tiny_budget_curve_writes_its_page_and_a_rerun_reuses_every_agent() {
    let (ck, out) = fresh("xtask-budget-quick");
    let stdout = succeeded(&budget(&ck, &out));
    assert_eq!(stdout.matches(": trained ").count(), 4, "{stdout}");

    let page = std::fs::read_to_string(out.join("BUDGET.md")).unwrap();
    let record = page.lines().find(|l| l.contains("provenance:")).unwrap();
    assert!(record.contains("tool=budget settings=quick"), "{record}");
    assert!(record.contains("agents=ours:0-1"), "{record}");
    let at = |h: &str| page.find(h).unwrap_or_else(|| panic!("{h} in {page}"));
    assert!(at("| 4 | ") < at("| 8 | "), "one row a length, in order");
    assert!(at("## Per seed") < at("## Learning curves"));
    assert!(at("## Learning curves") < at("## Cost"));

    let csv = std::fs::read_to_string(out.join("budget/budget.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("# provenance:"));
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("episodes,seed,episodes_done,")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let ids: Vec<(&str, &str, &str)> = rows.iter().map(|r| (r[0], r[1], r[2])).collect();
    assert_eq!(
        ids,
        [
            ("4", "0", "4"),
            ("4", "1", "4"),
            ("8", "0", "8"),
            ("8", "1", "8")
        ],
        "each agent trained for its own length"
    );
    // the learning curves in windows of a tenth of the shortest length (here 1 episode)
    let curves = std::fs::read_to_string(out.join("budget/learning_curves.csv")).unwrap();
    assert_eq!(curves.lines().count(), 2 + 2 * 4 + 2 * 8, "{curves}");
    for svg in ["cle.svg", "ro.svg", "learning_curves.svg"] {
        let s = std::fs::read_to_string(out.join("budget").join(svg)).unwrap();
        assert!(s.starts_with("<svg") && s.contains("8 episodes"), "{svg}");
    }

    // a rerun trains nothing and writes the same CSV
    let stdout = succeeded(&budget(&ck, &out));
    assert_eq!(stdout.matches(": reused ").count(), 4, "{stdout}");
    assert_eq!(stdout.matches(": trained ").count(), 0, "{stdout}");
    let again_csv = std::fs::read_to_string(out.join("budget/budget.csv")).unwrap();
    let figures = |t: &str| -> Vec<String> {
        // the training seconds (column 6) and the provenance (column 5) differ by design
        t.lines()
            .skip(2)
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                [&c[..4], &c[6..]].concat().join(",")
            })
            .collect()
    };
    assert_eq!(figures(&again_csv), figures(&csv));
}

#[test]
fn bad_budget_options_exit_2_naming_the_option() {
    let (ck, _) = fresh("xtask-budget-bad");
    let committed = committed_results();
    usage_errors(
        &["budget", "--quick", "--checkpoints", ck.to_str().unwrap()],
        &[
            (vec!["--budgets", "8,4"], "--budgets"),
            (vec!["--budgets", "0"], "--budgets"),
            (vec!["--budgets", "x"], "--budgets"),
            (vec!["--seeds", "0"], "--seeds"),
            (vec!["--out", &committed], "--out"),
        ],
    );
}
