//! The paper's experiments (§4) for any [`aerotrack_sim::Controller`]: the stability,
//! image-quality and robustness protocols, their metrics, the statistical comparison of two
//! controllers, and the tables (Markdown), records (CSV) and figures (SVG) that report them.
//!
//! A protocol runs episodes of the built-in scenarios with seeds derived from one root
//! ([`aerotrack_sim::Scenario::episode_seed`]), so every controller sees the same vehicle and
//! UAV paths and samples pair by (episode, frame). Episodes run in parallel on rayon, one
//! fresh controller per episode from a [`ControllerFactory`]; records come back in
//! (scenario, episode) order, so results are bitwise the same for any thread count. Every
//! metric is a function of the records ([`EpisodeRecord`]), so each can be checked on
//! hand-made records; the conventions (which frames count, how Ro and EL are defined) are in
//! [`metrics`] and `docs/EVAL.md`.
//!
//! The crate knows only the `Controller` trait: PID, the learned agent and the reference
//! controllers are handed in by the caller (the `evaluate` example).
//!
//! # Example
//! ```
//! use aerotrack_eval::{EvalConfig, image_quality, run_stability, summarize};
//! use aerotrack_sim::{Controller, GroundTruthController};
//!
//! // Two short episodes per stability scenario with the ground-truth controller.
//! let config = EvalConfig { stability_episodes: 2, steps: 60, ..EvalConfig::paper() };
//! let factory = |world: &aerotrack_sim::SimConfig| -> Result<Box<dyn Controller>, String> {
//!     Ok(Box::new(GroundTruthController::new(world)))
//! };
//! let records = run_stability(&config, &factory, &|| {})?;
//! assert_eq!(records.len(), 7 * 2);
//! let s = summarize(&records, "s-curve")?;
//! assert_eq!(s.lost_share, 0.0, "the upper bound never loses the vehicle");
//! let q = image_quality(&records, 20, 0.9)?;
//! assert!(q.tail_mean > q.at_start, "and zooms in: p̄ rises");
//! # Ok::<(), aerotrack_eval::EvalError>(())
//! ```
//!
//! # References
//! - The paper, §4.1 (criteria: CLE, Ro, recognition probability) and §4.2 (protocols,
//!   Fig. 4, Tables 1–3, Fig. 5).
//! - `docs/EVAL.md` (the protocols as this project runs them) and `docs/STATS.md` (the
//!   statistics).
//! - Wilcoxon signed-rank as `scipy.stats.wilcoxon`; Cliff's delta and Romano et al.
//!   (2006)'s magnitudes as R `effsize::cliff.delta`; Scott-Knott ESD as R
//!   `ScottKnottESD::sk_esd` — all through `aerotrack-stats`.
//! - AR / EL / success rate: the usual active-tracking metrics (Luo et al., *End-to-end
//!   Active Object Tracking via Reinforcement Learning*, ICML 2018); EL here uses the paper's
//!   own Algorithm 1 stop rule.

pub mod compare;
pub mod config;
pub mod csv;
pub mod error;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod record;
pub mod report;
pub mod run;
pub mod table;

pub use compare::{
    Comparison, ComparisonRow, PAPER_TABLE1, PAPER_TABLE2, PairedTest, RankRow, RankTable, compare,
    paired_cle, paired_test, scott_knott_ranks,
};
pub use config::{EvalConfig, Protocol};
pub use error::{EvalError, Result};
pub use metrics::{
    ClassSummary, CleSummary, EpisodeMetrics, FovClass, IMAGE_QUALITY_TAIL, IMAGE_QUALITY_TARGET,
    ImageQuality, PAPER_TABLE3, PaperTable3, Robustness, RobustnessRun, ScenarioSummary,
    cle_summary, episode_metrics, image_quality, robustness, robustness_run, summarize,
    summarize_all,
};
pub use output::{begin_output, prepare_output_dir, write_atomic};
pub use record::{CleUnit, EpisodeRecord, StepRecord};
pub use report::{Evaluation, evaluate};
pub use run::{
    ControllerFactory, Progress, no_progress, run_robustness, run_scenarios, run_stability,
};
