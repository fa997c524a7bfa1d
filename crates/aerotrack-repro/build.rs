//! Fingerprints of the code behind `cargo xtask rendered` beyond what the results
//! fingerprint (`aerotrack_registry::RESULTS_HASH`) covers: `AEROTRACK_RENDER_HASH` of the
//! rendered world, the detector and the command's stages that decide a cached detector or
//! a cached reading or episode (every file under their `src`, their manifests, and the whole
//! `Cargo.lock`: a dependency's version can move a rendered pixel or a trained weight), the
//! key of the caches; `AEROTRACK_RENDERED_PAGE_HASH` of those and the rest of the command's
//! module (its page), recorded on the page. Editing the page's text re-renders nothing; the
//! engine-free pages do not depend on these crates and keep their fingerprint. Every file
//! is named by its path relative to the workspace root, so that a clone anywhere computes
//! the same fingerprints (a test in `provenance` recomputes them from relative paths).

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

/// FNV-1a 64 over each file's path relative to `root`, then its bytes, in path order.
fn fnv(root: &Path, mut all: Vec<PathBuf>) -> u64 {
    all.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01B3);
        }
    };
    for path in &all {
        // relative, so that the fingerprint is the same wherever the checkout lives
        let rel = path.strip_prefix(root).unwrap_or_else(|_| {
            panic!(
                "build.rs: {} is not under {}",
                path.display(),
                root.display()
            )
        });
        eat(rel.to_string_lossy().as_bytes());
        eat(&std::fs::read(path).unwrap_or_else(|e| panic!("build.rs: {}: {e}", path.display())));
    }
    h
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest.join("../..");
    let mut cached = Vec::new();
    for name in ["aerotrack-render", "aerotrack-detect"] {
        let c = root.join("crates").join(name);
        cached.push(c.join("Cargo.toml"));
        let before = cached.len();
        files(&c.join("src"), &mut cached);
        assert!(
            cached.len() > before,
            "build.rs: no sources under {}",
            c.display()
        );
        println!("cargo:rerun-if-changed={}", c.display());
    }
    // from the root, not from `manifest`: every path must strip against `root`
    let module = root.join("crates/aerotrack-repro/src/rendered");
    // the stages whose code decides a cached detector, a cached state's reading or a
    // cached episode of the rendered world or a cached timing of Algorithm 1
    for stage in ["detector.rs", "speed.rs", "versus.rs", "world.rs"] {
        cached.push(module.join(stage));
    }
    cached.push(root.join("Cargo.lock"));
    println!("cargo:rerun-if-changed={}", module.display());
    println!(
        "cargo:rerun-if-changed={}",
        root.join("Cargo.lock").display()
    );
    let mut page = cached.clone();
    files(&module, &mut page);
    page.sort();
    page.dedup();
    println!(
        "cargo:rustc-env=AEROTRACK_RENDER_HASH={:016x}",
        fnv(&root, cached)
    );
    println!(
        "cargo:rustc-env=AEROTRACK_RENDERED_PAGE_HASH={:016x}",
        fnv(&root, page)
    );
}
