//! The Scott-Knott Effect Size Difference test, matching R's `ScottKnottESD::sk_esd`
//! (versions "p", "np" and the original Scott-Knott "o"), with a decision trace.
//!
//! All versions sort the treatments (by mean for "p" and "o", by median for "np"; rank 1 is
//! the highest) and walk a binary tree in pre-order, as `ScottKnottESD`'s `Partition` does:
//! at each node of two or more treatments they score every cut of the sorted node, take the
//! best (the first maximum, as R's `order(..., decreasing = TRUE)[1]`), and then either
//! split the node there and recurse into the left then the right part, or merge the node
//! into one group.
//!
//! - "p": the score is the between-group sum of squares of the means,
//!   t₁²/k₁ + t₂²/k₂ − (t₁ + t₂)²/k; the node merges when Cohen's d between its first and last
//!   treatment is negligible (|d| < 0.2) or their vectors are identical ("endpoints"), or when
//!   every pair in the node is ("all").
//! - "np": the score is the Kruskal-Wallis H of the whole data set, ranked once, with the
//!   node's two parts as two groups and every treatment outside the node as its own group;
//!   the merge check uses Cliff's δ (|δ| < 0.147).
//! - "o": the original Scott & Knott (1974) test: the score is the same sum of squares, and
//!   the node splits when λ = π/(2(π − 2))·B₀/σ̂₀² reaches the χ² critical value with
//!   k/(π − 2) degrees of freedom at level α, where σ̂₀² = (Σ(m̄ᵢ − m̄)² + ν·s̄²)/(k + ν), ν the
//!   residual degrees of freedom of the one-way ANOVA and s̄² the mean of MSE/nᵢ over the node.
//!
//! Ties in the sort key are broken by the other location (median or mean), then by the
//! sorted values themselves, and only then by name, so ranks do not depend on labels or input
//! order unless two treatments hold the same multiset of values.

use std::cmp::Ordering;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::cliff::below_above;
use crate::cohen::d_from_moments;
use crate::distributions::chi2_isf;
use crate::error::{Error, Num, Result, check_finite, check_len};
use crate::kruskal::RankSums;
use crate::magnitude::Magnitude;
use crate::numeric::{fsum, mean_ss, median, sorted};

/// Which Scott-Knott variant [`sk_esd`] runs (`sk_esd(version = ...)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SkVersion {
    /// Parametric ESD: means, sum-of-squares split, Cohen's d merge (the default).
    #[default]
    P,
    /// Non-parametric ESD: medians, Kruskal-Wallis split, Cliff's δ merge.
    Np,
    /// The original chi-square Scott-Knott test.
    O,
}

impl SkVersion {
    /// R's name of the version.
    pub fn as_str(self) -> &'static str {
        match self {
            SkVersion::P => "p",
            SkVersion::Np => "np",
            SkVersion::O => "o",
        }
    }
}

impl std::str::FromStr for SkVersion {
    type Err = String;

    /// Parses R's names `p`, `np`, `o`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "p" => Ok(SkVersion::P),
            "np" => Ok(SkVersion::Np),
            "o" => Ok(SkVersion::O),
            other => Err(format!("version must be p, np or o, got {other:?}")),
        }
    }
}

/// Which pairs of a node the effect-size merge check looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SkPairs {
    /// The node's highest and lowest treatment only (what `ScottKnottESD` does).
    #[default]
    Endpoints,
    /// Every pair in the node; merge only if all are negligible.
    All,
}

impl std::str::FromStr for SkPairs {
    type Err = String;

    /// Parses `endpoints` or `all`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "endpoints" => Ok(SkPairs::Endpoints),
            "all" => Ok(SkPairs::All),
            other => Err(format!("pairs must be endpoints or all, got {other:?}")),
        }
    }
}

/// Options of [`sk_esd`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SkOptions {
    /// The variant; "p".
    pub version: SkVersion,
    /// Pairs for the effect-size check ("p" and "np"); endpoints.
    pub pairs: SkPairs,
    /// Significance level of the chi-square test ("o" only), in (0, 1); 0.05.
    pub alpha: f64,
}

impl Default for SkOptions {
    fn default() -> Self {
        SkOptions {
            version: SkVersion::P,
            pairs: SkPairs::Endpoints,
            alpha: 0.05,
        }
    }
}

/// Split or merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SkDecision {
    /// The node was split at its best cut.
    Split,
    /// The node became one group.
    Merge,
}

/// One effect-size comparison made at a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectCheck {
    /// The two treatments, the higher-ranked first.
    pub pair: [String; 2],
    /// Cohen's d ("p") or Cliff's δ ("np") of the first against the second.
    pub effect: f64,
    /// Whether the difference counts as negligible (identical vectors always do).
    pub negligible: bool,
}

/// The chi-square test made at a node by version "o".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChiSquareCheck {
    /// λ = π/(2(π − 2))·B₀/σ̂₀².
    pub lambda: f64,
    /// The critical value χ²(1 − α; df).
    pub chisq_crit: f64,
    /// k/(π − 2).
    pub df: f64,
    /// σ̂₀².
    pub sigma0_sq: f64,
}

/// One visited node of the Scott-Knott tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkNode {
    /// The node's treatments in sorted order.
    pub node: Vec<String>,
    /// Score of each cut: cut i puts the first i + 1 treatments on the left.
    pub split_scores: Vec<f64>,
    /// The last treatment of the left part at the best cut.
    pub best_split_after: String,
    /// Effect-size checks ("p" and "np"; empty for "o").
    pub effect_checks: Vec<EffectCheck>,
    /// The chi-square test ("o" only).
    pub chisq: Option<ChiSquareCheck>,
    /// What was decided.
    pub decision: SkDecision,
}

/// The outcome of [`sk_esd`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkResult {
    /// The version that ran.
    pub version: SkVersion,
    /// Treatments in the order the algorithm sorted them (best first).
    pub order: Vec<String>,
    /// Group of each treatment in `order` (1 = best, non-decreasing).
    pub groups_in_order: Vec<usize>,
    /// Rank (= group) of each treatment, 1 = highest mean (median for "np").
    pub ranks: BTreeMap<String, usize>,
    /// Mean of each treatment.
    pub means: BTreeMap<String, f64>,
    /// Median of each treatment.
    pub medians: BTreeMap<String, f64>,
    /// Number of values of each treatment.
    pub sizes: BTreeMap<String, usize>,
    /// Every node of two or more treatments, in the order visited (pre-order).
    pub trace: Vec<SkNode>,
}

impl SkResult {
    /// The ranks as a plain-text table in rank order, the way R users read `sk$groups`.
    pub fn table(&self) -> String {
        let width = self.order.iter().map(|n| n.len()).max().unwrap_or(0).max(9);
        let groups = self.groups_in_order.last().copied().unwrap_or(0);
        let mut out = format!(
            "Scott-Knott ESD, version \"{}\": {} treatments in {} groups\n",
            self.version.as_str(),
            self.order.len(),
            groups
        );
        let _ = writeln!(
            out,
            "{:>4}  {:<width$}  {:>14}  {:>14}  {:>7}",
            "rank", "treatment", "mean", "median", "n"
        );
        for (name, group) in self.order.iter().zip(&self.groups_in_order) {
            let _ = writeln!(
                out,
                "{:>4}  {:<width$}  {:>14.6}  {:>14.6}  {:>7}",
                group, name, self.means[name], self.medians[name], self.sizes[name]
            );
        }
        out
    }
}

impl std::fmt::Display for SkNode {
    /// One line per node: its treatments, the best cut, the checks and the decision.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let decision = match self.decision {
            SkDecision::Split => "split",
            SkDecision::Merge => "merge",
        };
        write!(
            f,
            "[{}] best cut after {} (score {:.6e}): ",
            self.node.join(", "),
            self.best_split_after,
            self.split_scores
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max)
        )?;
        if let Some(c) = &self.chisq {
            write!(
                f,
                "lambda {:.4} vs chi2 crit {:.4} (df {:.4})",
                c.lambda, c.chisq_crit, c.df
            )?;
        }
        for (i, c) in self.effect_checks.iter().enumerate() {
            let sep = if i == 0 { "" } else { ", " };
            let tag = if c.negligible {
                "negligible"
            } else {
                "not negligible"
            };
            write!(
                f,
                "{sep}{} vs {}: {:.4} {tag}",
                c.pair[0], c.pair[1], c.effect
            )?;
        }
        write!(f, " -> {decision}")
    }
}

/// Per-treatment data the algorithm needs.
struct Treat<'a> {
    name: &'a str,
    values: &'a [f64],
    /// The values in ascending order, computed only when needed ("np", tie-breaks, the
    /// identical-vector check).
    sorted: std::cell::OnceCell<Vec<f64>>,
    mean: f64,
    median: f64,
    variance: f64,
    /// Σ(x − mean)².
    ss: f64,
}

impl Treat<'_> {
    fn sorted(&self) -> &[f64] {
        self.sorted.get_or_init(|| sorted(self.values))
    }

    /// Same multiset of values (cheap tests first: exact means are equal for equal multisets).
    fn identical(&self, other: &Treat) -> bool {
        self.values.len() == other.values.len()
            && self.mean.to_bits() == other.mean.to_bits()
            && self.sorted() == other.sorted()
    }
}

impl<'a> Treat<'a> {
    /// The treatment `name` of `values`, checked: finite, at least two, with a
    /// representable mean and variance.
    fn new(name: &'a str, values: &'a [f64]) -> Result<Self> {
        let field = format!("treatments[{name:?}]");
        check_finite(&field, values)?;
        check_len(&field, values, 2)?;
        let (m, ss) = mean_ss(values);
        if !m.is_finite() || !ss.is_finite() {
            return Err(Error::InvalidParameter {
                field,
                expected: "values whose mean and variance are representable".into(),
                got: "sums that overflow f64".into(),
            });
        }
        Ok(Treat {
            name,
            values,
            median: median(values),
            sorted: std::cell::OnceCell::new(),
            mean: m,
            variance: ss / (values.len() as f64 - 1.0),
            ss,
        })
    }
}

/// Scott-Knott ESD ranking of named treatments, as `ScottKnottESD::sk_esd(x, version)`
/// where `x` is a data frame with one column per treatment (unequal lengths allowed).
///
/// # Errors
/// [`Error::TooFewSamples`] for no treatments or a treatment with fewer than two values;
/// [`Error::NonFinite`]; [`Error::DuplicateName`]; [`Error::InvalidParameter`] for `alpha`
/// outside (0, 1).
pub fn sk_esd<N: AsRef<str>, V: AsRef<[f64]>>(
    treatments: &[(N, V)],
    options: &SkOptions,
) -> Result<SkResult> {
    if treatments.is_empty() {
        return Err(Error::TooFewSamples {
            field: "treatments".into(),
            needed: 1,
            got: 0,
        });
    }
    if !(options.alpha > 0.0 && options.alpha < 1.0) {
        return Err(Error::InvalidParameter {
            field: "alpha".into(),
            expected: "in (0, 1)".into(),
            got: Num(options.alpha).to_string(),
        });
    }
    let mut seen = std::collections::BTreeSet::new();
    let mut treats = Vec::with_capacity(treatments.len());
    for (name, values) in treatments {
        let (name, values) = (name.as_ref(), values.as_ref());
        if !seen.insert(name) {
            return Err(Error::DuplicateName { name: name.into() });
        }
        treats.push(Treat::new(name, values)?);
    }
    let by_median = options.version == SkVersion::Np;
    treats.sort_by(|a, b| {
        let (ka, kb, sa, sb) = if by_median {
            (a.median, b.median, a.mean, b.mean)
        } else {
            (a.mean, b.mean, a.median, b.median)
        };
        kb.total_cmp(&ka)
            .then(sb.total_cmp(&sa))
            .then_with(|| lexicographic_desc(a.sorted(), b.sorted()))
            .then_with(|| a.name.cmp(b.name))
    });
    let algo = Algorithm::new(&treats, options)?;
    let (groups, trace) = algo.groups(treats.len());
    let name = |t: &Treat| t.name.to_owned();
    Ok(SkResult {
        version: options.version,
        order: treats.iter().map(name).collect(),
        ranks: treats
            .iter()
            .zip(&groups)
            .map(|(t, &g)| (name(t), g))
            .collect(),
        groups_in_order: groups,
        means: treats.iter().map(|t| (name(t), t.mean)).collect(),
        medians: treats.iter().map(|t| (name(t), t.median)).collect(),
        sizes: treats.iter().map(|t| (name(t), t.values.len())).collect(),
        trace,
    })
}

/// Index of the first maximum (R's `order(x, decreasing = TRUE)[1]`).
fn node_best(scores: &[f64]) -> usize {
    let mut best = 0;
    for (i, s) in scores.iter().enumerate() {
        if *s > scores[best] {
            best = i;
        }
    }
    best
}

/// Larger sorted vector first (lexicographic), for tie-breaking.
fn lexicographic_desc(a: &[f64], b: &[f64]) -> Ordering {
    for (x, y) in a.iter().zip(b) {
        match y.total_cmp(x) {
            Ordering::Equal => continue,
            other => return other,
        }
    }
    b.len().cmp(&a.len())
}

/// The per-version state: sorted treatments plus what the scores need.
struct Algorithm<'t, 'a> {
    treats: &'t [Treat<'a>],
    options: SkOptions,
    /// "np": rank sums of every treatment in the pooled data, ranked once; `None` when
    /// every value is identical (H is then 0/0 and every cut scores 0).
    rank_sums: Option<RankSums>,
    /// "o": MSE / nᵢ per treatment and the residual degrees of freedom.
    mse_over_n: Vec<f64>,
    dfr: f64,
}

impl<'t, 'a> Algorithm<'t, 'a> {
    fn new(treats: &'t [Treat<'a>], options: &SkOptions) -> Result<Self> {
        let mut rank_sums = None;
        let mut mse_over_n = Vec::new();
        let mut dfr = 0.0;
        match options.version {
            SkVersion::Np => {
                let all: Vec<f64> = treats
                    .iter()
                    .flat_map(|t| t.values.iter().copied())
                    .collect();
                let sizes: Vec<usize> = treats.iter().map(|t| t.values.len()).collect();
                // All values identical: no cut is better than another, and every Cliff's δ
                // is 0, so the whole tree merges; score the cuts 0 rather than fail.
                rank_sums = RankSums::new(&all, &sizes).ok();
            }
            SkVersion::O => {
                let n: usize = treats.iter().map(|t| t.values.len()).sum();
                dfr = (n - treats.len()) as f64;
                // The one-way ANOVA's residual sum of squares.
                let ss = fsum(treats.iter().map(|t| t.ss));
                let mse = ss / dfr;
                mse_over_n = treats.iter().map(|t| mse / t.values.len() as f64).collect();
            }
            SkVersion::P => {}
        }
        Ok(Algorithm {
            treats,
            options: *options,
            rank_sums,
            mse_over_n,
            dfr,
        })
    }

    fn names(&self, lo: usize, hi: usize) -> Vec<String> {
        self.treats[lo..hi]
            .iter()
            .map(|t| t.name.to_owned())
            .collect()
    }

    /// The group of each of the `n` treatments (1 for the best) and the nodes visited:
    /// R's recursion as a pre-order walk with an explicit stack of half-open ranges
    /// (right pushed first).
    fn groups(&self, n: usize) -> (Vec<usize>, Vec<SkNode>) {
        let mut groups = vec![0usize; n];
        let mut trace = Vec::new();
        let mut next_group = 0usize;
        let mut stack = vec![(0usize, n)];
        while let Some((lo, hi)) = stack.pop() {
            if hi - lo == 1 {
                next_group += 1;
                groups[lo] = next_group;
                continue;
            }
            let node = self.visit(lo, hi);
            let cut = lo + node_best(&node.split_scores) + 1;
            let decision = node.decision;
            trace.push(node);
            match decision {
                SkDecision::Split => {
                    stack.push((cut, hi));
                    stack.push((lo, cut));
                }
                SkDecision::Merge => {
                    next_group += 1;
                    groups[lo..hi].fill(next_group);
                }
            }
        }
        (groups, trace)
    }

    /// Scores, best cut and decision for the node `lo..hi` (at least two treatments).
    fn visit(&self, lo: usize, hi: usize) -> SkNode {
        let split_scores = self.split_scores(lo, hi);
        let best = node_best(&split_scores);
        let best_split_after = self.treats[lo + best].name.to_owned();
        let (effect_checks, chisq, decision) = match self.options.version {
            SkVersion::O => {
                let check = self.chi_square(lo, hi, split_scores[best]);
                // R splits unless λ < critical value.
                let decision = if check.lambda < check.chisq_crit {
                    SkDecision::Merge
                } else {
                    SkDecision::Split
                };
                (Vec::new(), Some(check), decision)
            }
            SkVersion::P | SkVersion::Np => {
                let pairs: Vec<(usize, usize)> = match self.options.pairs {
                    SkPairs::Endpoints => vec![(lo, hi - 1)],
                    SkPairs::All => (lo..hi)
                        .flat_map(|i| (i + 1..hi).map(move |j| (i, j)))
                        .collect(),
                };
                let checks: Vec<EffectCheck> =
                    pairs.into_iter().map(|(i, j)| self.effect(i, j)).collect();
                let decision = if checks.iter().all(|c| c.negligible) {
                    SkDecision::Merge
                } else {
                    SkDecision::Split
                };
                (checks, None, decision)
            }
        };
        SkNode {
            node: self.names(lo, hi),
            split_scores,
            best_split_after,
            effect_checks,
            chisq,
            decision,
        }
    }

    fn split_scores(&self, lo: usize, hi: usize) -> Vec<f64> {
        match (self.options.version, &self.rank_sums) {
            (SkVersion::Np, None) => vec![0.0; hi - lo - 1],
            (SkVersion::Np, Some(rs)) => (lo + 1..hi)
                .map(|cut| {
                    let mut grouping: Vec<Vec<usize>> = (0..lo)
                        .chain(hi..self.treats.len())
                        .map(|b| vec![b])
                        .collect();
                    grouping.push((lo..cut).collect());
                    grouping.push((cut..hi).collect());
                    rs.h(&grouping)
                })
                .collect(),
            (SkVersion::P | SkVersion::O, _) => {
                let means: Vec<f64> = self.treats[lo..hi].iter().map(|t| t.mean).collect();
                let k = means.len() as f64;
                (1..means.len())
                    .map(|c| {
                        let t1 = fsum(means[..c].iter().copied());
                        let t2 = fsum(means[c..].iter().copied());
                        let (k1, k2) = (c as f64, k - c as f64);
                        t1 * t1 / k1 + t2 * t2 / k2 - (t1 + t2) * (t1 + t2) / k
                    })
                    .collect()
            }
        }
    }

    fn chi_square(&self, lo: usize, hi: usize, b0: f64) -> ChiSquareCheck {
        let k = (hi - lo) as f64;
        let means: Vec<f64> = self.treats[lo..hi].iter().map(|t| t.mean).collect();
        let m = fsum(means.iter().copied()) / k;
        let s2c = fsum(self.mse_over_n[lo..hi].iter().copied()) / k;
        let dev = fsum(means.iter().map(|x| (x - m) * (x - m)));
        let sigma0_sq = (dev + self.dfr * s2c) / (k + self.dfr);
        let lambda = PI / (2.0 * (PI - 2.0)) * b0 / sigma0_sq;
        let df = k / (PI - 2.0);
        ChiSquareCheck {
            lambda,
            chisq_crit: chi2_isf(self.options.alpha, df),
            df,
            sigma0_sq,
        }
    }

    fn effect(&self, i: usize, j: usize) -> EffectCheck {
        let (a, b) = (&self.treats[i], &self.treats[j]);
        // Identical as multisets, so the check does not depend on the order of observations.
        let identical = a.identical(b);
        let (effect, negligible) = match self.options.version {
            SkVersion::Np => {
                let delta = cliff_estimate_sorted(a.sorted(), b.sorted());
                (delta, Magnitude::cliff(delta) == Magnitude::Negligible)
            }
            SkVersion::P | SkVersion::O => {
                let (d, _) = d_from_moments(
                    (a.mean, a.variance, a.values.len()),
                    (b.mean, b.variance, b.values.len()),
                );
                (d, Magnitude::cohen(d) == Magnitude::Negligible)
            }
        };
        EffectCheck {
            pair: [a.name.to_owned(), b.name.to_owned()],
            effect,
            negligible: identical || negligible,
        }
    }
}

/// Cliff's δ of two ascending samples by one merge pass, O(n₁ + n₂).
fn cliff_estimate_sorted(xs: &[f64], ys: &[f64]) -> f64 {
    let (mut greater, mut less) = (0u64, 0u64);
    for (below, above) in below_above(xs, ys) {
        greater += below as u64;
        less += above as u64;
    }
    (greater as f64 - less as f64) / (xs.len() as f64 * ys.len() as f64)
}
