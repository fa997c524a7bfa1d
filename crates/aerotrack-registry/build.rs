//! Records, for every tool: the compiler's version (for `RUN.md`) and a fingerprint of the
//! code that trains the networks — every file under `src` of the crates that decide a
//! trained weight or a selected checkpoint, each one's `Cargo.toml`, and the entries of
//! `Cargo.lock` those crates reach (their dependencies at their locked versions) — so that a
//! checkpoint trained by other code is never reused or resumed. The crates that only
//! evaluate, name or report (`aerotrack-pid`, this one, the reproduction, the command line)
//! are left out, so editing a page's text does not retrain anything.
//!
//! A second fingerprint, of the results, adds the crates that decide a number on a page
//! without deciding a weight (the baselines, the names and recipes): the pages record it, so
//! that a page made by other code is recognised as such.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// The crates whose code decides what training produces: the world, the kernels, the two
/// learners, the evaluation and statistics behind the validation score, the file layer
/// whose hash derives the seeds, and the demonstrator of a warm start (`predictive`, with
/// the PID it builds on).
const TRAINING_CRATES: [&str; 11] = [
    "aerotrack-files",
    "aerotrack-geometry",
    "aerotrack-dynamics",
    "aerotrack-sim",
    "aerotrack-kernels",
    "aerotrack-recognition",
    "aerotrack-ppo",
    "aerotrack-eval",
    "aerotrack-stats",
    "aerotrack-pid",
    "aerotrack-predictive",
];

/// Beside the training crates, the crates that decide a number on a results page without
/// deciding a trained weight: the names and recipes that pick the baselines and agents. The
/// results fingerprint ([`RESULTS_HASH`] in the crate) covers both lists; a page records it,
/// and `--check` calls a page from another results fingerprint older code's.
const RESULT_CRATES: [&str; 1] = ["aerotrack-registry"];

/// FNV-1a 64 over `crates`' manifests and sources (each file's path relative to `root`, then
/// its bytes) and the lock entries they reach, and how many files it read.
fn fingerprint(root: &Path, crates: &[&str]) -> (u64, usize) {
    let mut all = Vec::new();
    for name in crates {
        let c = root.join("crates").join(name);
        all.push(c.join("Cargo.toml"));
        let before = all.len();
        files(&c.join("src"), &mut all);
        // a fingerprint of missing sources would let checkpoints of other code be reused
        assert!(
            all.len() > before,
            "build.rs: no source files under {}",
            c.join("src").display()
        );
        println!("cargo:rerun-if-changed={}", c.display());
    }
    all.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01B3);
        }
    };
    // the lock file's packages that the crates reach, so that a dependency of a tool only
    // (a binding, a plotting crate of the reports) retrains nothing
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap_or_default();
    eat(b"Cargo.lock");
    eat(&[0]);
    eat(reachable_packages(&lock, crates).as_bytes());
    eat(&[0]);
    for path in &all {
        let bytes = std::fs::read(path)
            .unwrap_or_else(|e| panic!("build.rs: cannot read {}: {e}", path.display()));
        // relative, so that the fingerprint is the same wherever the checkout lives
        let rel = path.strip_prefix(root).unwrap_or_else(|_| {
            panic!(
                "build.rs: {} is not under {}",
                path.display(),
                root.display()
            )
        });
        eat(rel.to_string_lossy().as_bytes());
        eat(&[0]);
        eat(&bytes);
        eat(&[0]);
    }
    (h, all.len())
}

fn main() {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=AEROTRACK_RUSTC_VERSION={version}");
    println!("cargo:rerun-if-env-changed=RUSTC");

    // this crate is crates/aerotrack-registry: the workspace root is two levels up. Read at
    // run time: `env!` would bake in the directory the build script was compiled in, and
    // cargo reuses a compiled build script for another checkout of the same package that
    // shares the target directory, which would then hash the first checkout's files (or
    // none, once it is gone)
    let manifest = PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"),
    );
    let root = manifest
        .parent()
        .and_then(Path::parent)
        .map_or_else(|| PathBuf::from("../.."), Path::to_path_buf);
    let (code, files_n) = fingerprint(&root, &TRAINING_CRATES);
    let mut results_crates = TRAINING_CRATES.to_vec();
    results_crates.extend(RESULT_CRATES);
    let (results, _) = fingerprint(&root, &results_crates);
    println!("cargo:rustc-env=AEROTRACK_CODE_HASH={code:016x}");
    println!("cargo:rustc-env=AEROTRACK_RESULTS_HASH={results:016x}");
    println!("cargo:rustc-env=AEROTRACK_CODE_FILES={}", files_n);
    println!(
        "cargo:rustc-env=AEROTRACK_CODE_CRATES={}",
        TRAINING_CRATES.join(",")
    );
    println!(
        "cargo:rerun-if-changed={}",
        root.join("Cargo.lock").display()
    );
}

/// One `[[package]]` entry of a lock file: its text, name, version and dependencies (each
/// `name` or `name version`, with any source in brackets dropped).
struct LockEntry<'a> {
    text: &'a str,
    name: &'a str,
    version: &'a str,
    deps: Vec<(&'a str, Option<&'a str>)>,
}

fn quoted(line: &str) -> Option<&str> {
    let start = line.find('"')? + 1;
    let end = start + line[start..].find('"')?;
    Some(&line[start..end])
}

fn parse_entry(text: &str) -> LockEntry<'_> {
    let (mut name, mut version, mut deps) = ("", "", Vec::new());
    let mut in_deps = false;
    for line in text.lines() {
        let line = line.trim();
        if in_deps {
            if line.starts_with(']') {
                in_deps = false;
            } else if let Some(d) = quoted(line) {
                let mut parts = d.split(' ');
                let n = parts.next().unwrap_or("");
                deps.push((n, parts.next()));
            }
        } else if let Some(rest) = line.strip_prefix("name = ") {
            name = quoted(rest).unwrap_or("");
        } else if let Some(rest) = line.strip_prefix("version = ") {
            version = quoted(rest).unwrap_or("");
        } else if line.starts_with("dependencies = [") {
            in_deps = !line.ends_with(']');
            if !in_deps {
                // a one-line list
                for d in line.split('"').skip(1).step_by(2) {
                    let mut parts = d.split(' ');
                    let n = parts.next().unwrap_or("");
                    deps.push((n, parts.next()));
                }
            }
        }
    }
    LockEntry {
        text,
        name,
        version,
        deps,
    }
}

/// The text of every lock entry reachable from `roots` through the dependency lists, in
/// the file's order.
fn reachable_packages(lock: &str, roots: &[&str]) -> String {
    let entries: Vec<LockEntry<'_>> = lock.split("[[package]]").skip(1).map(parse_entry).collect();
    let mut keep = vec![false; entries.len()];
    let mut queue: Vec<(&str, Option<&str>)> = roots.iter().map(|r| (*r, None)).collect();
    while let Some((name, version)) = queue.pop() {
        for (i, e) in entries.iter().enumerate() {
            if e.name == name && version.is_none_or(|v| v == e.version) && !keep[i] {
                keep[i] = true;
                queue.extend(e.deps.iter().copied());
            }
        }
    }
    entries
        .iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(e, _)| e.text)
        .collect()
}
