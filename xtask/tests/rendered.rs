//! `cargo xtask rendered --quick`: the page with its provenance (the rendered code
//! fingerprint), the tables of the detector, of its calibration and of the detector against
//! the teacher, of the SRM trained on `detector_p`, of the agents trained with it and of the
//! controllers in the rendered world beside the engine-free one, the CSVs; a rerun that
//! reuses the cached detector, every cached state, every agent and every rendered episode
//! and writes the same page but its cost line (the records' date pinned by
//! `common::xtask`); and a results folder it may not use refused as a usage error.
//! Everything is written under the target directory.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::{PINNED_DATE, text, xtask};

fn rendered(ck: &Path, out: &Path) -> Output {
    xtask(&[
        "rendered",
        "--quick",
        "--checkpoints",
        ck.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

fn check(ck: &Path, out: &Path) -> Output {
    xtask(&[
        "rendered",
        "--quick",
        "--check",
        "--checkpoints",
        ck.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The page without its cost section (the only part that depends on the machine).
fn without_cost(page: &str) -> &str {
    page.split("## Cost").next().unwrap_or(page)
}

#[test]
fn a_quick_run_writes_its_page_and_a_rerun_reuses_the_caches() {
    let (ck, out) = (dir("rendered-ck"), dir("rendered-out"));
    let first = rendered(&ck, &out);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let page = std::fs::read_to_string(out.join("RENDERED.md")).unwrap();
    assert!(
        page.contains("<!-- provenance: tool=rendered settings=quick code="),
        "{page}"
    );
    assert!(page.contains("the rendered code fingerprint"), "{page}");
    // the date is pinned (`common::xtask`), so a rerun after midnight writes the same bytes
    assert!(page.contains(&format!(" date={PINNED_DATE} ")), "{page}");
    for section in [
        "## The detector on held-out frames",
        "| 64 px and more |",
        "| zoom | frames | the top box is the vehicle |",
        "## The detector against the teacher",
        "| tracking, zoom 45–55× |",
        "### Calibration curves",
        "### The transfer probability function",
        "### One factor at a time",
        "### Where they disagree",
        "## The SRM trained on `detector_p`",
        "(only the states read: the plumbing, not a finding)",
        "**The scene's part of the label noise**",
        "## Agents trained with the SRM of `detector_p`",
        "| `ours, detector SRM` | 1 |",
        "Probability of improvement",
        "## The agents in the rendered world",
        "| `ours, detector SRM (seed 0)` |",
        "| `recovery (seed 0)` |",
        "| `quantized-truth` |",
        "64 of its 64 (controller, scenario) units rendered in it",
        "Each agent's verdicts on the paper's claims in both worlds",
        "## Training speed: the engine-free simulator against the rendered world",
        "| rendered | off |",
        "## Cost",
    ] {
        assert!(page.contains(section), "missing {section}:\n{page}");
    }
    assert!(
        page.contains("agents=ours:0-1,ours@srm-detector:0-1,paper:0,recovery:0"),
        "{page}"
    );
    for csv in [
        "sizes.csv",
        "zooms.csv",
        "states.csv",
        "agents.csv",
        "world.csv",
        "disagreement.csv",
        "speed.csv",
        "scenes.csv",
    ] {
        let t = std::fs::read_to_string(out.join("rendered").join(csv)).unwrap();
        assert!(t.starts_with("# provenance: tool=rendered"), "{csv}");
        assert!(t.lines().count() > 3, "{csv}: {t}");
    }
    // 24,000 states, every 400th: 60 rows after the record and the header
    let states = std::fs::read_to_string(out.join("rendered/states.csv")).unwrap();
    assert_eq!(states.lines().count(), 62);
    let second = rendered(&ck, &out);
    assert!(second.status.success(), "{}", text(&second.stderr));
    let log = text(&second.stdout);
    assert!(log.contains("detector: reused"), "{log}");
    assert!(log.contains("(0 this run)"), "{log}");
    // the states read in other scenes come from the cache too
    assert!(!log.contains("other scenes in"), "{log}");
    assert!(
        log.contains(
            "detector SRM: ours: 2 agents of 60 episodes (seed 0: reused, seed 1: reused)"
        ),
        "{log}"
    );
    let again = std::fs::read_to_string(out.join("RENDERED.md")).unwrap();
    assert!(
        again.contains("0 of its 64 (controller, scenario) units rendered in it"),
        "{again}"
    );
    assert_eq!(without_cost(&again), without_cost(&page));
    assert_eq!(
        std::fs::read_to_string(out.join("rendered/states.csv")).unwrap(),
        states
    );
    // --check regenerates from the complete caches and finds nothing
    let ok = check(&ck, &out);
    assert!(ok.status.success(), "{}", text(&ok.stderr));
    assert!(
        text(&ok.stdout).contains("9 files regenerated from the caches and compared"),
        "{}",
        text(&ok.stdout)
    );
    // a CSV whose numbers changed is a difference
    let world = out.join("rendered/world.csv");
    let csv = std::fs::read_to_string(&world).unwrap();
    std::fs::write(&world, csv.replacen("engine-free,", "engine-free,9", 1)).unwrap();
    let bad = check(&ck, &out);
    assert_eq!(bad.status.code(), Some(1), "{}", text(&bad.stdout));
    assert!(
        text(&bad.stdout).contains("rendered/world.csv: 1 of"),
        "{}",
        text(&bad.stdout)
    );
    // a CSV that claims another code is named with both fingerprints, without regenerating
    let code = csv
        .split("code=")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap();
    std::fs::write(
        &world,
        csv.replace(&format!("code={code}"), "code=0123456789abcdef"),
    )
    .unwrap();
    let stale = check(&ck, &out);
    assert_eq!(stale.status.code(), Some(1), "{}", text(&stale.stdout));
    let said = text(&stale.stdout);
    assert!(
        said.contains(
            "rendered/world.csv: claims to be current but was made by code 0123456789abcdef"
        ) && said.contains(code),
        "{said}"
    );
    assert!(!said.contains("regenerated from the caches"), "{said}");
}

#[test]
fn check_without_a_page_fails() {
    let (ck, out) = (dir("rendered-ck3"), dir("rendered-none"));
    let o = check(&ck, &out);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("RENDERED.md: not in"),
        "{}",
        text(&o.stdout)
    );
}
