//! `cargo xtask rendered --quick`: the page with its provenance (the rendered code
//! fingerprint), the tables of the detector, of its calibration and of the detector against
//! the teacher, the CSVs; a rerun that reuses the cached detector and every cached state and
//! writes the same page but its cost line; and a results folder it may not use refused as a
//! usage error. Everything is written under the target directory.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::{text, xtask};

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
    for section in [
        "## The detector on held-out frames",
        "| 64 px and more |",
        "| zoom | frames | the top box is the vehicle |",
        "## The detector against the teacher",
        "| tracking, zoom 45–55× |",
        "## The SRM trained on `detector_p`",
        "## Cost",
    ] {
        assert!(page.contains(section), "missing {section}:\n{page}");
    }
    for csv in ["sizes.csv", "zooms.csv", "states.csv"] {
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
    let again = std::fs::read_to_string(out.join("RENDERED.md")).unwrap();
    assert_eq!(without_cost(&again), without_cost(&page));
    assert_eq!(
        std::fs::read_to_string(out.join("rendered/states.csv")).unwrap(),
        states
    );
}

#[test]
fn a_results_folder_holding_a_foreign_entry_is_a_usage_error() {
    let (ck, out) = (dir("rendered-ck2"), dir("rendered-foreign"));
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = rendered(&ck, &out);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("--out"), "{}", text(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
}
