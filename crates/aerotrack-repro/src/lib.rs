//! The reproduction of *Air-to-Ground Active Object Tracking via Reinforcement Learning* as
//! a library: the pipeline behind `cargo xtask reproduce` ([`reproduce`]: train or reuse the
//! state recognition model and the agent, run the paper's protocols for every controller,
//! judge each claim, write `docs/results/`), and what every tool shares: controllers,
//! recognisers and worlds by name ([`registry`]), progress reporting ([`progress`]) and the
//! command-line conventions ([`cli`]). The examples, `xtask` and a binding call it; none of
//! them holds logic of its own.
//!
//! # Example
//! ```
//! use aerotrack_repro::registry;
//! use aerotrack_sim::{Env, Scenario, World};
//!
//! // a controller by name, for episodes of the paper's world
//! let world = registry::world(None, "default")?;
//! let factory = registry::controller_factory("pid", &world, false)?;
//! let config = world.config("s-curve")?;
//! let mut pid = factory(config.get()).expect("pid builds");
//! let mut env = Env::new(&config);
//! let last = env.episode(pid.as_mut(), 7, 50).last().expect("51 frames");
//! assert_eq!(last.step, 50);
//! assert!(registry::controller_factory("nobody", &world, false).is_err());
//! # let _ = Scenario::builtin_names();
//! # Ok::<(), aerotrack_repro::ReproError>(())
//! ```
//!
//! # References
//! - The paper's §4 (protocols, Fig. 4, Tables 1–3, Fig. 5) as `docs/results/REPRODUCTION.md`
//!   lays them out; the rules of each verdict are printed on that page.

pub mod ablations;
pub mod check;
pub mod claims;
pub mod cli;
pub mod error;
pub mod folder;
pub mod pipeline;
pub mod progress;
pub mod quickstart;
pub mod recipes;
pub mod registry;
pub mod report;
pub mod samples;
pub mod sweep;
pub mod targets;
pub mod train;

pub use error::{ReproError, Result};
pub use pipeline::{CODE_HASH, Plan, ReproduceArgs, reproduce};

/// The compiler that built this crate (for the run record).
pub const RUSTC_VERSION: &str = env!("AEROTRACK_RUSTC_VERSION");
