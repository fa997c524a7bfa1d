//! Records, for `cargo xtask reproduce`: the compiler's version (for `RUN.md`) and a
//! fingerprint of the code that trains the networks — every file under `crates/*/src`, each
//! crate's `Cargo.toml` and `Cargo.lock` — so that a checkpoint trained by other code is
//! never reused (its directory name includes the fingerprint).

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

fn main() {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=XTASK_RUSTC_VERSION={version}");
    println!("cargo:rerun-if-env-changed=RUSTC");

    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from(".."), Path::to_path_buf);
    let mut all = vec![root.join("Cargo.lock")];
    if let Ok(crates) = std::fs::read_dir(root.join("crates")) {
        for c in crates.flatten() {
            all.push(c.path().join("Cargo.toml"));
            files(&c.path().join("src"), &mut all);
        }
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
    println!("cargo:rustc-env=XTASK_CODE_HASH={h:016x}");
    println!("cargo:rerun-if-changed={}", root.join("crates").display());
    println!(
        "cargo:rerun-if-changed={}",
        root.join("Cargo.lock").display()
    );
}
