//! What every front end of aerotrack shares — the reproduction, the examples, the xtask and
//! the Python binding — and nothing of a command line: the controllers, recognisers, sensors
//! and worlds by name ([`names`], re-exported here), the training recipes ([`recipes`]), the
//! fingerprint of the code that trains the networks ([`CODE_HASH`]), and the one error type of
//! the tools ([`ToolError`], with its exit-code class). No clap, no indicatif, no pipeline:
//! the binding links this crate and the libraries below it only.
//!
//! # Example
//! ```
//! use aerotrack_registry as registry;
//! use aerotrack_sim::World;
//!
//! // a controller by name, for episodes of the paper's world
//! let world = registry::world(None, "default")?;
//! let factory = registry::controller_factory("pid", &world, false)?;
//! let config = world.config("s-curve")?;
//! let mut pid = factory(config.get()).expect("pid builds");
//! let mut env = aerotrack_sim::Env::new(&config);
//! let last = env.episode(pid.as_mut(), 7, 50).last().expect("51 frames");
//! assert_eq!(last.step, 50);
//! assert!(registry::controller_factory("nobody", &world, false).is_err());
//! assert!(registry::recipes::recipe("paper").is_some());
//! # Ok::<(), aerotrack_registry::ToolError>(())
//! ```

pub mod error;
pub mod names;
pub mod recipes;

pub use error::{Result, ToolError};
pub use names::*;

/// The fingerprint of the code that decides a trained weight or a selected checkpoint
/// (`build.rs`): FNV-1a 64 over the sources of the training crates, their manifests and the
/// lock entries they reach. Checkpoints record it; one of other code is never reused.
pub const CODE_HASH: &str = env!("AEROTRACK_CODE_HASH");

/// The fingerprint of the code that decides a number on a results page (`build.rs`): the
/// training crates of [`CODE_HASH`] and the baselines, names and recipes (`aerotrack-pid`,
/// `aerotrack-predictive`, this crate). Every page and CSV of the results records it; a
/// page that records another was made by other code. Page wording is not covered: the
/// reproduction's own pages are checked by regenerating them.
pub const RESULTS_HASH: &str = env!("AEROTRACK_RESULTS_HASH");

/// The training crates the fingerprint covers (comma-separated, as `build.rs` lists them).
pub const CODE_CRATES: &str = env!("AEROTRACK_CODE_CRATES");

/// How many files the fingerprint covers (a test holds it to this checkout's count).
pub const CODE_FILES: &str = env!("AEROTRACK_CODE_FILES");

/// The compiler that built this crate (for the run record).
pub const RUSTC_VERSION: &str = env!("AEROTRACK_RUSTC_VERSION");

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

    fn root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    #[test]
    fn every_listed_controller_builds_under_its_own_name() {
        // CONTROLLERS and controller_factory name the same set, each one as it names itself
        let world = aerotrack_sim::World::paper();
        let config = world.config("normal").unwrap();
        let names: Vec<&str> = CONTROLLERS.split(", ").collect();
        assert!(names.contains(&"pid-discrete") && names.contains(&"pid-zoom"));
        for name in names.into_iter().filter(|n| !n.starts_with("ppo:")) {
            let factory = controller_factory(name, &world, false).unwrap();
            assert_eq!(factory(config.get()).unwrap().name(), name);
        }
    }

    #[test]
    fn the_code_fingerprint_covers_this_checkouts_sources() {
        fn count(dir: &Path) -> usize {
            std::fs::read_dir(dir)
                .unwrap()
                .flatten()
                .map(|e| {
                    let p = e.path();
                    if p.is_dir() { count(&p) } else { 1 }
                })
                .sum()
        }
        let crates = root().join("crates");
        let names: Vec<&str> = CODE_CRATES.split(',').collect();
        assert!(names.contains(&"aerotrack-sim") && names.contains(&"aerotrack-kernels"));
        assert!(names.contains(&"aerotrack-files"));
        // the warm start's demonstrator decides trained weights
        assert!(names.contains(&"aerotrack-predictive") && names.contains(&"aerotrack-pid"));
        let here: usize = names
            .iter()
            .map(|n| 1 + count(&crates.join(n).join("src")))
            .sum();
        let hashed: usize = CODE_FILES.parse().unwrap();
        assert_eq!(hashed, here);
        assert!(here > 2 * names.len(), "{here} files");
        assert_eq!(CODE_HASH.len(), 16);
        // the results fingerprint covers more than the training code, so it differs
        assert_eq!(RESULTS_HASH.len(), 16);
        assert_ne!(RESULTS_HASH, CODE_HASH);
    }
}
