//! Records, for the reproduction: the compiler's version (for `RUN.md`) and a fingerprint
//! of the code that trains the networks — every file under `src` of the crates that decide
//! a trained weight or a selected checkpoint, each one's `Cargo.toml`, and `Cargo.lock` —
//! so that a checkpoint trained by other code is never reused or resumed. The crates that
//! only evaluate or report (`aerotrack-pid`, this one) are left out, so editing a page's
//! text does not retrain anything.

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
/// learners, and the evaluation and statistics behind the validation score.
const TRAINING_CRATES: [&str; 8] = [
    "aerotrack-geometry",
    "aerotrack-dynamics",
    "aerotrack-sim",
    "aerotrack-kernels",
    "aerotrack-recognition",
    "aerotrack-ppo",
    "aerotrack-eval",
    "aerotrack-stats",
];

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

    // this crate is crates/aerotrack-repro: the workspace root is two levels up
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let root = manifest
        .parent()
        .and_then(Path::parent)
        .map_or_else(|| PathBuf::from("../.."), Path::to_path_buf);
    let mut all = vec![root.join("Cargo.lock")];
    for name in TRAINING_CRATES {
        let c = root.join("crates").join(name);
        all.push(c.join("Cargo.toml"));
        files(&c.join("src"), &mut all);
        println!("cargo:rerun-if-changed={}", c.display());
    }
    all.sort();
    // FNV-1a 64 over each file's path (relative to the root) and bytes
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01B3);
        }
    };
    for path in &all {
        let Ok(bytes) = std::fs::read(path) else {
            continue;
        };
        let rel = path.strip_prefix(&root).unwrap_or(path);
        eat(rel.to_string_lossy().as_bytes());
        eat(&[0]);
        eat(&bytes);
        eat(&[0]);
    }
    println!("cargo:rustc-env=AEROTRACK_CODE_HASH={h:016x}");
    println!(
        "cargo:rerun-if-changed={}",
        root.join("Cargo.lock").display()
    );
}
