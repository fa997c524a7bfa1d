//! The reproduction of *Air-to-Ground Active Object Tracking via Reinforcement Learning* as
//! a library: the pipeline behind `cargo xtask reproduce` ([`reproduce`]: train or reuse the
//! state recognition model and the agent, run the paper's protocols for every controller,
//! judge each claim, write `docs/results/`), the claims map ([`sweep`]), the ablations
//! ([`ablations`]) and the many-seed study ([`study`]). What every front end shares (names, recipes, the code fingerprint, the
//! error type) is `aerotrack-registry`'s; the command-line dialect is `aerotrack-cli`'s.
//!
//! # Example
//! ```
//! use aerotrack_repro::{Plan, ReproduceArgs};
//!
//! // the quick plan: small sizes, written under target/, never into docs/results
//! let args = ReproduceArgs { quick: true, ..Default::default() };
//! let plan = Plan::new(&args, std::path::Path::new("."))?;
//! assert!(plan.out.ends_with("target/aerotrack/quick"));
//! assert_eq!(plan.sizes.seeds, 2);
//! # Ok::<(), aerotrack_repro::ToolError>(())
//! ```
//!
//! # References
//! - The paper's §4 (protocols, Fig. 4, Tables 1–3, Fig. 5) as `docs/results/REPRODUCTION.md`
//!   lays them out; the rules of each verdict are printed on that page.

// The layers, each importing only those above it in this list (`xtask/tests/tidy/graph.rs`
// fails on a cycle): names → provenance → plan → train → stages → analysis → pages → output, then the
// commands (reproduce, sweep, ablations, quickstart), which may use any layer.
pub mod ablations;
pub mod analysis;
pub mod budget;
pub mod names;
pub mod output;
pub mod pages;
pub mod plan;
pub mod provenance;
pub mod quickstart;
pub mod recovery;
pub mod rendered;
pub mod reproduce;
pub mod stages;
pub mod study;
pub mod sweep;
pub mod train;

pub use aerotrack_registry::CODE_HASH;
pub use aerotrack_registry::{Result, ToolError};
pub use plan::{Plan, ReproduceArgs};
pub use reproduce::reproduce;
