//! `--check`: compares the regenerated files with the committed ones, byte for byte, and
//! prints a readable summary of the lines that differ.
//!
//! Compared: every file the run writes except `RUN.md` (run time, machine, measured speed),
//! every other file already in the results directory (one the run no longer writes is a
//! difference), and, for the default run, the README's results block; the provenance
//! record's date is masked (the one field that changes between two runs of the same code).
//! The pages the reproduction does not regenerate (the map, the ablations, the study) are
//! judged by their provenance instead: one that claims to be of the code that stands and is
//! not is a difference, named with both fingerprints; so is the rendered world's page and
//! its CSVs, against the rendered code fingerprint (`cargo xtask rendered --check` compares
//! more).

use std::collections::BTreeSet;
use std::path::Path;

use aerotrack_registry::error::{Result, io};

use crate::names::readme_block_of;
use crate::names::{README_BEGIN, README_END, RUN_PAGE};
use crate::plan::Plan;
use crate::provenance::{OLDER, Record, judge, mask_date};

/// Lines shown per differing file.
const SHOWN: usize = 3;
/// Characters shown per line.
const WIDTH: usize = 150;

/// The regular, non-hidden files of `dir` (none when it does not exist).
fn listing(dir: &Path) -> Result<BTreeSet<String>> {
    let mut names = BTreeSet::new();
    if !dir.exists() {
        return Ok(names);
    }
    for entry in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let entry = entry.map_err(|e| io(dir, e))?;
        let name = entry.file_name().to_string_lossy().to_string();
        if entry
            .file_type()
            .map_err(|e| io(&entry.path(), e))?
            .is_file()
            && !name.starts_with('.')
            && name != RUN_PAGE
            && name != crate::names::RENDERED_PAGE
            && !crate::names::QUOTED
                .iter()
                .any(|(page, _, _)| *page == name)
        {
            names.insert(name);
        }
    }
    Ok(names)
}

fn clip(line: &str) -> String {
    if line.chars().count() > WIDTH {
        format!("{}…", line.chars().take(WIDTH).collect::<String>())
    } else {
        line.to_string()
    }
}

/// The differing lines of two texts, compared line by line (the files are row-aligned:
/// tables, CSV rows, SVG elements): how many differ and the first few.
pub fn line_diff(old: &str, new: &str) -> (usize, usize, Vec<String>) {
    let (a, b): (Vec<&str>, Vec<&str>) = (old.lines().collect(), new.lines().collect());
    let n = a.len().max(b.len());
    let mut differing = 0;
    let mut shown = Vec::new();
    for i in 0..n {
        let (x, y) = (a.get(i), b.get(i));
        if x != y {
            differing += 1;
            if shown.len() < SHOWN {
                shown.push(format!(
                    "    line {}:\n      - {}\n      + {}",
                    i + 1,
                    x.map_or("(none)".into(), |s| clip(s)),
                    y.map_or("(none)".into(), |s| clip(s))
                ));
            }
        }
    }
    (differing, n, shown)
}

/// The quoted pages' problems: each one present in the results directory (and the file of
/// its numbers) judged by its provenance, without regenerating it.
fn quoted(plan: &Plan) -> Result<Vec<String>> {
    let mut problems = Vec::new();
    for (page, data, _) in crate::names::QUOTED {
        for name in [page, data] {
            let path = plan.out.join(name);
            if !path.is_file() {
                continue;
            }
            let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
            // a labelled page speaks for the numbers beside it
            let labelled = name == data
                && std::fs::read_to_string(plan.out.join(page))
                    .ok()
                    .and_then(|t| Record::parse(&t))
                    .is_some_and(|p| p.status == OLDER);
            if !labelled {
                problems.extend(judge(name, &text, plan.world.hash()));
            }
        }
    }
    Ok(problems)
}

/// Compares `plan.out` (committed) with `plan.write_dir` (regenerated); prints the
/// differences, with the `others` a caller judged (the rendered page's provenance), and
/// returns whether there are none.
pub fn run(
    plan: &Plan,
    written: &[String],
    readme: Option<&str>,
    others: Vec<String>,
) -> Result<bool> {
    let (committed, fresh) = (&plan.out, &plan.write_dir);
    let mut names = listing(committed)?;
    names.extend(written.iter().filter(|n| n.as_str() != RUN_PAGE).cloned());
    let mut problems = Vec::new();
    for name in &names {
        let (old, new) = (committed.join(name), fresh.join(name));
        match (old.is_file(), written.contains(name)) {
            (false, _) => problems.push(format!("  {name}: new, not in {}", plan.show(committed))),
            (true, false) => problems.push(format!(
                "  {name}: no longer generated (would be stale in {})",
                plan.show(committed)
            )),
            (true, true) => {
                let (a, b) = (
                    std::fs::read(&old).map_err(|e| io(&old, e))?,
                    std::fs::read(&new).map_err(|e| io(&new, e))?,
                );
                let (a, b) = (
                    mask_date(&String::from_utf8_lossy(&a)),
                    mask_date(&String::from_utf8_lossy(&b)),
                );
                if a != b {
                    let (k, n, shown) = line_diff(&a, &b);
                    let mut p = format!("  {name}: {k} of {n} lines differ");
                    for s in shown {
                        p.push('\n');
                        p.push_str(&s);
                    }
                    problems.push(p);
                }
            }
        }
    }
    problems.extend(quoted(plan)?);
    problems.extend(others);
    if let Some(block) = readme {
        let path = plan.root.join("README.md");
        let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
        match readme_block_of(&text) {
            None => problems.push(format!(
                "  README.md: no results block ({README_BEGIN} … {README_END})"
            )),
            Some(old) if old != block => {
                let (k, n, shown) = line_diff(old, block);
                let mut p = format!("  README.md results block: {k} of {n} lines differ");
                for s in shown {
                    p.push('\n');
                    p.push_str(&s);
                }
                problems.push(p);
            }
            Some(_) => {}
        }
    }
    aerotrack_cli::cli::say(format_args!(
        "check: {} files of {} against the regenerated {} ({RUN_PAGE} is not compared)",
        names.len(),
        plan.show(committed),
        plan.show(fresh)
    ));
    if problems.is_empty() {
        aerotrack_cli::cli::say(format_args!("check: ok, nothing would change"));
        return Ok(true);
    }
    for p in &problems {
        aerotrack_cli::cli::say(format_args!("{p}"));
    }
    aerotrack_cli::cli::say(format_args!(
        "check: FAILED, {} differences; rerun `cargo xtask reproduce` and commit the results",
        problems.len()
    ));
    Ok(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_diff_counts_and_shows_lines() {
        let (k, n, shown) = line_diff("a\nb\nc\n", "a\nB\nc\nd\n");
        assert_eq!((k, n), (2, 4));
        assert!(
            shown[0].contains("line 2") && shown[0].contains("- b") && shown[0].contains("+ B")
        );
        assert!(shown[1].contains("(none)"));
        assert_eq!(line_diff("x\n", "x\n").0, 0);
    }

    #[test]
    fn readme_block_is_found_between_markers() {
        let text = format!("intro\n{README_BEGIN}\nrows\n{README_END}\nrest\n");
        assert_eq!(
            readme_block_of(&text),
            Some(format!("{README_BEGIN}\nrows\n{README_END}").as_str())
        );
        assert_eq!(readme_block_of("no block"), None);
    }
}
