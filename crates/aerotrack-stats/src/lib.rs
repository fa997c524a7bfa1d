//! Non-parametric tests and effect sizes that give the numbers scipy and R give: the
//! Wilcoxon signed-rank test, Cliff's delta, Cohen's d, the Scott-Knott ESD ranking, and the
//! summaries that box and violin plots need; and the agent-level statistics that compare
//! training recipes as rliable does ([`agents`]: IQM and probability of improvement with
//! bootstrap intervals over agents), with Holm's correction for a family of tests
//! ([`multitest`]) and the number of seeds a comparison needs ([`power`]).
//!
//! The paper's conclusions (§4.2) rest on these tests, and readers check them against
//! `scipy.stats` and R, so every function follows one reference implementation exactly
//! (named in its documentation) and is tested against values produced by it. Where we
//! deliberately differ — errors instead of NaN, exhaustive instead of sampled permutations,
//! effsize's variance computed the correct way — the function's documentation and
//! `docs/STATS.md` say so. Everything is deterministic: no randomness, no hash-map order,
//! and means are exactly rounded sums, so results do not depend on input order.
//!
//! The crate depends on no other aerotrack crate and on no numerical library: the normal,
//! Student-t and chi-square distributions it needs are in [`distributions`].
//!
//! # Example
//!
//! ```
//! use aerotrack_stats::{
//!     CliffOptions, Magnitude, ResolvedMethod, SkOptions, WilcoxonOptions, cliff_delta,
//!     sk_esd, wilcoxon,
//! };
//!
//! // Wilcoxon (1945)'s corn data, as in scipy's documentation.
//! let d = [6.0, 8.0, 14.0, 16.0, 23.0, 24.0, 28.0, 29.0, 41.0, -48.0, 49.0, 56.0, 60.0, -67.0, 75.0];
//! let w = wilcoxon(&d, None, &WilcoxonOptions::default())?;
//! assert_eq!(w.statistic, 24.0);
//! assert_eq!(w.method, ResolvedMethod::Exact);
//! assert!((w.pvalue - 0.041259765625).abs() < 1e-15);
//!
//! // effsize's own example: delta = -0.25, small.
//! let treatment = [10.0, 10.0, 20.0, 20.0, 20.0, 30.0, 30.0, 30.0, 40.0, 50.0];
//! let control = [10.0, 20.0, 30.0, 40.0, 40.0, 50.0];
//! let c = cliff_delta(&treatment, &control, &CliffOptions::default())?;
//! assert_eq!(c.estimate, -0.25);
//! assert_eq!(c.magnitude, Magnitude::Small);
//!
//! // Scott-Knott ESD: two clearly different treatments get two ranks.
//! let sk = sk_esd(
//!     &[("slow", vec![1.0, 1.1, 0.9, 1.05]), ("fast", vec![2.0, 2.1, 1.9, 2.05])],
//!     &SkOptions::default(),
//! )?;
//! assert_eq!(sk.ranks["fast"], 1);
//! assert_eq!(sk.ranks["slow"], 2);
//! # Ok::<(), aerotrack_stats::Error>(())
//! ```
//!
//! # References
//!
//! - Wilcoxon signed-rank: `scipy.stats.wilcoxon` (scipy 1.17, `_wilcoxon.py`); Wilcoxon, F.
//!   (1945) *Individual comparisons by ranking methods*; Pratt, J. W. (1959); Cureton, E. E.
//!   (1967) for the zero-adjusted variance.
//! - Cliff's delta: `effsize::cliff.delta` (effsize 0.8.1, M. Torchiano); Cliff, N. (1993)
//!   *Dominance statistics*; Feng, D. & Cliff, N. (2004) for the interval; Romano, J. et al.
//!   (2006) for the magnitude thresholds.
//! - Cohen's d: `effsize::cohen.d`; Cohen, J. (1992) *A power primer*.
//! - Scott-Knott ESD: `ScottKnottESD::sk_esd` (C. Tantithamthavorn; CRAN 2.0.3 and the 3.x
//!   sources); Tantithamthavorn, C. et al. (2018) *The impact of automated parameter
//!   optimization on defect prediction models*, IEEE TSE; Scott, A. J. & Knott, M. (1974)
//!   *A cluster analysis method for grouping means in the analysis of variance*, Biometrics.
//! - Kruskal-Wallis: `scipy.stats.kruskal`, R `kruskal.test`.
//! - Kernel density: `scipy.stats.gaussian_kde` (Scott's rule by default); Scott, D. W.
//!   (1992) *Multivariate Density Estimation*.
//! - Quantiles: R `quantile(type = 7)` / `numpy.quantile`; Hyndman, R. J. & Fan, Y. (1996).
//! - Agent-level aggregates, probability of improvement, stratified bootstrap: rliable 1.2
//!   (`rliable.metrics`, `rliable.library`); Agarwal, R. et al. (2021) *Deep reinforcement
//!   learning at the edge of the statistical precipice*, NeurIPS.
//! - Holm: `statsmodels.stats.multitest.multipletests(method="holm")`, R `p.adjust`; Holm, S.
//!   (1979) *A simple sequentially rejective multiple test procedure*, Scand. J. Statist.
//! - Power: R `power.t.test`; the noncentral t by Lenth, R. V. (1989) *Algorithm AS 243:
//!   cumulative distribution function of the non-central t distribution*, Applied Statistics.

pub mod agents;
pub mod aggregate;
pub mod cliff;
pub mod cohen;
pub mod distributions;
pub mod error;
pub mod json;
pub mod kruskal;
pub mod magnitude;
pub mod multitest;
mod numeric;
pub mod power;
pub mod scott_knott;
pub mod summary;
pub mod wide_csv;
pub mod wilcoxon;

pub use agents::{
    Aggregate, BOOTSTRAP_REPLICATES, BootstrapOptions, Resampling, ScoreMatrix, aggregate,
    aggregate_interval, improvement_interval, probability_of_improvement,
};
pub use aggregate::{Interval, iqm, stratified_bootstrap_iqm};
pub use cliff::{CliffAlgorithm, CliffDelta, CliffOptions, cliff_delta};
pub use cohen::{CohenD, cohen_d};
pub use error::{Error, Result};
pub use kruskal::{KruskalResult, kruskal_wallis};
pub use magnitude::Magnitude;
pub use multitest::{Holm, holm};
pub use power::{
    PowerOptions, SampleSize, SimulatedSize, SimulationOptions, pooled_sd, simulated_sample_size,
    t_test_power, t_test_sample_size,
};
pub use scott_knott::{
    ChiSquareCheck, EffectCheck, SkDecision, SkNode, SkOptions, SkPairs, SkResult, SkVersion,
    sk_esd,
};
pub use summary::{Bandwidth, BoxStats, GaussianKde, box_stats, quantile};
pub use wide_csv::read_wide_csv;
pub use wilcoxon::{
    Alternative, Method, ResolvedMethod, WilcoxonOptions, WilcoxonResult, ZeroMethod, wilcoxon,
    wilcoxon_differences,
};
